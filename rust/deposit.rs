//! The Manna–Khakhar pseudo-dynamics: disks fall a length δ or roll an arc δ over
//! their one supporting disk until every disk is stable.
//!
//! Move order (`docs/model.md`, "Move order"): the deposition runs in sweeps. A
//! sweep takes the unstable disks in increasing index, shuffles them with the
//! documented random stream ([`Rng::shuffle`]) and moves each once. Disks made
//! unstable during a sweep (a support of theirs moved) join the next sweep, so none
//! is ever lost. Deposition ends after the first sweep that leaves no disk unstable.
//!
//! Support rules (`docs/model.md`, "Supports"):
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

use crate::error::{Error, Result};
use crate::free_fall::{FreeFall, Kernel};
use crate::geometry::{Roll, ZERO_MOVE, fall_to_contact, roll_to_contact};
use crate::grid::CellGrid;
use crate::interrupt::{Interrupt, Poller};
use crate::math::Point;
use crate::packing::Packing;
use crate::rng::Rng;
use crate::rules::{MoveOrder, Rules, SupportLoss};
use crate::support::Support;

/// Parameters of a deposition.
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
    /// The kernel that runs the dynamics ([`Kernel::Plain`] unless chosen).
    pub kernel: Kernel,
}

impl DepositParams {
    /// Parameters with step `delta` and the default move cap.
    pub fn new(delta: f64) -> Result<DepositParams> {
        check_delta(delta)?;
        Ok(DepositParams { delta, max_moves_per_disk: None, rules: Rules::default(), kernel: Kernel::Plain })
    }

    /// Checks that the step can move a disk anywhere in a box `width` wide whose highest
    /// centre is at `top` ([`check_delta`], then [`check_resolution`]).
    pub fn check_scene(&self, width: f64, top: f64) -> Result<()> {
        check_delta(self.delta)?;
        check_resolution(self.delta, width, top)
    }

    /// The cap on moves per disk for a packing whose highest centre is at `top`: 50
    /// times the steps of a fall from the top plus a full turn of rolling. A disk
    /// needs about `top / δ` moves to fall and a few hundred more to roll into place.
    ///
    /// Finite for every scene [`DepositParams::check_scene`] accepts: δ is then above
    /// half the float spacing at `top` (so `top / δ < 2^54`) and at least [`ZERO_MOVE`]
    /// (so `2π / δ < 6.3e12`), and the cap stays below 2^60 (`docs/limits.md`). The
    /// saturating arithmetic only matters for parameters the checks refuse.
    pub fn move_cap(&self, top: f64) -> u64 {
        self.max_moves_per_disk.unwrap_or_else(|| {
            let steps = (top / self.delta).ceil() + (2.0 * std::f64::consts::PI / self.delta).ceil();
            (steps as u64).saturating_add(100).saturating_mul(50)
        })
    }
}

/// Checks a step length: finite and at least [`ZERO_MOVE`]. A shorter step is a
/// zero-length move by the model's own rule (a contact within it is gained without a
/// displacement), so the dynamics would treat every free fall and every contact
/// differently; and a fall of one diameter would take more than 10^12 moves.
pub fn check_delta(delta: f64) -> Result<()> {
    if !delta.is_finite() || delta < ZERO_MOVE {
        return Err(Error::InvalidParameter(format!(
            "delta must be a finite number >= {ZERO_MOVE:e} (ZERO_MOVE: a shorter move is a zero-length move), got {delta:e}"
        )));
    }
    Ok(())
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
    let limit = half_ulp(largest);
    if delta <= limit {
        return Err(Error::InvalidParameter(format!(
            "delta = {delta:e} cannot move a disk at coordinate {largest:e}: it must exceed half the float64 spacing there ({limit:e}); use a larger delta, or a smaller box or lower centres"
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
    let mut state = Deposition::new(packing, params);
    state.run(rng, interrupt)?;
    Ok(state.stats)
}

/// The highest centre of a packing (0.5, the lowest possible, if it is empty).
fn top_of(packing: &Packing) -> f64 {
    packing.positions.iter().map(|p| p.y).fold(0.5, f64::max)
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
    params.check_scene(packing.width, top_of(packing))?;
    let mut state = Deposition::new(packing, params);
    state.opening = Some(opening);
    for &i in remove_first {
        state.exit(i as usize);
    }
    state.exited.clear();
    state.run(rng, interrupt)?;
    Ok((state.stats, state.exited))
}

/// The working state of one deposition.
struct Deposition<'a> {
    packing: &'a mut Packing,
    delta: f64,
    rules: Rules,
    cap: u64,
    grid: CellGrid,
    /// Disks that have disk `i` as a support.
    dependents: Vec<Vec<u32>>,
    moves_of: Vec<u64>,
    woken: Vec<u32>,
    stats: DepositStats,
    /// The gap in the base, `[lo, hi]` in x, if the scene has one.
    opening: Option<(f64, f64)>,
    /// Disks that fell through the opening, in the order they left.
    exited: Vec<u32>,
    /// Scratch buffer of contact candidates, reused by every move.
    candidates: Vec<(u32, Point)>,
    /// The fast kernel's lazy falls; `None` for the plain kernel.
    free_fall: Option<FreeFall>,
    /// The last move was a free fall of δ.
    moved_in_lockstep: bool,
}

impl<'a> Deposition<'a> {
    fn new(packing: &'a mut Packing, params: &DepositParams) -> Deposition<'a> {
        let n = packing.len();
        let top = top_of(packing);
        let grid = CellGrid::new(packing.width, &packing.positions);
        let mut dependents = vec![Vec::new(); n];
        for (i, s) in packing.supports.iter().enumerate() {
            for support in s {
                if let Support::Disk(j) = support {
                    dependents[*j as usize].push(i as u32);
                }
            }
        }
        Deposition {
            packing,
            delta: params.delta,
            rules: params.rules,
            cap: params.move_cap(top),
            grid,
            dependents,
            moves_of: vec![0; n],
            woken: Vec::new(),
            stats: DepositStats::default(),
            opening: None,
            exited: Vec::new(),
            candidates: Vec::with_capacity(32),
            free_fall: (params.kernel == Kernel::Fast).then(|| FreeFall::new(n, params.delta)),
            moved_in_lockstep: false,
        }
    }

    fn run(&mut self, rng: &mut Rng, interrupt: &dyn Interrupt) -> Result<()> {
        let poller = &mut Poller::new(interrupt);
        match self.rules.move_order {
            MoveOrder::Sweeps => self.run_sweeps(rng, poller)?,
            MoveOrder::RandomPick if self.free_fall.is_some() => {
                return Err(Error::InvalidParameter(
                    "the fast kernel needs the sweeps move order (its lazy falls rely on every falling disk moving δ per sweep)".into(),
                ));
            }
            MoveOrder::RandomPick => self.run_random_picks(rng, poller)?,
        }
        if let Some(ff) = &self.free_fall {
            self.stats.lazy_falls = ff.lazy_falls;
        }
        self.stats.max_moves_of_a_disk = self.moves_of.iter().copied().max().unwrap_or(0);
        Ok(())
    }

    /// [`MoveOrder::RandomPick`]: the unstable disks are kept in a pool (initially in
    /// increasing index; a disk that becomes stable is swap-removed, a woken disk
    /// appended); each move draws `below(pool size)`.
    fn run_random_picks(&mut self, rng: &mut Rng, poller: &mut Poller) -> Result<()> {
        let n = self.packing.len();
        const OUT: u32 = u32::MAX;
        let mut pool: Vec<u32> = (0..n as u32).filter(|&i| !self.packing.is_stable(i as usize)).collect();
        let mut slot = vec![OUT; n];
        for (k, &i) in pool.iter().enumerate() {
            slot[i as usize] = k as u32;
        }
        while !pool.is_empty() {
            let i = pool[rng.below(pool.len() as u64) as usize] as usize;
            self.move_disk(i, rng)?;
            poller.work(1)?;
            if self.packing.is_stable(i) {
                let k = slot[i] as usize;
                pool.swap_remove(k);
                if k < pool.len() {
                    slot[pool[k] as usize] = k as u32;
                }
                slot[i] = OUT;
            }
            for m in self.woken.drain(..) {
                if slot[m as usize] == OUT && !self.packing.is_stable(m as usize) {
                    slot[m as usize] = pool.len() as u32;
                    pool.push(m);
                }
            }
        }
        Ok(())
    }

    /// [`MoveOrder::Sweeps`]. With the fast kernel, each sweep starts by putting back
    /// the lazy disks due to wake and making lazy the disks that may fall freely for a
    /// while; sweeps in which only lazy disks would move are skipped.
    ///
    /// The interrupt is polled by work done, not by moves: a sweep that only wakes lazy
    /// disks and starts their next lazy fall moves nothing, and a deposit can run through
    /// millions of those (issue 11, F9).
    fn run_sweeps(&mut self, rng: &mut Rng, poller: &mut Poller) -> Result<()> {
        let n = self.packing.len();
        let mut sweep: Vec<u32> = (0..n as u32).filter(|&i| !self.packing.is_stable(i as usize)).collect();
        let mut queued = vec![false; n];
        // Sweeps since the start, skipped ones included: the lazy disks' clock.
        let mut clock: u64 = 0;
        loop {
            if let Some(ff) = self.free_fall.as_mut() {
                // The book-keeping below visits every disk of the sweep and every lazy
                // disk woken: one unit of work each.
                poller.work(1 + sweep.len() as u64)?;
                if sweep.is_empty() {
                    match ff.next_wake() {
                        Some(t) => clock = clock.max(t),
                        None => break,
                    }
                }
                let before = sweep.len();
                let moves_of = &mut self.moves_of;
                ff.wake_due(clock, &mut self.packing.positions, &mut self.grid, |i, steps| {
                    moves_of[i as usize] += steps;
                    sweep.push(i);
                });
                if sweep.len() > before {
                    poller.work((sweep.len() - before) as u64)?;
                    // A lazy fall's steps count as moves: the cap applies to them too.
                    for &i in &sweep[before..] {
                        if self.moves_of[i as usize] > self.cap {
                            let (i, p) = (i as usize, self.packing.positions[i as usize]);
                            return Err(Error::Stuck { disk: i, moves: self.moves_of[i], cap: self.cap, x: p.x, y: p.y });
                        }
                    }
                    sweep.sort_unstable();
                }
                let (dependents, packing) = (&self.dependents, &*self.packing);
                ff.start_lazy_falls(
                    clock,
                    &mut sweep,
                    &packing.positions,
                    &packing.supports,
                    |k| packing.is_stable(k),
                    |k| !dependents[k].is_empty(),
                    &self.grid,
                );
                #[cfg(debug_assertions)]
                ff.check_invariant(clock, &self.packing.positions, &self.grid);
                if sweep.is_empty() {
                    continue;
                }
            } else if sweep.is_empty() {
                break;
            }
            self.stats.sweeps += 1;
            rng.shuffle(&mut sweep);
            for &i in &sweep {
                if !self.packing.is_stable(i as usize) {
                    self.move_disk(i as usize, rng)?;
                    poller.work(1)?;
                }
            }
            clock += 1;
            // The next sweep: this sweep's disks still unstable and the disks woken
            // meanwhile, each once, in increasing index.
            let mut next = Vec::with_capacity(sweep.len() + self.woken.len());
            for i in sweep.iter().copied().chain(self.woken.drain(..)) {
                if !queued[i as usize] && !self.packing.is_stable(i as usize) {
                    queued[i as usize] = true;
                    next.push(i);
                }
            }
            next.sort_unstable();
            for &i in &next {
                queued[i as usize] = false;
            }
            sweep = next;
        }
        Ok(())
    }

    fn move_disk(&mut self, i: usize, rng: &mut Rng) -> Result<()> {
        self.stats.moves += 1;
        self.moves_of[i] += 1;
        if self.moves_of[i] > self.cap {
            let p = self.packing.positions[i];
            return Err(Error::Stuck { disk: i, moves: self.moves_of[i], cap: self.cap, x: p.x, y: p.y });
        }
        self.moved_in_lockstep = false;
        match self.packing.supports[i][0] {
            Support::None => self.fall(i),
            Support::Disk(j) => self.roll(i, j as usize, rng),
            // Not reached: a wall is never left as a sole support (see `lose_support`).
            _ => {
                self.set_supports(i, Support::None, Support::None);
                self.fall(i)
            }
        }
        // A free fall of δ keeps the disk in lockstep with the lazy disks: its gaps to
        // them are unchanged, so only other moves need to wake them.
        if let Some(ff) = self.free_fall.as_mut() {
            if !self.moved_in_lockstep {
                ff.after_move(i, &self.packing.positions, &self.grid);
            }
        }
        Ok(())
    }

    fn fall(&mut self, i: usize) {
        let p = self.packing.positions[i];
        let delta = self.delta;
        let positions = &self.packing.positions;
        let free_fall = &self.free_fall;
        let mut candidates = std::mem::take(&mut self.candidates);
        candidates.clear();
        self.grid.for_each_in(p.x - 1.0, p.x + 1.0, p.y - delta - 1.0, p.y, |k| {
            if k as usize != i && !is_lazy(free_fall, k) {
                candidates.push((k, positions[k as usize]));
            }
        });
        let hit = fall_to_contact(p, delta, candidates.iter().copied());
        self.candidates = candidates;
        match hit {
            None => {
                self.stats.falls += 1;
                self.moved_in_lockstep = true;
                self.displace(i, Point::new(p.x, p.y - delta));
            }
            Some(hit) if hit.obstacle == Support::Base && self.over_opening(p.x) => {
                self.stats.falls += 1;
                self.exit(i);
            }
            Some(hit) => {
                if hit.travel > ZERO_MOVE {
                    self.stats.falls += 1;
                    let y = match hit.obstacle {
                        Support::Disk(j) => {
                            let q = self.packing.positions[j as usize];
                            let dx = p.x - q.x;
                            q.y + (1.0 - dx * dx).sqrt()
                        }
                        _ => 0.5,
                    };
                    self.displace(i, Point::new(p.x, y));
                } else {
                    self.stats.zero_moves += 1;
                }
                self.set_supports(i, hit.obstacle, Support::None);
            }
        }
    }

    fn roll(&mut self, i: usize, j: usize, rng: &mut Rng) {
        let p = self.packing.positions[i];
        let pivot = self.packing.positions[j];
        if pivot.y >= p.y {
            // At or below the height of its support's centre: it cannot rest on it.
            self.set_supports(i, Support::None, Support::None);
            self.fall(i);
            return;
        }
        let dx = p.x - pivot.x;
        let dir = if dx > 0.0 {
            -1.0
        } else if dx < 0.0 {
            1.0
        } else if rng.coin() {
            -1.0
        } else {
            1.0
        };
        let roll = Roll::new(pivot, p, dir, self.delta);
        let reach = 1.0 + roll.max_angle;
        let positions = &self.packing.positions;
        let free_fall = &self.free_fall;
        let mut candidates = std::mem::take(&mut self.candidates);
        candidates.clear();
        self.grid.for_each_in(p.x - reach, p.x + reach, p.y - reach, p.y + reach, |k| {
            if k as usize != i && k as usize != j && !is_lazy(free_fall, k) {
                candidates.push((k, positions[k as usize]));
            }
        });
        let width = self.packing.width;
        let hit = roll_to_contact(&roll, width, candidates.iter().copied());
        self.candidates = candidates;
        match hit {
            None if roll.reaches_horizontal() => {
                self.stats.rolls += 1;
                self.displace(i, roll.horizontal_position());
                self.set_supports(i, Support::None, Support::None);
            }
            None => {
                self.stats.rolls += 1;
                let to = self.clamp_to_box(roll.position(roll.max_angle));
                self.displace(i, to);
            }
            Some(hit) => {
                if hit.travel > ZERO_MOVE {
                    self.stats.rolls += 1;
                    let to = match hit.obstacle {
                        Support::LeftWall | Support::RightWall => {
                            let x = if hit.obstacle == Support::LeftWall { 0.5 } else { width - 0.5 };
                            let c = x - pivot.x;
                            Point::new(x, pivot.y + (1.0 - c * c).max(0.0).sqrt())
                        }
                        _ => self.clamp_to_box(roll.position(hit.travel)),
                    };
                    self.displace(i, to);
                } else {
                    self.stats.zero_moves += 1;
                }
                self.second_contact(i, j, dir, hit.obstacle);
            }
        }
    }

    /// The rolling disk `i` on pivot `j`, rolling in direction `dir`, has touched `contact`.
    fn second_contact(&mut self, i: usize, j: usize, dir: f64, contact: Support) {
        let x = self.packing.positions[i].x;
        let pivot = self.packing.positions[j];
        let side_of = |s: Support, positions: &[Point]| match s {
            Support::LeftWall => -1.0,
            Support::RightWall => 1.0,
            Support::Disk(k) => positions[k as usize].x - x,
            _ => 0.0,
        };
        let y = self.packing.positions[i].y;
        // A disk exactly above its pivot rolls the way the coin chose, so the pivot is
        // behind it: a contact that stops the roll is on the other side. Without this a
        // disk balanced on a pivot between two touching neighbours would roll into one
        // of them forever.
        let side_pivot = if pivot.x == x { dir } else { pivot.x - x };
        let side_contact = side_of(contact, &self.packing.positions);
        // A contact reached just as the disk comes level with its pivot leaves the pivot
        // beside it, not below: the pair then holds the disk only if the new contact is
        // below its centre (no disk rests on supports that are all above or level).
        let held_from_below = pivot.y < y
            || matches!(contact, Support::Disk(k) if self.packing.positions[k as usize].y < y);
        let opposite = side_pivot * side_contact < 0.0;
        if opposite && held_from_below {
            self.set_supports(i, Support::Disk(j as u32), contact);
            return;
        }
        // Both contacts on one side: the lower one carries the disk, which rolls on.
        match contact {
            Support::Disk(k) if self.packing.positions[k as usize].y <= pivot.y => {
                self.set_supports(i, contact, Support::None)
            }
            _ => self.set_supports(i, Support::Disk(j as u32), Support::None),
        }
    }

    fn clamp_to_box(&self, p: Point) -> Point {
        Point::new(p.x.clamp(0.5, self.packing.width - 0.5), p.y.max(0.5))
    }

    fn over_opening(&self, x: f64) -> bool {
        self.opening.is_some_and(|(lo, hi)| x >= lo && x <= hi)
    }

    /// Disk `i` leaves the box through the opening: the disks it supported lose it.
    fn exit(&mut self, i: usize) {
        self.grid.remove(i as u32);
        self.release_dependents(i);
        // Marked as resting on the base: never moved again.
        self.replace_supports(i, Support::Base, Support::None);
        self.exited.push(i as u32);
    }

    /// Moves disk `i` to `to`; the disks it supported lose it.
    fn displace(&mut self, i: usize, to: Point) {
        self.packing.positions[i] = to;
        self.grid.update(i as u32, &to);
        self.release_dependents(i);
    }

    /// Every disk that disk `i` supported loses it (and moves again).
    fn release_dependents(&mut self, i: usize) {
        let mut dependents = std::mem::take(&mut self.dependents[i]);
        for &m in &dependents {
            self.lose_support(m as usize, i as u32);
        }
        // `lose_support` only removes supports, so nothing was added meanwhile; the
        // emptied list goes back to keep its allocation.
        debug_assert!(self.dependents[i].is_empty());
        dependents.clear();
        self.dependents[i] = dependents;
    }

    /// Disk `m` loses disk `gone` as a support.
    fn lose_support(&mut self, m: usize, gone: u32) {
        let [s1, s2] = self.packing.supports[m];
        let gone = Support::Disk(gone);
        let mut first = if s1 == gone { s2 } else { s1 };
        let second = if s1 == gone || s2 == gone { Support::None } else { s2 };
        if self.rules.support_loss == SupportLoss::Fall && first != Support::Base {
            first = Support::None;
        }
        // A sole support must be a disk strictly below the centre; anything else
        // leaves the disk falling.
        if second == Support::None {
            match first {
                Support::Disk(k) if self.packing.positions[k as usize].y < self.packing.positions[m].y => {}
                Support::Base => {}
                _ => first = Support::None,
            }
        }
        // The first support keeps its dependents entry only if it stays a support.
        let keep = [first, second];
        for s in [s1, s2] {
            if let Support::Disk(k) = s {
                if s != gone && !keep.contains(&s) {
                    remove_item(&mut self.dependents[k as usize], m as u32);
                }
            }
        }
        self.packing.supports[m] = keep;
        self.woken.push(m as u32);
    }

    /// Sets the supports of disk `i`; with the fast kernel, a disk that comes to rest
    /// moves forward the wake of the lazy disks falling towards it.
    fn set_supports(&mut self, i: usize, first: Support, second: Support) {
        let was_stable = self.packing.is_stable(i);
        self.replace_supports(i, first, second);
        if !was_stable && self.packing.is_stable(i) {
            if let Some(ff) = self.free_fall.as_mut() {
                ff.after_rest(i, &self.packing.positions, &self.grid);
            }
        }
    }

    fn replace_supports(&mut self, i: usize, first: Support, second: Support) {
        let old = self.packing.supports[i];
        let new = [first, second];
        for s in old {
            if let Support::Disk(k) = s {
                if !new.contains(&s) {
                    remove_item(&mut self.dependents[k as usize], i as u32);
                }
            }
        }
        for s in new {
            if let Support::Disk(k) = s {
                if !old.contains(&s) {
                    self.dependents[k as usize].push(i as u32);
                }
            }
        }
        self.packing.supports[i] = new;
    }
}

/// True when disk `k` falls lazily: nothing can touch it, and its cell is stale.
#[inline]
fn is_lazy(free_fall: &Option<FreeFall>, k: u32) -> bool {
    free_fall.as_ref().is_some_and(|ff| ff.is_lazy(k as usize))
}

fn remove_item(list: &mut Vec<u32>, item: u32) {
    if let Some(at) = list.iter().position(|&k| k == item) {
        list.swap_remove(at);
    }
}
