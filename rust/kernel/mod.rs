//! The Manna–Khakhar pseudo-dynamics: disks fall a length δ or roll an arc δ over
//! their one supporting disk until every disk is stable.
//!
//! Move order (`docs/reference/model.md`, "Move order"): the deposition runs in sweeps. A
//! sweep takes the unstable disks in increasing index, shuffles them with the
//! documented random stream ([`Rng::shuffle`]) and moves each once. Disks made
//! unstable during a sweep (a support of theirs moved) join the next sweep, so none
//! is ever lost. Deposition ends after the first sweep that leaves no disk unstable.
//!
//! Support rules (`docs/reference/model.md`, "Supports"):
//! - a falling disk's first contact (base or disk) becomes its first support; the
//!   base makes it stable;
//! - a rolling disk's first contact (disk or wall) becomes its second support if it
//!   lies on the other side of the centre from the first support (the disk is then
//!   stable, even when that contact is above its centre: a wedge); otherwise the lower
//!   of the two becomes the first support (ties to the new contact) and the disk goes
//!   on rolling; a disk exactly above its pivot that is stopped by a contact in the
//!   direction it rolls is held (the pivot counts as behind it);
//! - a disk whose sole support is a wall, or a disk whose centre is not strictly below
//!   its own, loses it and falls;
//! - when a disk is displaced, every disk it supported loses it: a first support is
//!   replaced by the second (if any) and the disk moves again.

mod moves;
mod random;
mod recirculation;
mod sweeps;

pub mod fast;

use crate::bodies::FixedBodies;
use crate::error::{Error, Result};
use crate::grid::CellGrid;
use crate::interrupt::{Interrupt, Poller};
use crate::math::Point;
use crate::packing::{Packing, UNIT_RADIUS};
use crate::rng::Rng;
use crate::rules::{ExitRule, Kernel, MoveOrder, RollArc, SupportLoss, check_kernel_order, check_step};
use crate::support::Support;
use fast::FreeFall;
pub use recirculation::Recirculation;
use recirculation::Reinsertion;

/// The open rule choices of the deposition (fields of [`crate::Model`], which makes
/// them: [`crate::Model::deposit_params`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rules {
    /// Move order.
    pub move_order: MoveOrder,
    /// Support loss.
    pub support_loss: SupportLoss,
    /// What an arc δ of a roll measures.
    pub roll_arc: RollArc,
    /// When a disk falling through the opening leaves the box.
    pub exit_rule: ExitRule,
}

impl Rules {
    /// The angle a roll step on a disk turns the centre by, for step `delta`.
    pub fn roll_angle(&self, delta: f64) -> f64 {
        match self.roll_arc {
            RollArc::Centre => delta,
            RollArc::Contact => 2.0 * delta,
        }
    }

    /// The angle a roll step on a fixed obstacle of radius `radius` turns the centre
    /// by: an arc δ of the centre's path (radius `0.5 + R`), `δ / (0.5 + R)`, or of the
    /// obstacle's surface, `δ / R`. On a disk (`R = 0.5`) these are
    /// [`Rules::roll_angle`]'s `δ` and `2δ`.
    pub fn roll_angle_on(&self, delta: f64, radius: f64) -> f64 {
        match self.roll_arc {
            RollArc::Centre => delta / (0.5 + radius),
            RollArc::Contact => delta / radius,
        }
    }

    /// The angle a roll step of a disk of radius `own` on a body of radius `radius` (a
    /// disk or an obstacle) turns the centre by: an arc δ of the centre's path, on the
    /// circle of radius `own + radius`, `δ / (own + radius)`, or of the support's
    /// surface, `δ / radius`. Between equal disks (`0.5 + 0.5 = 1`) these are
    /// [`Rules::roll_angle`]'s `δ` and `2δ`, bit for bit (a quotient by 1 or by 0.5 is
    /// exact), and on an obstacle [`Rules::roll_angle_on`]'s at `own = 0.5`.
    pub fn roll_angle_about(&self, delta: f64, own: f64, radius: f64) -> f64 {
        match self.roll_arc {
            RollArc::Centre => delta / (own + radius),
            RollArc::Contact => delta / radius,
        }
    }

    /// The longest displacement of one move among `bodies`: a fall of δ, a roll step on
    /// a disk (a chord shorter than its angle, the circle's radius being 1), or on an
    /// obstacle (at most `(0.5 + R)` times its angle, which never exceeds π). It sets the
    /// fast kernel's guard gap.
    pub fn longest_move(&self, delta: f64, bodies: &FixedBodies) -> f64 {
        let mut longest = delta.max(self.roll_angle(delta));
        for o in bodies.obstacles() {
            let r = o.contact_distance(0.5);
            longest = longest.max(r * self.roll_angle_on(delta, o.radius).min(std::f64::consts::PI));
        }
        longest
    }

    /// [`Rules::longest_move`] among disks of radii from `smallest` to `largest`: a fall
    /// of δ; a roll step of disk `i` on disk `j`, a chord shorter than its arc `(r_i +
    /// r_j) θ`, which is δ for `roll_arc="centre"` (θ = δ / (r_i + r_j)) and `(r_i + r_j) δ
    /// / r_j` for `"contact"` (θ = δ / r_j), longest for the largest disk on the smallest
    /// (`(1 + ratio) δ`; 2δ among equal disks); on an obstacle of radius R, at most `(r_i +
    /// R)` times its angle (at most π), longest for the largest disk. A roll onto the base
    /// or into a wall ends on the rolling circle within the step, and the tap's Monte
    /// Carlo moves happen before the deposition. It sets the fast kernel's guard gap.
    pub fn longest_move_among(&self, delta: f64, bodies: &FixedBodies, smallest: f64, largest: f64) -> f64 {
        let on_disk = match self.roll_arc {
            RollArc::Centre => delta,
            RollArc::Contact => (largest + smallest) * (delta / smallest),
        };
        let mut longest = delta.max(on_disk);
        for o in bodies.obstacles() {
            let r = o.contact_distance(largest);
            longest = longest.max(r * self.roll_angle_about(delta, largest, o.radius).min(std::f64::consts::PI));
        }
        longest
    }
}

/// Parameters of a deposition, made from a model ([`crate::Model::deposit_params`],
/// [`crate::Model::discharge_params`]), which holds their defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepositParams {
    /// Length of a fall step and arc length of a roll step, in diameters.
    pub delta: f64,
    /// Moves one disk may make before the deposition is declared stuck
    /// ([`Error::Stuck`]); `None` picks a cap far above what the dynamics needs (see
    /// [`DepositParams::move_cap`]).
    pub max_moves_per_disk: Option<u64>,
    /// The open rule choices.
    pub rules: Rules,
    /// The kernel that runs the dynamics.
    pub kernel: Kernel,
}

impl DepositParams {
    /// Checks the step ([`check_step`]) and the kernel against the move order
    /// ([`check_kernel_order`]): the fields are public, so parameters not made by
    /// [`crate::Model`] are checked again before they run.
    pub fn check(&self) -> Result<()> {
        check_step("delta", self.delta)?;
        check_kernel_order(self.kernel, self.rules.move_order)
    }

    /// Checks the parameters ([`DepositParams::check`]) and that the step can move a
    /// disk anywhere in a box `width` wide whose highest centre is at `top`
    /// ([`check_resolution`]).
    pub fn check_scene(&self, width: f64, top: f64) -> Result<()> {
        self.check()?;
        check_resolution(self.delta, width, top)?;
        if self.kernel == Kernel::Plain {
            check_plain_sweeps(self.delta, top)?;
        }
        Ok(())
    }

    /// The cap on moves per disk for a packing whose highest centre is at `top`: 50
    /// times the steps of a fall from the top plus a full turn of rolling. A disk
    /// needs about `top / δ` moves to fall and a few hundred more to roll into place.
    ///
    /// Finite for every scene [`DepositParams::check_scene`] accepts: δ is then above
    /// half the float spacing at `top` (so `top / δ < 2^54`) and at least
    /// [`crate::geometry::ZERO_MOVE`] (so `2π / δ < 6.3e12`), and the cap stays below
    /// 2^60 (`docs/reference/limits.md`). The saturating arithmetic only matters for parameters
    /// the checks refuse.
    pub fn move_cap(&self, top: f64) -> u64 {
        self.max_moves_per_disk.unwrap_or_else(|| {
            let steps = (top / self.delta).ceil() + (2.0 * std::f64::consts::PI / self.delta).ceil();
            (steps as u64).saturating_add(100).saturating_mul(50)
        })
    }
}

/// Half the spacing of the float64 numbers at `c` (`c >= 0` finite): the smallest
/// step that, subtracted from `c` or added to it, is sure to change it.
pub fn half_ulp(c: f64) -> f64 {
    let c = c.abs();
    0.5 * (f64::from_bits(c.to_bits() + 1) - c)
}

/// Checks that a step `delta` can move a disk at every coordinate of a box `width`
/// wide whose highest centre is at `top`: more than half the float spacing at the
/// largest coordinate, `max(width, top)`. A fall subtracts δ from `y` and a roll moves
/// the centre by δ along its arc (sideways at the top of the pivot), so a smaller δ is
/// rounded away: the disk never moves and the deposition runs into its move cap (a hang,
/// in practice). Issue 11, F4.
pub fn check_resolution(delta: f64, width: f64, top: f64) -> Result<()> {
    let largest = width.max(top);
    if !largest.is_finite() {
        return Err(Error::InvalidParameter(format!(
            "the disks' coordinates are not finite (highest centre {top:e}): a tap's expansion A·y overflowed float64; use a smaller tap amplitude"
        )));
    }
    let limit = half_ulp(largest);
    if delta <= limit {
        return Err(Error::InvalidParameter(format!(
            "delta = {delta:e} cannot move a disk at coordinate {largest:e}: it must exceed half the float64 spacing there ({limit:e}); use a larger delta, or a smaller box or lower centres"
        )));
    }
    Ok(())
}

/// The most sweeps the plain kernel is asked to run: a disk falls δ per sweep, so a
/// scene whose highest centre is at `top` takes about `(top − 0.5) / δ` sweeps to
/// settle. 1e9 sweeps of a lone disk take about a minute (measured: a drop from 1e6,
/// 1.6e8 sweeps, 8.8 s, `docs/reference/limits.md`), a pile's fall up to N times that. The fast
/// kernel needs no such limit: its free falls cost O(1) whatever their length.
pub const PLAIN_SWEEP_BUDGET: f64 = 1e9;

/// Refuses, before any work, a scene the plain kernel would take more than
/// [`PLAIN_SWEEP_BUDGET`] sweeps to settle (issue 20, item 4): a drop from 1e9 at the
/// paper's δ is 1.6e11 sweeps, days of work.
pub fn check_plain_sweeps(delta: f64, top: f64) -> Result<()> {
    let sweeps = (top - 0.5).max(0.0) / delta;
    if sweeps > PLAIN_SWEEP_BUDGET {
        return Err(Error::InvalidParameter(format!(
            "kernel='plain' would take about {sweeps:.2e} sweeps ((highest centre {top:e} - 0.5) / delta {delta:e}) to settle this scene, above its budget of {PLAIN_SWEEP_BUDGET:.0e} sweeps; use kernel='fast', whose free falls cost O(1), a larger delta, or lower centres"
        )));
    }
    Ok(())
}

/// Counts of what a deposition did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DepositStats {
    /// Moves attempted (falls, rolls and zero-length contacts).
    pub moves: u64,
    /// Fall steps that displaced a disk, one at a time.
    pub falls: u64,
    /// Fall steps the fast kernel advanced in bulk ([`Kernel::Fast`]; 0 for the plain
    /// kernel): `falls + lazy_falls` is comparable with the plain kernel's `falls`.
    pub lazy_falls: u64,
    /// Long lazy falls started by the fast kernel: falls of more than a diameter, from
    /// above [`fast::LONG_FALL_ABOVE`], each advanced in one step (0 for the plain kernel
    /// and for every scene whose disks stay below that height).
    pub long_falls: u64,
    /// Roll steps that displaced a disk.
    pub rolls: u64,
    /// Moves that found a contact at once and displaced nothing.
    pub zero_moves: u64,
    /// Sweeps over the unstable disks.
    pub sweeps: u64,
    /// Largest number of moves made by one disk.
    pub max_moves_of_a_disk: u64,
}

/// Deposits `packing` in place: moves its unstable disks until all are stable.
/// Existing supports are kept (a fresh deposit starts from none).
pub fn deposit(
    packing: &mut Packing,
    params: &DepositParams,
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
) -> Result<DepositStats> {
    params.check_scene(packing.width, top_of(packing))?;
    if packing.is_monodisperse() {
        deposit_with::<Equal>(packing, params, rng, interrupt)
    } else {
        deposit_with::<PerDisk>(packing, params, rng, interrupt)
    }
}

fn deposit_with<S: Sizes>(
    packing: &mut Packing,
    params: &DepositParams,
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
) -> Result<DepositStats> {
    let mut state = Deposition::<S>::new(packing, params);
    state.run(rng, interrupt)?;
    Ok(state.stats)
}

/// How a deposition reads the disks' radii, chosen once per deposition and compiled
/// into its moves (monomorphised): [`Equal`], every radius the constant 0.5, the paper's
/// box, whose arithmetic is then that of before radii, constants folded; or [`PerDisk`],
/// `Packing::radii`. Both compute the same bits for equal disks (the substitution rule,
/// `docs/reference/model.md`, "Disks of several sizes"); [`Equal`] spares the loads.
pub(crate) trait Sizes {
    /// Every disk has the radius 0.5.
    const EQUAL: bool;
}

/// Equal disks of diameter 1.
pub(crate) struct Equal;

impl Sizes for Equal {
    const EQUAL: bool = true;
}

/// A radius per disk.
pub(crate) struct PerDisk;

impl Sizes for PerDisk {
    const EQUAL: bool = false;
}

/// The highest centre of a packing (0.5, the lowest possible, if it is empty).
fn top_of(packing: &Packing) -> f64 {
    packing.positions.iter().map(|p| p.y).fold(0.5, f64::max)
}

/// Snapshots of a flow, for pictures of it: the positions every `every` sweeps (the
/// start and the end included), and how many disks had left by then. Recorded with the
/// sweeps move order only (the random move order has no sweeps), by either kernel: the
/// fast kernel's lazy disks are shown where their falls have brought them, and its
/// skipped sweeps have their snapshots too. Recording changes nothing in the flow.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frames {
    /// Sweeps between snapshots (>= 1).
    pub every: u64,
    /// The positions of every disk (exited disks where they left) at each snapshot.
    pub positions: Vec<Vec<Point>>,
    /// How many disks had left the box at each snapshot (the first of the exit order).
    pub exited: Vec<usize>,
}

impl Frames {
    /// An empty recording of a snapshot every `every` sweeps.
    pub fn every(every: u64) -> Frames {
        Frames { every: every.max(1), ..Frames::default() }
    }

    fn record(&mut self, positions: &[Point], exited: usize) {
        self.positions.push(positions.to_vec());
        self.exited.push(exited);
    }
}

/// Like [`deposit`], with a gap `[lo, hi]` in the base: a disk that reaches the bottom
/// (`y = 0.5`) with its centre in the gap leaves the box. Returns the counts and the
/// disks that left, in order; they stay in `packing` with supports `[Base, None]` and
/// their last position, and are out of the dynamics (the caller removes them).
///
/// The disks in `remove_first` are taken out before the dynamics starts (the disks they
/// held lose them); they are not among the returned exits.
pub fn deposit_through_opening(
    packing: &mut Packing,
    params: &DepositParams,
    opening: (f64, f64),
    remove_first: &[u32],
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
) -> Result<(DepositStats, Vec<u32>)> {
    flow_through_opening(packing, params, &[opening], remove_first, rng, interrupt, None)
}

/// [`deposit_through_opening`] with the gaps `openings` in the base (disjoint intervals
/// `[lo, hi]`, all open at once: a disk reaching the bottom with its centre in any of
/// them leaves), recording snapshots into `frames` when given.
pub fn flow_through_opening(
    packing: &mut Packing,
    params: &DepositParams,
    openings: &[(f64, f64)],
    remove_first: &[u32],
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
    frames: Option<&mut Frames>,
) -> Result<(DepositStats, Vec<u32>)> {
    let options = FlowOptions { remove_first, frames, recirculation: None };
    flow_through_opening_timed(packing, params, openings, rng, interrupt, options).map(|flow| (flow.stats, flow.exited))
}

/// What [`flow_through_opening_timed`] returns: the counts, the disks that left in
/// order, and when.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TimedFlow {
    /// The deposition's counts.
    pub stats: DepositStats,
    /// The disks that left, in the order they left.
    pub exited: Vec<u32>,
    /// Aligned with `exited`: the sweeps elapsed when each left (1 for the first sweep),
    /// the fast kernel's skipped sweeps counted, so that both kernels keep one clock
    /// (the model's time is sweeps × δ). All 0 under the random move order, which has
    /// no sweeps.
    pub exit_sweeps: Vec<u64>,
    /// Sweeps elapsed until every disk was at rest, skipped ones counted (0 under the
    /// random move order).
    pub elapsed_sweeps: u64,
    /// Aligned with `exited`: where each disk was when it left (its centre over its
    /// opening).
    pub exit_positions: Vec<Point>,
    /// The openings closed after [`Recirculation::stop_after`] disks out: the flow
    /// ended at rest, not by a jam.
    pub stopped: bool,
}

/// What a flow does besides letting the packing flow through its openings, as one value
/// whose default removes nothing, records nothing and puts nothing back.
#[derive(Debug, Default)]
pub struct FlowOptions<'a> {
    /// Disks taken out before the dynamics starts (the disks they held lose them); not
    /// among the exits (with a recirculation, they come back at once, as the exits do).
    pub remove_first: &'a [u32],
    /// Where to record snapshots of the flow.
    pub frames: Option<&'a mut Frames>,
    /// Put every disk out back in while the flow runs ([`Recirculation`]).
    pub recirculation: Option<Recirculation>,
}

/// [`flow_through_opening`], also telling at which sweep each disk left
/// ([`TimedFlow`]; a flow of avalanches records it, `granjam.flow`). Recording the
/// times changes nothing in the flow.
pub fn flow_through_opening_timed(
    packing: &mut Packing,
    params: &DepositParams,
    openings: &[(f64, f64)],
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
    options: FlowOptions<'_>,
) -> Result<TimedFlow> {
    if options.frames.is_some() && params.rules.move_order != MoveOrder::Sweeps {
        return Err(Error::InvalidParameter("snapshots of a flow are recorded with move_order='sweeps' only".into()));
    }
    params.check_scene(packing.width, top_of(packing))?;
    if !packing.bodies.walls().is_empty() && params.rules.exit_rule == ExitRule::FallThrough {
        return Err(Error::InvalidParameter(
            "exit_rule='fall_through' is not supported in a scene with walls (docs/reference/model.md, \"Inclined walls\"); use 'at_base'".into(),
        ));
    }
    if options.recirculation.is_some() && params.rules.exit_rule == ExitRule::FallThrough {
        // Closing the openings would leave the disks passing through them in the base.
        return Err(Error::InvalidParameter(
            "continuous recirculation needs exit_rule='at_base' (a disk under 'fall_through' is below the base as it leaves)".into(),
        ));
    }
    if options.recirculation.is_some_and(|r| r.stop_after == Some(0)) {
        return Err(Error::InvalidParameter("a recirculation's stop_after must be >= 1 disk out".into()));
    }
    if packing.is_monodisperse() {
        flow_with::<Equal>(packing, params, openings, rng, interrupt, options)
    } else {
        flow_with::<PerDisk>(packing, params, openings, rng, interrupt, options)
    }
}

fn flow_with<S: Sizes>(
    packing: &mut Packing,
    params: &DepositParams,
    openings: &[(f64, f64)],
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
    options: FlowOptions<'_>,
) -> Result<TimedFlow> {
    let FlowOptions { remove_first, frames, recirculation } = options;
    let highest = packing
        .positions
        .iter()
        .zip(0..)
        .map(|(p, k)| p.y + radius_in::<S>(&packing.radii, k))
        .fold(packing.bodies.highest_point(), f64::max);
    let mut state = Deposition::<S>::new(packing, params);
    state.openings = openings.to_vec();
    state.reinsertion = recirculation.map(|r| Reinsertion::new(&r, highest));
    for &i in remove_first {
        state.exit(i as usize);
    }
    state.exited.clear();
    state.exit_positions.clear();
    if let (Some(r), Some(rc)) = (state.reinsertion.as_mut(), recirculation.as_ref()) {
        r.arm(rc);
    }
    // The recording is owned by the state while it runs and handed back after.
    let mut owned = frames.as_ref().map(|f| Frames::every(f.every));
    if let Some(f) = owned.as_mut() {
        f.record(&state.packing.positions, 0);
    }
    state.frames = owned;
    let outcome = state.run(rng, interrupt);
    if let (Some(mut f), Some(out)) = (state.frames.take(), frames) {
        f.record(&state.packing.positions, state.exited.len());
        *out = f;
    }
    outcome?;
    let exited = std::mem::take(&mut state.exited);
    let mut exit_sweeps = std::mem::take(&mut state.exit_sweeps);
    exit_sweeps.resize(exited.len(), state.elapsed_sweeps);
    let exit_positions = std::mem::take(&mut state.exit_positions);
    let stopped = state.reinsertion.as_ref().is_some_and(|r| r.closed);
    Ok(TimedFlow {
        stats: state.stats,
        exited,
        exit_sweeps,
        elapsed_sweeps: state.elapsed_sweeps,
        exit_positions,
        stopped,
    })
}

/// The working state of one deposition, its disks' radii read as `S` says.
struct Deposition<'a, S: Sizes> {
    packing: &'a mut Packing,
    delta: f64,
    /// The angle a roll step on a disk turns the centre by ([`Rules::roll_angle`]).
    roll_angle: f64,
    /// The angle of a roll step on each obstacle ([`Rules::roll_angle_on`]).
    obstacle_roll_angles: Vec<f64>,
    rules: Rules,
    cap: u64,
    grid: CellGrid,
    /// Disks that have disk `i` as a support.
    dependents: Vec<Vec<u32>>,
    moves_of: Vec<u64>,
    woken: Vec<u32>,
    stats: DepositStats,
    /// The gaps in the base, `[lo, hi]` in x, disjoint (none in a deposit).
    openings: Vec<(f64, f64)>,
    /// Disks that fell through the opening, in the order they left.
    exited: Vec<u32>,
    /// Scratch buffer of a roll's contact candidates (index, centre, radius), reused by
    /// every roll.
    candidates: Vec<(u32, Point, f64)>,
    /// The largest radius of the packing (0.5 among equal disks).
    largest_radius: f64,
    sizes: std::marker::PhantomData<S>,
    /// The fast kernel's lazy falls; `None` for the plain kernel.
    free_fall: Option<FreeFall<S>>,
    /// The last move was a free fall of δ.
    moved_in_lockstep: bool,
    /// Snapshots of the flow, when they are being recorded.
    frames: Option<Frames>,
    /// Aligned with `exited` (filled at the end of each sweep): the sweeps elapsed when
    /// each disk left, skipped sweeps counted.
    exit_sweeps: Vec<u64>,
    /// Sweeps elapsed when the run ended, skipped sweeps counted.
    elapsed_sweeps: u64,
    /// Aligned with `exited`: where each disk was when it left.
    exit_positions: Vec<Point>,
    /// Continuous recirculation, when the flow puts its disks out back in.
    reinsertion: Option<Reinsertion>,
}

impl<'a, S: Sizes> Deposition<'a, S> {
    fn new(packing: &'a mut Packing, params: &DepositParams) -> Deposition<'a, S> {
        let n = packing.len();
        let top = top_of(packing);
        let grid = CellGrid::with_cell(packing.width, &packing.positions, packing.cell_size());
        let largest_radius = packing.largest_radius();
        let mut dependents = vec![Vec::new(); n];
        for (i, s) in packing.supports.iter().enumerate() {
            for support in s {
                if let Support::Disk(j) = support {
                    dependents[*j as usize].push(i as u32);
                }
            }
        }
        let obstacle_roll_angles =
            packing.bodies.obstacles().iter().map(|o| params.rules.roll_angle_on(params.delta, o.radius)).collect();
        // The guard of the lazy falls is set by the longest move (among disks of several
        // sizes, of the largest disk rolling on the smallest with `roll_arc="contact"`).
        let free_fall = (params.kernel == Kernel::Fast).then(|| {
            let longest = if S::EQUAL {
                params.rules.longest_move(params.delta, &packing.bodies)
            } else {
                let smallest = packing.radii.iter().copied().fold(f64::INFINITY, f64::min);
                params.rules.longest_move_among(params.delta, &packing.bodies, smallest, largest_radius)
            };
            FreeFall::new(n, params.delta, longest, packing.bodies.clone(), &packing.radii)
        });
        // A disk may slide the length of every wall on its way down, beyond its fall.
        let cap = params.move_cap(top + packing.bodies.walls().iter().map(|w| w.length).sum::<f64>());
        Deposition {
            packing,
            delta: params.delta,
            roll_angle: params.rules.roll_angle(params.delta),
            obstacle_roll_angles,
            rules: params.rules,
            cap,
            grid,
            dependents,
            moves_of: vec![0; n],
            woken: Vec::new(),
            stats: DepositStats::default(),
            openings: Vec::new(),
            exited: Vec::new(),
            candidates: Vec::with_capacity(32),
            largest_radius,
            sizes: std::marker::PhantomData,
            free_fall,
            moved_in_lockstep: false,
            frames: None,
            exit_sweeps: Vec::new(),
            elapsed_sweeps: 0,
            exit_positions: Vec::new(),
            reinsertion: None,
        }
    }

    fn run(&mut self, rng: &mut Rng, interrupt: &dyn Interrupt) -> Result<()> {
        let poller = &mut Poller::new(interrupt);
        match self.rules.move_order {
            MoveOrder::Sweeps => self.run_sweeps(rng, poller)?,
            MoveOrder::RandomPick => {
                // Refused by `DepositParams::check` before any deposition starts.
                debug_assert!(self.free_fall.is_none(), "the fast kernel needs the sweeps move order");
                self.run_random_picks(rng, poller)?
            }
        }
        if let Some(ff) = &self.free_fall {
            self.stats.lazy_falls = ff.lazy_falls;
            self.stats.long_falls = ff.long_falls;
        }
        self.stats.max_moves_of_a_disk = self.moves_of.iter().copied().max().unwrap_or(0);
        Ok(())
    }

    /// Disk `i`'s radius: the constant 0.5 among equal disks.
    #[inline(always)]
    fn radius(&self, i: usize) -> f64 {
        if S::EQUAL { UNIT_RADIUS } else { self.packing.radii[i] }
    }

    /// The largest radius: the constant 0.5 among equal disks.
    #[inline(always)]
    fn largest(&self) -> f64 {
        if S::EQUAL { UNIT_RADIUS } else { self.largest_radius }
    }
}

/// The radius `radii[k]`, or the constant 0.5 among equal disks (for closures that
/// borrow the radii beside the positions).
#[inline(always)]
pub(crate) fn radius_in<S: Sizes>(radii: &[f64], k: usize) -> f64 {
    if S::EQUAL { UNIT_RADIUS } else { radii[k] }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Obstacle;

    #[test]
    fn a_roll_on_an_obstacle_of_a_disk_s_radius_is_a_roll_on_a_disk() {
        for roll_arc in [RollArc::Centre, RollArc::Contact] {
            let rules = Rules { roll_arc, ..crate::Model::default().deposit_params().unwrap().rules };
            for delta in [1e-9, 0.0062, 0.05, 1.0] {
                assert_eq!(rules.roll_angle_on(delta, 0.5).to_bits(), rules.roll_angle(delta).to_bits());
            }
            // The longest move: a fall or a roll on a disk, unless an obstacle's is longer.
            let none = FixedBodies::none();
            assert_eq!(rules.longest_move(0.01, &none), rules.roll_angle(0.01).max(0.01));
            let small = FixedBodies::of_obstacles(vec![Obstacle::new(3.0, 3.0, 0.1)]);
            let expected = if roll_arc == RollArc::Centre { 0.01 } else { 0.6 * 0.1 };
            assert!((rules.longest_move(0.01, &small) - expected).abs() < 1e-15);
        }
    }
}
