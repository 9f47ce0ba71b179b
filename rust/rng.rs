//! The documented random stream. The pure-Python reference kernel
//! (`granjam.reference.rng`) replays it draw for draw, which is what makes the two
//! kernels comparable configuration for configuration.
//!
//! The generator is SplitMix64 (Steele, Lea & Flood 2014): a 64-bit state advanced by
//! the golden-ratio increment and finalised by two xor-shift-multiply rounds. It passes
//! BigCrush, and its one-line state makes independent streams easy: stream `k` of seed
//! `s` starts from `mix(s) ^ mix(k + 1)`.

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A SplitMix64 stream.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// The stream of a seed.
    pub fn new(seed: u64) -> Self {
        Rng { state: seed }
    }

    /// The state: [`Rng::new`] of it continues the stream exactly where it is (what a
    /// checkpoint of a tapping chain stores).
    pub fn state(&self) -> u64 {
        self.state
    }

    /// Independent stream number `stream` of `seed` (used for replicas).
    pub fn stream(seed: u64, stream: u64) -> Self {
        Rng { state: mix(seed) ^ mix(stream.wrapping_add(1)) }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(GOLDEN);
        mix(self.state)
    }

    /// Uniform in `[0, 1)`: the top 53 bits of one draw.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in `[0, n)` by the multiply-shift of one draw (Lemire); its
    /// bias, below `n / 2^64`, is far below anything a simulation can see.
    pub fn below(&mut self, n: u64) -> u64 {
        ((self.next_u64() as u128 * n as u128) >> 64) as u64
    }

    /// A fair coin: the top bit of one draw.
    pub fn coin(&mut self) -> bool {
        self.next_u64() >> 63 == 1
    }

    /// Fisher–Yates shuffle, drawing `below(i + 1)` for `i` from `len - 1` down to 1.
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i as u64 + 1) as usize;
            items.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_reference_values() {
        // First outputs of SplitMix64 from state 0 (as in the reference C code by Vigna).
        let mut rng = Rng::new(0);
        assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(rng.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(rng.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn uniform_in_unit_interval_and_below_in_range() {
        let mut rng = Rng::new(7);
        for _ in 0..10_000 {
            let u = rng.uniform();
            assert!((0.0..1.0).contains(&u));
            assert!(rng.below(3) < 3);
        }
    }

    #[test]
    fn streams_differ() {
        let a = Rng::stream(1, 0).next_u64();
        let b = Rng::stream(1, 1).next_u64();
        assert_ne!(a, b);
    }
}
