//! Discharge through an opening in the base, and the blocking arch that stops it
//! (`docs/reference/model.md`, "Discharge"), one at a time or in parallel batches
//! (whose streams [`crate::streams`] picks).

use crate::arches::{Arch, find_arches};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::interrupt::Interrupt;
#[cfg(test)]
use crate::kernel::flow_through_opening;
use crate::kernel::{DepositParams, DepositStats, FlowOptions, Frames, Recirculation, flow_through_opening_timed};
use crate::math::Point;
use crate::packing::Packing;
use crate::rng::Rng;
use crate::streams::BatchStreams;
use crate::support::Support;
use crate::threads::thread_pool;

pub use crate::opening::Opening;

/// The blocking arch of one opening of a discharge.
#[derive(Clone, Debug, PartialEq)]
pub struct Blocking {
    /// Indices in the final packing, left to right (empty when nothing is over the
    /// opening: it is not blocked).
    pub members: Vec<u32>,
    /// Horizontal span between the end centres (0 for a single disk or none).
    pub span: f64,
}

/// What a discharge produced.
#[derive(Clone, Debug, PartialEq)]
pub struct DischargeResult {
    /// Indices (in the input packing) of the disks that left, in the order they left.
    pub exited: Vec<u32>,
    /// The opening each disk of [`DischargeResult::exited`] left by: its index in the
    /// discharge's list of openings (all 0 with one opening).
    pub exit_openings: Vec<u32>,
    /// Where each disk of [`DischargeResult::exited`] was when it left (its centre
    /// over its opening).
    pub exit_positions: Vec<Point>,
    /// Indices (in the input packing) of the disks left in the box, in increasing order;
    /// disk `k` of [`DischargeResult::packing`] is disk `kept[k]` of the input.
    pub kept: Vec<u32>,
    /// The final packing (re-indexed, supports remapped).
    pub packing: Packing,
    /// Whether the flow was stopped by a structure over every opening (with one
    /// opening: over the opening).
    pub jammed: bool,
    /// The blocking arch, as indices in the final packing, left to right (empty if
    /// nothing is over an opening): with one opening, the arch containing the lowest
    /// disk whose centre is over the opening, or that disk alone if it is in no arch;
    /// with several, the disks of every opening's blocking arch
    /// ([`DischargeResult::blocking_arches`]), each once, in the openings' order (what
    /// must be removed to unblock them all).
    pub blocking: Vec<u32>,
    /// Horizontal span of the blocking arch (0 for a single disk); with several
    /// openings, the largest of their blocking arches' spans.
    pub blocking_span: f64,
    /// The blocking arch of each opening, in the order of the openings (one entry with
    /// one opening, the same as [`DischargeResult::blocking`]).
    pub blocking_arches: Vec<Blocking>,
    /// The deposition's counts.
    pub stats: DepositStats,
    /// Aligned with [`DischargeResult::exited`]: the sweeps elapsed when each disk left
    /// (1 for the first sweep; the fast kernel's skipped sweeps counted, so the model's
    /// time of an exit is this × δ). All 0 under the random move order (no sweeps).
    pub exit_sweeps: Vec<u64>,
    /// Sweeps elapsed until every disk was at rest, skipped ones counted (0 under the
    /// random move order).
    pub elapsed_sweeps: u64,
    /// Under [`DischargeOptions::recirculation`], the openings closed after
    /// [`Recirculation::stop_after`] disks out: the flow ended at rest, not jammed, and
    /// no blocking arch is named.
    pub stopped: bool,
}

/// What a discharge does besides letting the packing flow through its openings, as one
/// value with defaults that a caller changes field by field
/// (`DischargeOptions { remove: &blocking, ..DischargeOptions::default() }`). The default
/// removes nothing and records nothing: a plain discharge.
#[derive(Debug, Default)]
pub struct DischargeOptions<'a> {
    /// Disks taken out of the packing before the flow (the repeated protocol breaks a
    /// blocking arch this way). Removed disks are in neither [`DischargeResult::exited`]
    /// nor [`DischargeResult::kept`]. None by default.
    pub remove: &'a [u32],
    /// Where to record snapshots of the flow ([`Frames`]: plain or fast kernel, sweeps
    /// move order; the result is the same as without). None by default.
    pub frames: Option<&'a mut Frames>,
    /// Put every disk out back in above the free surface while the silo flows
    /// ([`Recirculation`]): the disks out stay in the packing under their indices (a
    /// disk may leave several times), and so do the disks removed first. None by
    /// default.
    pub recirculation: Option<Recirculation>,
}

/// Opens every one of `openings` at once (left to right, not overlapping:
/// [`Opening::check_all`]; one for the paper's discharge) under a deposited `packing`,
/// after taking out the disks [`DischargeOptions::remove`], and lets it flow until every
/// remaining disk is stable. Disks that reach the bottom with their centre in an
/// opening's interval leave the box, even if their surface touches the edge; the exit
/// rule at each opening is the one opening's. The discharge has jammed when every
/// opening is blocked ([`DischargeResult::blocking_arches`]).
///
/// Only the disks that move cost anything: the disks set moving are those on the base
/// over an opening, and the dynamics wakes only the disks whose supports move.
pub fn discharge(
    packing: &Packing,
    openings: &[Opening],
    params: &DepositParams,
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
    options: DischargeOptions<'_>,
) -> Result<DischargeResult> {
    let DischargeOptions { remove, frames, recirculation } = options;
    Opening::check_all(openings, packing.width)?;
    packing.bodies.check_openings(openings, packing.width)?;
    packing.check_deposited()?;
    if let Some(&bad) = remove.iter().find(|&&i| i as usize >= packing.len()) {
        return Err(Error::InvalidParameter(format!("cannot remove disk {bad}: there are {} disks", packing.len())));
    }
    let mut state = packing.clone();
    for (p, s) in state.positions.iter().zip(state.supports.iter_mut()) {
        if s[0] == Support::Base && openings.iter().any(|o| o.contains(p.x)) {
            *s = [Support::None; 2];
        }
    }
    let intervals: Vec<(f64, f64)> = openings.iter().map(Opening::interval).collect();
    let flow_options = FlowOptions { remove_first: remove, frames, recirculation };
    let flow = flow_through_opening_timed(&mut state, params, &intervals, rng, interrupt, flow_options)?;
    let (stats, exited, exit_sweeps, elapsed_sweeps) = (flow.stats, flow.exited, flow.exit_sweeps, flow.elapsed_sweeps);
    // A disk leaves where it stands over an opening, and the openings are apart, so its
    // centre names the one it left by.
    let exit_positions: Vec<Point> = flow.exit_positions;
    let exit_openings = exit_positions.iter().map(|p| opening_of(openings, p.x)).collect();
    let mut gone = vec![false; state.len()];
    if recirculation.is_none() {
        for &i in exited.iter().chain(remove) {
            gone[i as usize] = true;
        }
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
        radii: kept.iter().map(|&i| state.radii[i as usize]).collect(),
    };
    let blocking_arches: Vec<Blocking> = if flow.stopped {
        // Closed, not blocked: nothing over an opening is an arch that stopped it.
        openings.iter().map(|_| Blocking { members: Vec::new(), span: 0.0 }).collect()
    } else if openings.len() == 1 {
        let (members, span) = blocking_arch(&final_packing, &openings[0]);
        vec![Blocking { members, span }]
    } else {
        // The arches are found once for every opening.
        let arches = find_arches(&final_packing);
        openings.iter().map(|o| blocking_among(&final_packing, o, &arches)).collect()
    };
    let jammed = !flow.stopped && blocking_arches.iter().all(|b| !b.members.is_empty());
    let mut blocking: Vec<u32> = Vec::new();
    for b in &blocking_arches {
        for &m in &b.members {
            if !blocking.contains(&m) {
                blocking.push(m);
            }
        }
    }
    let blocking_span = blocking_arches.iter().map(|b| b.span).fold(0.0, f64::max);
    Ok(DischargeResult {
        exited,
        exit_openings,
        exit_positions,
        kept,
        jammed,
        blocking,
        blocking_span,
        blocking_arches,
        packing: final_packing,
        stats,
        exit_sweeps,
        elapsed_sweeps,
        stopped: flow.stopped,
    })
}

/// The index of the opening over which a centre at `x` stands (the nearest, should
/// none contain it: the kernel only lets disks leave over one).
fn opening_of(openings: &[Opening], x: f64) -> u32 {
    let distance = |o: &Opening| {
        let (lo, hi) = o.interval();
        (lo - x).max(x - hi).max(0.0)
    };
    let mut best = 0;
    for (k, o) in openings.iter().enumerate() {
        if distance(o) < distance(&openings[best]) {
            best = k;
        }
    }
    best as u32
}

/// [`blocking_arch`] with the packing's arches already found.
fn blocking_among(packing: &Packing, opening: &Opening, arches: &[Arch]) -> Blocking {
    let Some(lowest) = lowest_over(packing, opening) else {
        return Blocking { members: Vec::new(), span: 0.0 };
    };
    arches
        .iter()
        .find(|a| a.members.contains(&lowest))
        .map(|a| Blocking { members: a.members.clone(), span: a.span })
        .unwrap_or(Blocking { members: vec![lowest], span: 0.0 })
}

/// The lowest disk whose centre is over `opening` (ties to the lower index).
fn lowest_over(packing: &Packing, opening: &Opening) -> Option<u32> {
    (0..packing.len())
        .filter(|&i| opening.contains(packing.positions[i].x))
        .min_by(|&a, &b| packing.positions[a].y.total_cmp(&packing.positions[b].y).then(a.cmp(&b)))
        .map(|i| i as u32)
}

/// The blocking arch of a packing at rest over `opening`: the arch containing the lowest
/// disk whose centre is over the opening (ties to the lower index), or that disk alone.
/// Every disk over the opening is held, through its supports, by a structure that spans
/// the opening, and the lowest one is the structure under which the gap is empty.
pub fn blocking_arch(packing: &Packing, opening: &Opening) -> (Vec<u32>, f64) {
    let Some(lowest) = lowest_over(packing, opening) else {
        return (Vec::new(), 0.0);
    };
    find_arches(packing)
        .into_iter()
        .find(|a| a.members.contains(&lowest))
        .map(|a| (a.members, a.span))
        .unwrap_or((vec![lowest], 0.0))
}

/// One discharge per (packing, opening) pair, in parallel on `threads` threads; pair
/// `k = packing_index * openings.len() + opening_index` of the result is the discharge
/// of `packings[packing_index]` through `openings[opening_index]`, whatever the threads.
/// Each draws from the stream `streams` gives it ([`BatchStreams::rng`]): by identity
/// (the default scheme), its packing's index in the whole set (`first_packing` +
/// its index here) and its opening decide it, so a set discharged in batches, or
/// through more, fewer or reordered openings, gives each pair the same discharge.
pub fn discharge_all(
    packings: &[Packing],
    openings: &[Opening],
    params: &DepositParams,
    streams: &BatchStreams,
    threads: usize,
    interrupt: &dyn Interrupt,
) -> Result<Vec<DischargeResult>> {
    let pairs = packings.len() * openings.len();
    // Every stream is made before any work, so that an index out of range fails at once.
    let rngs: Vec<Rng> =
        (0..pairs).map(|k| streams.rng(k / openings.len(), openings, k % openings.len())).collect::<Result<_>>()?;
    thread_pool(threads)?.install(|| {
        rngs.into_par_iter()
            .enumerate()
            .map(|(k, mut rng)| {
                let (p, o) = (k / openings.len(), k % openings.len());
                discharge(
                    &packings[p],
                    std::slice::from_ref(&openings[o]),
                    params,
                    &mut rng,
                    interrupt,
                    DischargeOptions::default(),
                )
            })
            .collect()
    })
}

/// [`discharge_all`] with each item a group of openings open at once (a group of one
/// is that opening's discharge, bit for bit, stream included): item
/// `k = packing_index * groups.len() + group_index` of the result is the discharge of
/// `packings[packing_index]` through every opening of `groups[group_index]`. By
/// identity a group's stream is [`crate::streams::discharge_stream`] of its
/// openings in order.
pub fn discharge_groups(
    packings: &[Packing],
    groups: &[Vec<Opening>],
    params: &DepositParams,
    streams: &BatchStreams,
    threads: usize,
    interrupt: &dyn Interrupt,
) -> Result<Vec<DischargeResult>> {
    let items = packings.len() * groups.len();
    let rngs: Vec<Rng> = (0..items)
        .map(|k| streams.rng_through(k / groups.len(), &groups[k % groups.len()], groups.len(), k % groups.len()))
        .collect::<Result<_>>()?;
    thread_pool(threads)?.install(|| {
        rngs.into_par_iter()
            .enumerate()
            .map(|(k, mut rng)| {
                let (p, g) = (k / groups.len(), k % groups.len());
                discharge(&packings[p], &groups[g], params, &mut rng, interrupt, DischargeOptions::default())
            })
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::streams::{DischargeStreams, discharge_stream};
    use crate::{FixedBodies, Kernel, Model, NeverInterrupt, Point, deposit, random_initial};

    /// The deposition parameters of the plain kernel at step `delta`, the default rules
    /// otherwise.
    fn plain(delta: f64) -> DepositParams {
        Model { delta, kernel: Kernel::Plain, ..Model::default() }.deposit_params().unwrap()
    }

    fn deposited(n: usize, width: f64, seed: u64) -> Packing {
        let pos =
            random_initial(n, width, &FixedBodies::none(), 0.35, None, &mut Rng::new(seed), &NeverInterrupt).unwrap();
        let mut p = Packing::new(width, FixedBodies::none(), pos, None, None).unwrap();
        deposit(&mut p, &plain(0.0062), &mut Rng::new(seed), &NeverInterrupt).unwrap();
        p
    }

    #[test]
    fn recording_snapshots_changes_nothing() {
        let p = deposited(150, 8.0, 4);
        let opening = Opening { aperture: 2.5, center: 4.0 };
        for kernel in [Kernel::Plain, Kernel::Fast] {
            let params = DepositParams { kernel, ..plain(0.02) };
            let unrecorded =
                discharge(&p, &[opening], &params, &mut Rng::new(1), &NeverInterrupt, DischargeOptions::default())
                    .unwrap();
            for every in [1, 10] {
                let mut frames = Frames::every(every);
                let recorded = discharge(
                    &p,
                    &[opening],
                    &params,
                    &mut Rng::new(1),
                    &NeverInterrupt,
                    DischargeOptions { frames: Some(&mut frames), ..DischargeOptions::default() },
                )
                .unwrap();
                assert_eq!(unrecorded, recorded);
                assert!(frames.positions.len() > 2);
                assert_eq!(frames.positions[0], p.positions);
                assert_eq!(*frames.exited.last().unwrap(), unrecorded.exited.len());
                assert!(frames.exited.windows(2).all(|w| w[0] <= w[1]));
                assert_no_jumps(&frames, params.delta, &format!("{kernel:?}"));
            }
        }
        let random = DepositParams {
            rules: crate::Rules { move_order: crate::MoveOrder::RandomPick, ..plain(0.02).rules },
            ..plain(0.02)
        };
        let mut frames = Frames::every(10);
        assert!(
            discharge(
                &p,
                &[opening],
                &random,
                &mut Rng::new(1),
                &NeverInterrupt,
                DischargeOptions { frames: Some(&mut frames), ..DischargeOptions::default() }
            )
            .is_err()
        );
    }

    #[test]
    fn exit_sweeps_are_the_sweeps_the_snapshots_see_the_disks_leave_at() {
        // A snapshot every sweep counts the disks out by then: disk k of the exit order
        // left at the first sweep whose snapshot counts more than k.
        let p = deposited(300, 10.0, 7);
        let opening = Opening { aperture: 3.0, center: 5.0 };
        for kernel in [Kernel::Plain, Kernel::Fast] {
            let params = DepositParams { kernel, ..plain(0.02) };
            let mut frames = Frames::every(1);
            let options = DischargeOptions { frames: Some(&mut frames), ..DischargeOptions::default() };
            let r = discharge(&p, &[opening], &params, &mut Rng::new(3), &NeverInterrupt, options).unwrap();
            assert!(r.exited.len() > 3, "{kernel:?}: {}", r.exited.len());
            assert_eq!(r.exit_sweeps.len(), r.exited.len());
            for (k, &t) in r.exit_sweeps.iter().enumerate() {
                let seen = frames.exited.iter().position(|&out| out > k).unwrap() as u64;
                assert_eq!(t, seen, "{kernel:?}: disk {k} of the exit order");
            }
            assert!(r.exit_sweeps.windows(2).all(|w| w[0] <= w[1]));
            assert!(*r.exit_sweeps.last().unwrap() <= r.elapsed_sweeps);
            // Every sweep is counted, the fast kernel's skipped ones too: a snapshot at
            // sweeps 0, 1, ..., the last, and one more when the flow stops.
            assert_eq!(r.elapsed_sweeps, frames.positions.len() as u64 - 2);
            if kernel == Kernel::Plain {
                assert_eq!(r.elapsed_sweeps, r.stats.sweeps);
            }
        }
    }

    #[test]
    fn snapshots_show_the_fast_kernel_s_lazy_disks_where_their_falls_are() {
        // A deposit from a loose placement through an opening: most of it is free
        // fall, which the fast kernel runs lazily and skips sweeps of.
        let loose =
            random_initial(300, 10.0, &FixedBodies::none(), 0.2, None, &mut Rng::new(3), &NeverInterrupt).unwrap();
        let params = DepositParams { kernel: Kernel::Fast, ..plain(0.02) };
        let flow = |frames: Option<&mut Frames>| {
            let mut p = Packing::new(10.0, FixedBodies::none(), loose.clone(), None, None).unwrap();
            let interval = [(4.0, 6.0)];
            let (stats, _) =
                flow_through_opening(&mut p, &params, &interval, &[], &mut Rng::new(1), &NeverInterrupt, frames)
                    .unwrap();
            (stats, p)
        };
        for every in [1, 7] {
            let mut frames = Frames::every(every);
            let (stats, p) = flow(Some(&mut frames));
            assert!(stats.lazy_falls > 1000 && stats.sweeps < frames.positions.len() as u64 * every, "{stats:?}");
            assert_eq!(flow(None), (stats, p));
            assert_no_jumps(&frames, params.delta, "fast");
        }
    }

    /// Between two snapshots (the last excepted: it is taken when the flow stops) no
    /// disk moves more than one step of `delta` a sweep: the fast kernel's lazy disks are
    /// shown where their falls are, not where they were stored.
    fn assert_no_jumps(frames: &Frames, delta: f64, what: &str) {
        let reach = frames.every as f64 * delta * 1.000_001;
        for w in frames.positions[..frames.positions.len() - 1].windows(2) {
            let worst = w[0].iter().zip(&w[1]).map(|(a, b)| (*b - *a).norm()).fold(0.0, f64::max);
            assert!(worst <= reach, "{what}, every {}: a disk moved {worst} > {reach}", frames.every);
        }
    }

    #[test]
    fn a_discharge_s_stream_is_its_identity_not_its_place() {
        let packings: Vec<Packing> = (0..3).map(|s| deposited(150, 8.0, 10 + s)).collect();
        let four: Vec<Opening> = [2.0, 2.25, 2.5, 2.75].map(|d| Opening { aperture: d, center: 4.0 }).to_vec();
        let params = DepositParams { kernel: Kernel::Fast, ..plain(0.02) };
        let streams = BatchStreams { seed: 5, first_packing: 0, scheme: DischargeStreams::ByIdentity };
        let all = discharge_all(&packings, &four, &params, &streams, 2, &NeverInterrupt).unwrap();
        // One opening alone, the openings reversed, and the set in two batches.
        let reversed: Vec<Opening> = four.iter().rev().copied().collect();
        let back = discharge_all(&packings, &reversed, &params, &streams, 1, &NeverInterrupt).unwrap();
        for (i, o) in four.iter().enumerate() {
            let alone = discharge_all(&packings, &[*o], &params, &streams, 1, &NeverInterrupt).unwrap();
            for p in 0..3 {
                assert_eq!(alone[p], all[p * 4 + i]);
                assert_eq!(back[p * 4 + 3 - i], all[p * 4 + i]);
                // One discharge with its stream is its row.
                let one = discharge(
                    &packings[p],
                    std::slice::from_ref(o),
                    &params,
                    &mut discharge_stream(5, p as u64, std::slice::from_ref(o)),
                    &NeverInterrupt,
                    DischargeOptions::default(),
                );
                assert_eq!(one.unwrap(), all[p * 4 + i]);
            }
        }
        let tail = BatchStreams { first_packing: 1, ..streams };
        assert_eq!(discharge_all(&packings[1..], &four, &params, &tail, 2, &NeverInterrupt).unwrap(), all[4..]);
        // The scheme of granjam 0.1: pair k draws from stream first + k.
        let index = BatchStreams { scheme: DischargeStreams::ByIndex, first_packing: 2, ..streams };
        let old = discharge_all(&packings[..2], &four[..2], &params, &index, 2, &NeverInterrupt).unwrap();
        for (k, r) in old.iter().enumerate() {
            let rng = &mut Rng::stream(5, 4 + k as u64);
            assert_eq!(
                *r,
                discharge(
                    &packings[k / 2],
                    std::slice::from_ref(&four[k % 2]),
                    &params,
                    rng,
                    &NeverInterrupt,
                    DischargeOptions::default()
                )
                .unwrap()
            );
        }
    }

    #[test]
    fn two_openings_drain_their_own_columns_and_jam_when_both_are_blocked() {
        let p = deposited(400, 16.0, 6);
        let two = [Opening { aperture: 2.0, center: 4.0 }, Opening { aperture: 2.5, center: 12.0 }];
        for kernel in [Kernel::Plain, Kernel::Fast] {
            for exit_rule in [crate::ExitRule::AtBase, crate::ExitRule::FallThrough] {
                let params = Model { kernel, exit_rule, ..Model::default() }.discharge_params().unwrap();
                let mut by_opening = [0usize; 2];
                for seed in 0..6 {
                    let r =
                        discharge(&p, &two, &params, &mut Rng::new(seed), &NeverInterrupt, DischargeOptions::default())
                            .unwrap();
                    r.packing.check_deposited().unwrap();
                    assert_eq!(r.exited.len() + r.packing.len(), p.len());
                    assert_eq!((r.exit_openings.len(), r.exit_positions.len()), (r.exited.len(), r.exited.len()));
                    for (&o, q) in r.exit_openings.iter().zip(&r.exit_positions) {
                        let (lo, hi) = two[o as usize].interval();
                        assert!(q.x >= lo && q.x <= hi, "{q:?} left by {o}");
                        by_opening[o as usize] += 1;
                    }
                    assert_eq!(r.blocking_arches.len(), 2);
                    for (b, o) in r.blocking_arches.iter().zip(&two) {
                        assert_eq!(*b, {
                            let (members, span) = blocking_arch(&r.packing, o);
                            Blocking { members, span }
                        });
                    }
                    assert_eq!(r.jammed, r.blocking_arches.iter().all(|b| !b.members.is_empty()));
                    let spans = r.blocking_arches.iter().map(|b| b.span).fold(0.0, f64::max);
                    assert_eq!(r.blocking_span, spans);
                    for b in &r.blocking_arches {
                        assert!(b.members.iter().all(|m| r.blocking.contains(m)));
                    }
                }
                assert!(by_opening[0] > 0 && by_opening[1] > 0, "{kernel:?} {exit_rule:?}: {by_opening:?}");
            }
        }
    }

    #[test]
    fn a_group_of_one_is_the_one_opening_discharge() {
        let packings: Vec<Packing> = (0..2).map(|s| deposited(150, 8.0, 20 + s)).collect();
        let one = [Opening { aperture: 2.5, center: 4.0 }];
        let params = plain(0.02);
        let streams = BatchStreams { seed: 9, first_packing: 3, scheme: DischargeStreams::ByIdentity };
        let all = discharge_all(&packings, &one, &params, &streams, 1, &NeverInterrupt).unwrap();
        let groups = discharge_groups(&packings, &[one.to_vec()], &params, &streams, 2, &NeverInterrupt).unwrap();
        assert_eq!(all, groups);
        // A group of two draws the stream of its openings in order.
        let two = vec![Opening { aperture: 2.0, center: 2.0 }, Opening { aperture: 2.0, center: 6.0 }];
        let g = discharge_groups(&packings, std::slice::from_ref(&two), &params, &streams, 1, &NeverInterrupt).unwrap();
        let rng = &mut crate::streams::discharge_stream(9, 4, &two);
        assert_eq!(
            g[1],
            discharge(&packings[1], &two, &params, rng, &NeverInterrupt, DischargeOptions::default()).unwrap()
        );
    }

    #[test]
    fn openings_open_at_once_must_be_apart_and_on_the_base() {
        let p = deposited(50, 6.0, 3);
        let params = plain(0.02);
        let run = |openings: &[Opening]| {
            discharge(&p, openings, &params, &mut Rng::new(0), &NeverInterrupt, DischargeOptions::default()).map(|_| ())
        };
        let o = |aperture, center| Opening { aperture, center };
        for (openings, words) in [
            (vec![o(2.0, 2.0), o(2.0, 3.5)], "overlap"),
            (vec![o(2.0, 2.0), o(2.0, 4.0)], "overlap"),
            (vec![o(2.0, 5.0), o(1.0, 1.0)], "left to right"),
            (vec![o(1.0, 1.0), o(2.0, 7.0)], "base"),
            (vec![], "needs an opening"),
        ] {
            let message = run(&openings).unwrap_err().to_string();
            assert!(message.contains(words), "{openings:?}: {message}");
        }
        // At a wall: the interval may pass it.
        run(&[o(1.5, 0.0), o(1.5, 6.0)]).unwrap();
    }

    #[test]
    fn avalanche_counts_removed_disks_and_leaves_a_valid_packing() {
        let p = deposited(400, 12.0, 1);
        for (d, seed) in [(2.0, 0), (2.5, 1), (3.0, 2)] {
            let opening = Opening { aperture: d, center: 6.0 };
            let r = discharge(
                &p,
                &[opening],
                &plain(0.0062),
                &mut Rng::new(seed),
                &NeverInterrupt,
                DischargeOptions::default(),
            )
            .unwrap();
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
                let r = discharge(
                    &p,
                    &[opening],
                    &params,
                    &mut Rng::new(seed),
                    &NeverInterrupt,
                    DischargeOptions::default(),
                )
                .unwrap();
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
        let r = discharge(&p, &[opening], &plain(0.02), &mut Rng::new(0), &NeverInterrupt, DischargeOptions::default())
            .unwrap();
        assert!(r.packing.len() <= 2, "{} left", r.packing.len());
    }

    #[test]
    fn single_disk_over_a_narrow_gap_blocks_it() {
        // A disk resting on two base disks whose centres are outside a gap of width 1.
        let pos = vec![Point::new(1.0, 0.5), Point::new(2.2, 0.5), Point::new(1.6, 1.3)];
        let sup =
            vec![[Support::Base, Support::None], [Support::Base, Support::None], [Support::Disk(0), Support::Disk(1)]];
        let p = Packing::new(5.0, FixedBodies::none(), pos, Some(sup), None).unwrap();
        let r = discharge(
            &p,
            &[Opening { aperture: 1.0, center: 1.6 }],
            &plain(0.01),
            &mut Rng::new(0),
            &NeverInterrupt,
            DischargeOptions::default(),
        )
        .unwrap();
        assert!(r.exited.is_empty() && r.jammed);
        assert_eq!(r.blocking, vec![2]);
    }

    #[test]
    fn removing_the_blocking_arch_lets_the_flow_resume() {
        let p = deposited(400, 12.0, 4);
        let opening = Opening { aperture: 2.0, center: 6.0 };
        let params = plain(0.0062);
        let mut current =
            discharge(&p, &[opening], &params, &mut Rng::new(0), &NeverInterrupt, DischargeOptions::default()).unwrap();
        let mut resumed = 0;
        for k in 1..6 {
            if !current.jammed {
                break;
            }
            let before = current.packing.len();
            let next = discharge(
                &current.packing,
                &[opening],
                &params,
                &mut Rng::new(k),
                &NeverInterrupt,
                DischargeOptions { remove: &current.blocking, ..DischargeOptions::default() },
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
            assert!(
                discharge(&p, &[o], &params, &mut Rng::new(0), &NeverInterrupt, DischargeOptions::default()).is_err()
            );
        }
        let loose = Packing::new(6.0, FixedBodies::none(), vec![Point::new(3.0, 4.0)], None, None).unwrap();
        assert!(
            discharge(
                &loose,
                &[Opening { aperture: 2.0, center: 3.0 }],
                &params,
                &mut Rng::new(0),
                &NeverInterrupt,
                DischargeOptions::default()
            )
            .is_err()
        );
    }
}
