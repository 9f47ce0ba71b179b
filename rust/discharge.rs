//! Discharge through an opening in the base, and the blocking arch that stops it
//! (`docs/reference/model.md`, "Discharge"), one at a time or in parallel batches.

use crate::arches::find_arches;
use rayon::prelude::*;

use crate::ensemble::thread_pool;
use crate::error::{Error, Result};
use crate::interrupt::Interrupt;
use crate::kernel::{DepositParams, DepositStats, Frames, flow_through_opening};
use crate::packing::Packing;
use crate::rng::Rng;
use crate::support::Support;

/// An opening of width `aperture` centred at `center` in the base.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opening {
    /// Width `D`, in diameters.
    pub aperture: f64,
    /// Centre of the opening.
    pub center: f64,
}

impl Opening {
    /// Checks the opening against a box `width` wide: `D > 0` and finite, a centre on
    /// the base (`0 <= center <= width`). An opening wider than the box opens it all.
    pub fn check(&self, width: f64) -> Result<()> {
        if !self.aperture.is_finite() || self.aperture <= 0.0 {
            return Err(Error::InvalidParameter(format!(
                "aperture must be a finite number > 0, got {}",
                self.aperture
            )));
        }
        if !self.center.is_finite() || self.center < 0.0 || self.center > width {
            return Err(Error::InvalidParameter(format!(
                "the opening's center must lie on the base [0, {width}], got {}",
                self.center
            )));
        }
        Ok(())
    }

    /// The interval of centres that fall through: `[center - D/2, center + D/2]`.
    pub fn interval(&self) -> (f64, f64) {
        (self.center - 0.5 * self.aperture, self.center + 0.5 * self.aperture)
    }

    fn contains(&self, x: f64) -> bool {
        let (lo, hi) = self.interval();
        x >= lo && x <= hi
    }
}

/// What a discharge produced.
#[derive(Clone, Debug, PartialEq)]
pub struct DischargeResult {
    /// Indices (in the input packing) of the disks that left, in the order they left.
    pub exited: Vec<u32>,
    /// Indices (in the input packing) of the disks left in the box, in increasing order;
    /// disk `k` of [`DischargeResult::packing`] is disk `kept[k]` of the input.
    pub kept: Vec<u32>,
    /// The final packing (re-indexed, supports remapped).
    pub packing: Packing,
    /// Whether the flow was stopped by a structure over the opening.
    pub jammed: bool,
    /// The blocking arch, as indices in the final packing, left to right (empty if not
    /// jammed): the arch containing the lowest disk whose centre is over the opening, or
    /// that disk alone if it is in no arch.
    pub blocking: Vec<u32>,
    /// Horizontal span of the blocking arch (0 for a single disk).
    pub blocking_span: f64,
    /// The deposition's counts.
    pub stats: DepositStats,
}

/// Opens `opening` under a deposited `packing` and lets it flow until every remaining
/// disk is stable. Disks that reach the bottom with their centre in the opening
/// interval leave the box, even if their surface touches the edge.
///
/// Only the disks that move cost anything: the disks set moving are those on the base
/// over the opening, and the dynamics wakes only the disks whose supports move.
pub fn discharge(
    packing: &Packing,
    opening: &Opening,
    params: &DepositParams,
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
) -> Result<DischargeResult> {
    discharge_after_removing(packing, opening, &[], params, rng, interrupt)
}

/// [`discharge`] after taking the disks `remove` out of the packing (the repeated
/// protocol breaks a blocking arch this way). Removed disks are in neither
/// [`DischargeResult::exited`] nor [`DischargeResult::kept`].
pub fn discharge_after_removing(
    packing: &Packing,
    opening: &Opening,
    remove: &[u32],
    params: &DepositParams,
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
) -> Result<DischargeResult> {
    discharge_recorded(packing, opening, remove, params, rng, interrupt, None)
}

/// [`discharge_after_removing`], recording snapshots of the flow into `frames` when
/// given ([`Frames`]: plain kernel, sweeps move order; the same result as without).
pub fn discharge_recorded(
    packing: &Packing,
    opening: &Opening,
    remove: &[u32],
    params: &DepositParams,
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
    frames: Option<&mut Frames>,
) -> Result<DischargeResult> {
    opening.check(packing.width)?;
    packing.check_deposited()?;
    if let Some(&bad) = remove.iter().find(|&&i| i as usize >= packing.len()) {
        return Err(Error::InvalidParameter(format!("cannot remove disk {bad}: there are {} disks", packing.len())));
    }
    let mut state = packing.clone();
    for (p, s) in state.positions.iter().zip(state.supports.iter_mut()) {
        if s[0] == Support::Base && opening.contains(p.x) {
            *s = [Support::None; 2];
        }
    }
    let (stats, exited) = flow_through_opening(&mut state, params, opening.interval(), remove, rng, interrupt, frames)?;
    let mut gone = vec![false; state.len()];
    for &i in exited.iter().chain(remove) {
        gone[i as usize] = true;
    }
    let kept: Vec<u32> = (0..state.len() as u32).filter(|&i| !gone[i as usize]).collect();
    let mut new_index = vec![u32::MAX; state.len()];
    for (k, &i) in kept.iter().enumerate() {
        new_index[i as usize] = k as u32;
    }
    let remap = |s: Support| match s {
        Support::Disk(j) => Support::Disk(new_index[j as usize]),
        other => other,
    };
    let final_packing = Packing {
        width: state.width,
        bodies: state.bodies.clone(),
        positions: kept.iter().map(|&i| state.positions[i as usize]).collect(),
        supports: kept.iter().map(|&i| state.supports[i as usize].map(remap)).collect(),
    };
    let (blocking, blocking_span) = blocking_arch(&final_packing, opening);
    Ok(DischargeResult {
        exited,
        kept,
        jammed: !blocking.is_empty(),
        blocking,
        blocking_span,
        packing: final_packing,
        stats,
    })
}

/// The blocking arch of a packing at rest over `opening`: the arch containing the lowest
/// disk whose centre is over the opening (ties to the lower index), or that disk alone.
/// Every disk over the opening is held, through its supports, by a structure that spans
/// the opening, and the lowest one is the structure under which the gap is empty.
pub fn blocking_arch(packing: &Packing, opening: &Opening) -> (Vec<u32>, f64) {
    let lowest = (0..packing.len())
        .filter(|&i| opening.contains(packing.positions[i].x))
        .min_by(|&a, &b| packing.positions[a].y.total_cmp(&packing.positions[b].y).then(a.cmp(&b)));
    let Some(lowest) = lowest else {
        return (Vec::new(), 0.0);
    };
    find_arches(packing)
        .into_iter()
        .find(|a| a.members.contains(&(lowest as u32)))
        .map(|a| (a.members, a.span))
        .unwrap_or((vec![lowest as u32], 0.0))
}

/// One discharge per (packing, opening) pair, in parallel on `threads` threads. Pair
/// `k = packing_index * openings.len() + opening_index` draws from
/// [`Rng::stream`]`(seed, first_stream + k)`; results come back in that order whatever
/// the threads. A batch that starts at packing `i` of a larger set passes
/// `first_stream = i * openings.len()` and gets what the whole set's call gives.
pub fn discharge_all(
    packings: &[Packing],
    openings: &[Opening],
    params: &DepositParams,
    seed: u64,
    first_stream: u64,
    threads: usize,
    interrupt: &dyn Interrupt,
) -> Result<Vec<DischargeResult>> {
    let pairs = packings.len() * openings.len();
    thread_pool(threads)?.install(|| {
        (0..pairs)
            .into_par_iter()
            .map(|k| {
                let (p, o) = (k / openings.len(), k % openings.len());
                discharge(
                    &packings[p],
                    &openings[o],
                    params,
                    &mut Rng::stream(seed, first_stream + k as u64),
                    interrupt,
                )
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Kernel, Model, NeverInterrupt, Point, deposit, random_initial};

    /// The deposition parameters of the plain kernel at step `delta`, the default rules
    /// otherwise.
    fn plain(delta: f64) -> DepositParams {
        Model { delta, kernel: Kernel::Plain, ..Model::default() }.deposit_params().unwrap()
    }

    fn deposited(n: usize, width: f64, seed: u64) -> Packing {
        let pos = random_initial(n, width, 0.35, &mut Rng::new(seed)).unwrap();
        let mut p = Packing::unsupported(width, pos).unwrap();
        deposit(&mut p, &plain(0.0062), &mut Rng::new(seed), &NeverInterrupt).unwrap();
        p
    }

    #[test]
    fn recording_snapshots_changes_nothing() {
        let p = deposited(150, 8.0, 4);
        let opening = Opening { aperture: 2.5, center: 4.0 };
        let params = plain(0.02);
        let plain = discharge(&p, &opening, &params, &mut Rng::new(1), &NeverInterrupt).unwrap();
        let mut frames = Frames::every(10);
        let recorded =
            discharge_recorded(&p, &opening, &[], &params, &mut Rng::new(1), &NeverInterrupt, Some(&mut frames))
                .unwrap();
        assert_eq!(plain, recorded);
        assert!(frames.positions.len() > 2);
        assert_eq!(frames.positions[0], p.positions);
        assert_eq!(*frames.exited.last().unwrap(), plain.exited.len());
        assert!(frames.exited.windows(2).all(|w| w[0] <= w[1]));
        let fast = DepositParams { kernel: Kernel::Fast, ..params };
        let mut frames = Frames::every(10);
        assert!(
            discharge_recorded(&p, &opening, &[], &fast, &mut Rng::new(1), &NeverInterrupt, Some(&mut frames)).is_err()
        );
    }

    #[test]
    fn avalanche_counts_removed_disks_and_leaves_a_valid_packing() {
        let p = deposited(400, 12.0, 1);
        for (d, seed) in [(2.0, 0), (2.5, 1), (3.0, 2)] {
            let opening = Opening { aperture: d, center: 6.0 };
            let r = discharge(&p, &opening, &plain(0.0062), &mut Rng::new(seed), &NeverInterrupt).unwrap();
            assert_eq!(r.exited.len() + r.packing.len(), p.len());
            r.packing.check_deposited().unwrap();
            assert_eq!(r.jammed, !r.blocking.is_empty());
        }
    }

    #[test]
    fn falling_through_leaves_valid_packings_with_both_kernels() {
        // exit_rule = "fall_through": leaving disks fall below the base before they go;
        // nothing may be left below the base level, and every disk is counted once.
        let p = deposited(400, 12.0, 5);
        for kernel in [Kernel::Plain, Kernel::Fast] {
            for (d, seed) in [(2.0, 0), (2.75, 1), (4.0, 2)] {
                let model = Model { kernel, exit_rule: crate::ExitRule::FallThrough, ..Model::default() };
                let params = model.discharge_params().unwrap();
                let opening = Opening { aperture: d, center: 6.0 };
                let r = discharge(&p, &opening, &params, &mut Rng::new(seed), &NeverInterrupt).unwrap();
                assert_eq!(r.exited.len() + r.packing.len(), p.len());
                r.packing.check_deposited().unwrap();
                assert!(r.packing.positions.iter().all(|q| q.y >= 0.5));
                assert_eq!(r.jammed, !r.blocking.is_empty());
            }
        }
    }

    #[test]
    fn opening_wider_than_the_box_empties_it() {
        let p = deposited(200, 8.0, 2);
        let opening = Opening { aperture: 8.0, center: 4.0 };
        let r = discharge(&p, &opening, &plain(0.02), &mut Rng::new(0), &NeverInterrupt).unwrap();
        assert!(r.packing.len() <= 2, "{} left", r.packing.len());
    }

    #[test]
    fn single_disk_over_a_narrow_gap_blocks_it() {
        // A disk resting on two base disks whose centres are outside a gap of width 1.
        let pos = vec![Point::new(1.0, 0.5), Point::new(2.2, 0.5), Point::new(1.6, 1.3)];
        let sup =
            vec![[Support::Base, Support::None], [Support::Base, Support::None], [Support::Disk(0), Support::Disk(1)]];
        let p = Packing::new(5.0, pos, sup).unwrap();
        let r = discharge(&p, &Opening { aperture: 1.0, center: 1.6 }, &plain(0.01), &mut Rng::new(0), &NeverInterrupt)
            .unwrap();
        assert!(r.exited.is_empty() && r.jammed);
        assert_eq!(r.blocking, vec![2]);
    }

    #[test]
    fn removing_the_blocking_arch_lets_the_flow_resume() {
        let p = deposited(400, 12.0, 4);
        let opening = Opening { aperture: 2.0, center: 6.0 };
        let params = plain(0.0062);
        let mut current = discharge(&p, &opening, &params, &mut Rng::new(0), &NeverInterrupt).unwrap();
        let mut resumed = 0;
        for k in 1..6 {
            if !current.jammed {
                break;
            }
            let before = current.packing.len();
            let next = discharge_after_removing(
                &current.packing,
                &opening,
                &current.blocking,
                &params,
                &mut Rng::new(k),
                &NeverInterrupt,
            )
            .unwrap();
            assert_eq!(next.packing.len() + next.exited.len() + current.blocking.len(), before);
            next.packing.check_deposited().unwrap();
            resumed += usize::from(!next.exited.is_empty());
            current = next;
        }
        assert!(resumed > 0);
    }

    #[test]
    fn bad_openings() {
        let p = deposited(50, 6.0, 3);
        let params = plain(0.02);
        for o in [
            Opening { aperture: 0.0, center: 3.0 },
            Opening { aperture: f64::NAN, center: 3.0 },
            Opening { aperture: 2.0, center: 7.0 },
        ] {
            assert!(discharge(&p, &o, &params, &mut Rng::new(0), &NeverInterrupt).is_err());
        }
        let loose = Packing::unsupported(6.0, vec![Point::new(3.0, 4.0)]).unwrap();
        assert!(
            discharge(&loose, &Opening { aperture: 2.0, center: 3.0 }, &params, &mut Rng::new(0), &NeverInterrupt)
                .is_err()
        );
    }
}
