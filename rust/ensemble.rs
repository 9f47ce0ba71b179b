//! Steady-state ensembles: independent tapping chains (replicas) run in parallel.
//!
//! Replica `r` of seed `s` draws everything from [`Rng::stream`]`(s, r)` and the
//! replicas are collected in order, so the results are bit-identical whatever the
//! number of threads.

use rayon::prelude::*;

use crate::arches::find_arches;
use crate::deposit::deposit;
use crate::error::{Error, Result};
use crate::initial::random_initial_interruptible;
use crate::interrupt::Interrupt;
use crate::packing::Packing;
use crate::packing_fraction::bulk_packing_fraction;
use crate::rng::Rng;
use crate::tap::{TapParams, tap};

/// One tapping chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainParams {
    /// Number of disks.
    pub n: usize,
    /// Box width.
    pub width: f64,
    /// The tap.
    pub tap: TapParams,
    /// Taps before saving starts.
    pub equilibration_taps: u32,
    /// Taps during which every `save_every`-th packing is saved.
    pub production_taps: u32,
    /// Saving period in production.
    pub save_every: u32,
    /// Area fraction of the random placement the chain starts from.
    pub initial_packing: f64,
    /// Margin of the bulk window of the packing fraction.
    pub margin: f64,
}

impl ChainParams {
    /// Checks the parameters.
    pub fn check(&self) -> Result<()> {
        self.tap.check()?;
        if self.production_taps == 0 {
            return Err(Error::InvalidParameter("production_taps must be >= 1".into()));
        }
        if self.save_every == 0 || self.save_every > self.production_taps {
            return Err(Error::InvalidParameter(format!(
                "save_every must be in [1, production_taps={}], got {}",
                self.production_taps, self.save_every
            )));
        }
        Ok(())
    }
}

/// Per-tap measurements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TapRecord {
    /// Tap number (0 is the initial deposit).
    pub tap: u32,
    /// Packing fraction in the bulk window.
    pub phi: f64,
    /// Number of arches.
    pub arches: u32,
    /// Disks in arches.
    pub arch_disks: u32,
    /// Moves of the deposition.
    pub moves: u64,
}

/// What one chain produced.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainResult {
    /// The saved packings, with the tap after which each was saved.
    pub saved: Vec<(u32, Packing)>,
    /// One record per tap, from the initial deposit on.
    pub series: Vec<TapRecord>,
}

fn record(tap: u32, packing: &Packing, margin: f64, moves: u64) -> TapRecord {
    let arches = find_arches(packing);
    TapRecord {
        tap,
        phi: bulk_packing_fraction(&packing.positions, packing.width, margin),
        arches: arches.len() as u32,
        arch_disks: arches.iter().map(|a| a.members.len() as u32).sum(),
        moves,
    }
}

/// Runs one chain from a random placement: deposit, equilibrate, produce.
pub fn run_chain(params: &ChainParams, rng: &mut Rng, interrupt: &dyn Interrupt) -> Result<ChainResult> {
    params.check()?;
    let positions = random_initial_interruptible(params.n, params.width, params.initial_packing, rng, interrupt)?;
    let mut packing = Packing::unsupported(params.width, positions)?;
    let stats = deposit(&mut packing, &params.tap.deposit, rng, interrupt)?;
    let mut series = vec![record(0, &packing, params.margin, stats.moves)];
    let mut saved = Vec::new();
    let total = params.equilibration_taps + params.production_taps;
    for t in 1..=total {
        let stats = tap(&mut packing, &params.tap, rng, interrupt)?;
        series.push(record(t, &packing, params.margin, stats.deposit.moves));
        let into_production = t.saturating_sub(params.equilibration_taps);
        if into_production > 0 && into_production % params.save_every == 0 {
            saved.push((t, packing.clone()));
        }
    }
    Ok(ChainResult { saved, series })
}

/// Runs `replicas` independent chains on `threads` threads (`0`: rayon's default).
pub fn run_replicas(
    params: &ChainParams,
    seed: u64,
    replicas: usize,
    threads: usize,
    interrupt: &dyn Interrupt,
) -> Result<Vec<ChainResult>> {
    params.check()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::InvalidParameter(format!("cannot start {threads} threads: {e}")))?;
    pool.install(|| {
        (0..replicas)
            .into_par_iter()
            .map(|r| run_chain(params, &mut Rng::stream(seed, r as u64), interrupt))
            .collect()
    })
}



/// One discharge per (packing, opening) pair, in parallel on `threads` threads. Pair
/// `k = packing_index * openings.len() + opening_index` draws from
/// [`Rng::stream`]`(seed, k)`; results come back in that order whatever the threads.
pub fn discharge_all(
    packings: &[Packing],
    openings: &[crate::discharge::Opening],
    params: &crate::deposit::DepositParams,
    seed: u64,
    threads: usize,
    interrupt: &dyn Interrupt,
) -> Result<Vec<crate::discharge::DischargeResult>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::InvalidParameter(format!("cannot start {threads} threads: {e}")))?;
    let pairs = packings.len() * openings.len();
    pool.install(|| {
        (0..pairs)
            .into_par_iter()
            .map(|k| {
                let (p, o) = (k / openings.len(), k % openings.len());
                crate::discharge::discharge(&packings[p], &openings[o], params, &mut Rng::stream(seed, k as u64), interrupt)
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NeverInterrupt;

    fn small() -> ChainParams {
        ChainParams {
            n: 120,
            width: 8.0,
            tap: TapParams::from_gamma(0.5, 5, 0.02).unwrap(),
            equilibration_taps: 2,
            production_taps: 4,
            save_every: 2,
            initial_packing: 0.3,
            margin: 1.0,
        }
    }

    #[test]
    fn same_results_on_one_and_two_threads() {
        let a = run_replicas(&small(), 7, 3, 1, &NeverInterrupt).unwrap();
        let b = run_replicas(&small(), 7, 3, 2, &NeverInterrupt).unwrap();
        assert_eq!(a, b);
        assert_ne!(a[0], a[1]);
        assert_eq!(a[0].saved.iter().map(|s| s.0).collect::<Vec<_>>(), vec![4, 6]);
        assert_eq!(a[0].series.len(), 7);
        for r in &a {
            for (_, p) in &r.saved {
                p.check_deposited().unwrap();
            }
        }
    }

    #[test]
    fn rejects_bad_save_every() {
        let mut p = small();
        p.save_every = 5;
        assert!(p.check().is_err());
        p.save_every = 0;
        assert!(p.check().is_err());
    }
}
