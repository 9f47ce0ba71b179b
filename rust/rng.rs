//! The documented random stream. The pure-Python reference kernel
//! (`granjam.reference.rng`) replays it draw for draw, which is what makes the two
//! kernels comparable configuration for configuration.
//!
//! The generator is SplitMix64 (Steele, Lea & Flood 2014): a 64-bit state advanced by
//! the golden-ratio increment and finalised by two xor-shift-multiply rounds. It passes
//! BigCrush, and its one-line state makes independent streams easy: stream `k` of seed
//! `s` starts from `mix(s) ^ mix(k + 1)`. A stream may also be named by a key, a tuple
//! of 64-bit words ([`Rng::keyed`]): its number is then [`stream_key`] of the words, so
//! that what a stream is for (a discharge: its packing and its opening,
//! `crate::streams`) decides it, not where it stands in a list.
//!
//! Two streams overlap only if one starts within the other's draws along the sequence
//! `state + k · GOLDEN`; for pseudo-random starts (what `mix` makes of distinct numbers)
//! the chance for two streams of `L` draws each is about `2 L / 2^64`: 1e-13 for two
//! discharges of a million draws, 1.4e-5 summed over the 1.3e8 pairs of the paper's
//! 16 000 discharges.

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 finaliser: a bijection of the 64-bit words that scrambles every bit.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The stream number named by `words`: `h = mix(GOLDEN · (len + 1))`, then
/// `h = mix(h ^ w)` for each word in order.
///
/// Two keys of the same length that differ only in their last word get different
/// numbers (`mix` is a bijection); two that differ earlier collide only if the xor of
/// their last words equals the xor of two pseudo-random words, a chance of 2⁻⁶⁴ for any
/// given pair, so that among `K` keys a collision has a chance of about `K² / 2⁶⁵`
/// (7e-12 for the 16 000 discharges of the paper's protocol, 3e-8 for a million). The
/// length enters first, so a key is never a prefix of another. The start is no `mix` of a small number: `mix(n) ^ mix(w)`
/// vanishes for `w = n`, and `mix(0) = 0`.
pub fn stream_key(words: &[u64]) -> u64 {
    let start = mix(GOLDEN.wrapping_mul(words.len() as u64 + 1));
    words.iter().fold(start, |h, &w| mix(h ^ w))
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

    /// The stream of `seed` named by the key `words`: stream [`stream_key`]`(words)`.
    pub fn keyed(seed: u64, words: &[u64]) -> Self {
        Rng::stream(seed, stream_key(words))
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
    fn stream_keys_are_pinned_and_distinct() {
        // The numbers keyed streams start from are part of every recorded result: a
        // change of `stream_key` must fail here, not change results silently.
        assert_eq!(stream_key(&[]), mix(GOLDEN));
        assert_eq!(stream_key(&[7]), mix(mix(GOLDEN.wrapping_mul(2)) ^ 7));
        assert_eq!(Rng::keyed(3, &[1, 2]), Rng::stream(3, mix(mix(mix(GOLDEN.wrapping_mul(3)) ^ 1) ^ 2)));
        // Order, length and value all count; a zero word is not nothing.
        let mut keys: Vec<Vec<u64>> = vec![vec![], vec![0], vec![0, 0], vec![0, 0, 0], vec![1, 2], vec![2, 1]];
        keys.extend((0..64).flat_map(|a| (0..64).map(move |b| vec![a, b])));
        keys.extend((0..64).map(|a| vec![a]));
        let mut seen = std::collections::HashMap::new();
        for k in &keys {
            if let Some(other) = seen.insert(stream_key(k), k) {
                assert_eq!(other, k, "two keys, one stream");
            }
        }
    }

    #[test]
    fn streams_differ() {
        let a = Rng::stream(1, 0).next_u64();
        let b = Rng::stream(1, 1).next_u64();
        assert_ne!(a, b);
    }
}
