//! The fast kernel's free-fall skipping: disks falling through empty space are
//! advanced many sweeps at once instead of one δ per sweep.
//!
//! In the sweep dynamics every falling disk moves down exactly δ per sweep, so disks in
//! free fall move in lockstep and keep their offsets. A falling disk far from every
//! disk that does not fall with it is made *lazy* at sweep `t_ref`: it leaves the
//! sweeps, its position at the start of sweep `s` is `y_ref − (s − t_ref) δ`, and it is
//! put back ("materialized") at its wake sweep. Meanwhile the other disks skip it in
//! their contact searches; its cell entry is stale by at most the length of one lazy
//! fall, which the searches below allow for.
//!
//! Invariant: a lazy disk stays more than a guard gap `G = 2.5 m` (surface to surface)
//! from every disk that is not lazy, where `m` is the longest single move: δ, or the
//! roll step when it is longer (`roll_arc = "contact"` turns the centre by 2δ). Every
//! move displaces a disk by at most `m`, so no move can then reach a lazy disk, and the invariant is kept by four rules
//! (`docs/reference/model.md`, "Fast kernel"):
//! 1. a disk starts a lazy fall only if no moving disk is within `G` and its falling
//!    neighbours within `G` start with it (or are lazy already), and its wake sweep
//!    comes before its straight fall brings it within `G` of a resting disk or the
//!    base; falling neighbours keep their gap however small (`docs/reference/model.md`, (a));
//! 2. after every move that is not a free fall of δ (those keep every gap to a lazy
//!    disk), the lazy disks within `G` of the moved disk at the next sweep wake then;
//! 3. when a disk comes to rest, the lazy disks whose fall would bring them within `G`
//!    of it have their wake moved forward to before that happens;
//! 4. a lazy disk that wakes wakes the lazy disks within `G` of it.
//!
//! A lazy fall is at most [`MAX_FALL`] long, so that every search above reaches a lazy
//! disk's stale cell entry, except a *long* lazy fall: a disk whose centre is above
//! [`LONG_FALL_ABOVE`] and whose way down is clear for more than [`MAX_FALL`] falls
//! lazily, in one step, to a diameter ([`LONG_MARGIN`]) above where it may next come
//! within `G` of a resting disk or the base, so that a fall of any length costs O(1)
//! wakes (issue 20, item 5). Its stale entry may be anywhere above it, so the long
//! fallers are also kept by column ([`FreeFall::long`]), and rules 2 to 4 search them
//! there, by their true heights, with the margin added to every reach (a wake too early
//! is always safe: the disk is put back where it is and judged again). Below
//! [`LONG_FALL_ABOVE`] nothing changes, bit for bit: a scene whose disks all stay below
//! it (every golden hash, the paper's box up to Γ = 3) never takes that path
//! (`tests/test_long_falls.py`).
//!
//! Where disks meet, the plain δ-stepped moves take over. The results are the same
//! physics, not the same bits: the random stream is consumed differently (the kernels
//! are compared statistically in the tests and in `docs/notebook/performance.md`).

use std::collections::BTreeMap;

use std::marker::PhantomData;

use super::{Sizes, radius_in};
use crate::bodies::FixedBodies;
use crate::contact::travel_to_within;
use crate::grid::CellGrid;
use crate::math::Point;
use crate::packing::UNIT_RADIUS;
use crate::support::Support;

/// No lazy fall shorter than this many sweeps: a shorter one costs more than it saves.
const MIN_SKIP: u64 = 4;
/// Length of the longest lazy fall, in diameters: it bounds how stale a lazy disk's
/// cell entry can be, hence the size of every search below.
///
/// A length (in small diameters among disks of several sizes), not a number of cells:
/// every search that may meet a stale entry adds [`FreeFall::staleness`] to its
/// rectangle, and [`CellGrid::for_each_in`] takes rectangles in lengths, so the
/// searches stay exact with cells of the largest diameter, whatever it is.
const MAX_FALL: f64 = 1.0;
/// Height above which a disk may start a long lazy fall (longer than [`MAX_FALL`]). A
/// disk below it falls lazily one diameter at a time, as before the long falls existed,
/// so scenes that stay below it keep their bits; above it, at most this many wakes of a
/// disk are one diameter long, so the cost of any fall stays bounded.
pub const LONG_FALL_ABOVE: f64 = 1024.0;
/// A long lazy fall ends this far (in diameters, on top of `G`) above where it may meet
/// something, and the searches for long fallers reach this much further: it covers the
/// rounding of `y_ref − k δ` far from the origin (a few ulps of `y_ref`, 1e-4 at 1e12),
/// and leaves the last diameter of the fall to the ordinary lazy falls. A length too (in
/// small diameters among disks of several sizes): it is added to reaches that are
/// already `r_i + r_k + G`, so a larger disk only makes the margin relatively smaller,
/// and it stays far above the rounding it covers.
const LONG_MARGIN: f64 = 1.0;
/// After a failed attempt to make a disk lazy, it is not tried again for
/// `2^min(failures, MAX_BACKOFF_LOG2)` sweeps.
const MAX_BACKOFF_LOG2: u32 = 5;

/// A disk falling lazily: its position at the start of sweep `s` (for
/// `t_ref <= s <= wake`) is `(x, y_ref − (s − t_ref) δ)`, with `(x, y_ref)` kept in the
/// packing's positions until it wakes.
#[derive(Clone, Copy, Debug)]
struct LazyFall {
    t_ref: u64,
    wake: u64,
    /// A long lazy fall: the disk is in [`FreeFall::long`], not in [`FreeFall::cells`].
    long: bool,
}

impl LazyFall {
    /// The height at the start of sweep `at` of the lazy disk stored at height `stored`.
    #[inline]
    fn height(self, stored: f64, at: u64, delta: f64) -> f64 {
        stored - (at - self.t_ref) as f64 * delta
    }
}

/// What a candidate's neighbourhood allows.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Verdict {
    Open,
    Failed,
}

/// The lazy-fall book-keeping of one deposition, its disks' radii read as `S` says
/// (equal disks: the constant 0.5, so every gap and reach below is the arithmetic of
/// before radii, `0.5 + 0.5 == 1.0` exactly).
///
/// Among disks of several sizes every gap is surface to surface, `|c_i − c_k| − r_i −
/// r_k` (the base: `y − r_i`; an obstacle: `|c_i − c| − r_i − R`), so the guard `G` keeps
/// its meaning: every move displaces a disk by at most the longest move, whatever its
/// size ([`super::Rules::longest_move_among`]). A search about disk `i` for disks within
/// `G` reaches `r_i + r_max + G`: the farthest centre of a disk within `G` of it, and
/// each candidate `k` found there is then judged at its own `r_i + r_k + G`.
pub(crate) struct FreeFall<S: Sizes> {
    delta: f64,
    /// Longest lazy fall, in sweeps.
    max_skip: u64,
    /// The guard gap `G`.
    guard: f64,
    lazy: Vec<Option<LazyFall>>,
    /// `lazy[i].is_some()`, one byte a disk: every contact search of every move asks
    /// it of every candidate, and 24-byte entries made that a walk over 36 kB for 1500
    /// disks.
    is_lazy: Vec<bool>,
    lazy_count: usize,
    wake_queue: WakeQueue,
    /// The sweep being run (or about to run).
    now: u64,
    next_try: Vec<u64>,
    failures: Vec<u32>,
    /// Fall steps advanced lazily (counted into [`crate::DepositStats::lazy_falls`]).
    pub(crate) lazy_falls: u64,
    // Scratch buffers of one attempt, reused.
    slot: Vec<u32>,
    batch: Vec<u32>,
    verdict: Vec<Verdict>,
    skip: Vec<u64>,
    near_pairs: Vec<(u32, u32)>,
    found: Vec<u32>,
    /// The lazy disks by the cell of their (stale) cell-grid entry.
    cells: LazyCells<S>,
    /// The disks in a long lazy fall, by column (`floor(x)`, grown on demand): their
    /// stale cell entries may be any height above them, so they are searched here. The
    /// columns are one unit wide whatever the cell list's cells (a search takes its
    /// x-range in lengths, `r_i + r_max + G + LONG_MARGIN` either side), so they serve
    /// disks of any size.
    long: Vec<Vec<u32>>,
    /// Disks in `long`.
    long_count: usize,
    /// Long lazy falls started (counted into [`crate::DepositStats::long_falls`]).
    pub(crate) long_falls: u64,
    /// Scratch: `long_fall[b]` when candidate `b` of the batch starts a long fall.
    long_fall: Vec<bool>,
    /// The scene's fixed bodies: resting bodies that never move, which a lazy fall
    /// stops short of as of a resting disk (rule 1; none in the paper's box).
    bodies: FixedBodies,
    /// The disks' radii (empty among equal disks, whose radius is the constant 0.5).
    radii: Vec<f64>,
    /// The largest radius (0.5 among equal disks).
    largest_radius: f64,
}

/// The lazy disks alone, in the dense cells of the [`CellGrid`] (column `floor(x)`, row
/// `floor(y)` of the position stored when the disk became lazy, where its cell-grid
/// entry stays until it wakes). A search for lazy disks visits the same cells as a
/// search of the cell grid and finds the same lazy disks (in another order, which
/// nothing depends on: every use below takes them as a set), without visiting every
/// other disk of those cells: the moves that need the search happen where disks meet,
/// in cells full of disks that are not lazy (issue 13: the searches of rule 2 were 18 %
/// of a tap's instructions).
///
/// Only the grid's dense rows are mirrored (so this takes at most as much memory as
/// they do, whatever the heights): a search that reaches above them searches the cell
/// grid instead ([`LazyCells::covers`]).
///
/// The cells are the grid's: of one diameter among equal disks, of the largest diameter
/// among disks of several sizes ([`CellGrid::scale`], set with the dense rows).
struct LazyCells<S: Sizes> {
    /// `cols[c][r]`: the lazy disks of cell (row `r`, column `c`), grown on demand.
    cols: Vec<Vec<Vec<u32>>>,
    /// The grid's dense rows (set before the first disk becomes lazy).
    dense_rows: usize,
    /// The grid's `1 / cell` (set with `dense_rows`; 1 among equal disks, a constant).
    scale: f64,
    sizes: PhantomData<S>,
}

impl<S: Sizes> LazyCells<S> {
    fn new() -> LazyCells<S> {
        LazyCells { cols: Vec::new(), dense_rows: 0, scale: 1.0, sizes: PhantomData }
    }

    /// A coordinate in cells: the coordinate itself among equal disks (cells of one
    /// diameter, no multiplication), as [`CellGrid`] does (`x * 1.0 == x`).
    #[inline(always)]
    fn scaled(&self, v: f64) -> f64 {
        if S::EQUAL { v } else { v * self.scale }
    }

    /// True when a search up to height `y1` stays within the mirrored rows.
    #[inline]
    fn covers(&self, y1: f64) -> bool {
        (self.scaled(y1) as usize) < self.dense_rows
    }

    /// The cell of a centre: as [`CellGrid`]'s (`as` truncates and saturates like its
    /// `floor().max(0.0)`; its clamp to the last column never applies to a centre
    /// inside the box).
    #[inline]
    fn cell(&self, p: Point) -> (usize, usize) {
        (self.scaled(p.x) as usize, self.scaled(p.y) as usize)
    }

    fn insert(&mut self, i: u32, p: Point) {
        let (c, r) = self.cell(p);
        if r >= self.dense_rows {
            return;
        }
        if c >= self.cols.len() {
            self.cols.resize_with(c + 1, Vec::new);
        }
        let col = &mut self.cols[c];
        if r >= col.len() {
            col.resize_with(r + 1, Vec::new);
        }
        col[r].push(i);
    }

    fn remove(&mut self, i: u32, p: Point) {
        let (c, r) = self.cell(p);
        if r >= self.dense_rows {
            return;
        }
        let cell = &mut self.cols[c][r];
        let at = cell.iter().position(|&k| k == i).expect("a lazy disk is in its cell");
        cell.swap_remove(at);
    }

    /// Calls `visit` with every lazy disk whose cell meets `[x0, x1] x [y0, y1]`: the
    /// lazy disks [`CellGrid::for_each_in`] would visit, if [`LazyCells::covers`]`(y1)`.
    #[inline]
    fn for_each_in(&self, x0: f64, x1: f64, y0: f64, y1: f64, mut visit: impl FnMut(u32)) {
        debug_assert!(self.covers(y1));
        let (c0, c1) = (self.scaled(x0) as usize, self.scaled(x1) as usize);
        let (r0, r1) = (self.scaled(y0) as usize, self.scaled(y1) as usize);
        if c0 >= self.cols.len() || r0 > r1 {
            return;
        }
        for col in &self.cols[c0..=c1.min(self.cols.len() - 1)] {
            if r0 >= col.len() {
                continue;
            }
            for cell in &col[r0..=r1.min(col.len() - 1)] {
                for &k in cell {
                    visit(k);
                }
            }
        }
    }
}

const NOT_IN_BATCH: u32 = u32::MAX;

/// The wake sweeps of the lazy disks: one bucket per sweep that has a wake, in sweep
/// order. An entry whose disk has since woken or been given an earlier wake is stale and
/// skipped by the caller.
///
/// A map and not a ring of one bucket per sweep over the next `max_skip + 1` sweeps: the
/// ring took 24/δ bytes whatever the number of disks (240 GB at δ = 1e-10, issue 11, F1)
/// and [`WakeQueue::first_after`] scanned it bucket by bucket. The map holds only the
/// sweeps with a wake (at most one per lazy disk and pending `wake_by`), and the entries of
/// a bucket are pushed and popped in the same order as in the ring, so the wakes are too.
struct WakeQueue {
    buckets: BTreeMap<u64, Vec<u32>>,
    /// Emptied buckets kept for reuse: waking is the fast kernel's inner loop, and a
    /// bucket per wake sweep would otherwise be an allocation per wake.
    spare: Vec<Vec<u32>>,
}

impl WakeQueue {
    fn new() -> WakeQueue {
        WakeQueue { buckets: BTreeMap::new(), spare: Vec::new() }
    }

    fn push(&mut self, t: u64, i: u32) {
        let spare = &mut self.spare;
        self.buckets.entry(t).or_insert_with(|| spare.pop().unwrap_or_default()).push(i);
    }

    /// Retires an emptied bucket.
    fn retire(&mut self, t: u64) {
        if let Some(bucket) = self.buckets.remove(&t) {
            debug_assert!(bucket.is_empty());
            self.spare.push(bucket);
        }
    }

    /// An entry of sweep `now`, removed; every sweep before `now` has been emptied.
    fn pop(&mut self, now: u64) -> Option<u32> {
        let bucket = self.buckets.get_mut(&now)?;
        let i = bucket.pop();
        if bucket.is_empty() {
            self.retire(now);
        }
        i
    }

    /// The first sweep after `now` with an entry that `live` accepts (dropping the
    /// stale entries met on the way).
    fn first_after(&mut self, now: u64, live: impl Fn(u64, u32) -> bool) -> Option<u64> {
        loop {
            let (&t, bucket) = self.buckets.range_mut(now + 1..).next()?;
            bucket.retain(|&i| live(t, i));
            if !bucket.is_empty() {
                return Some(t);
            }
            self.retire(t);
        }
    }
}

impl<S: Sizes> FreeFall<S> {
    /// The book-keeping of a deposition of `n` disks of radii `radii` (read only among
    /// disks of several sizes), at step `delta`, whose longest move is `longest_move`.
    pub(crate) fn new(n: usize, delta: f64, longest_move: f64, bodies: FixedBodies, radii: &[f64]) -> FreeFall<S> {
        let max_skip = ((MAX_FALL / delta).floor() as u64).max(MIN_SKIP);
        let radii = if S::EQUAL { Vec::new() } else { radii.to_vec() };
        let largest_radius = if S::EQUAL { UNIT_RADIUS } else { crate::packing::largest_radius(&radii) };
        FreeFall {
            delta,
            max_skip,
            guard: 2.5 * longest_move + 1e-9,
            lazy: vec![None; n],
            is_lazy: vec![false; n],
            lazy_count: 0,
            wake_queue: WakeQueue::new(),
            now: 0,
            next_try: vec![0; n],
            failures: vec![0; n],
            lazy_falls: 0,
            slot: vec![NOT_IN_BATCH; n],
            batch: Vec::new(),
            verdict: Vec::new(),
            skip: Vec::new(),
            near_pairs: Vec::new(),
            found: Vec::new(),
            cells: LazyCells::new(),
            long: Vec::new(),
            long_count: 0,
            long_falls: 0,
            long_fall: Vec::new(),
            bodies,
            radii,
            largest_radius,
        }
    }

    /// Disk `k`'s radius: the constant 0.5 among equal disks.
    #[inline(always)]
    fn radius(&self, k: usize) -> f64 {
        radius_in::<S>(&self.radii, k)
    }

    /// The largest radius: the constant 0.5 among equal disks.
    #[inline(always)]
    fn largest(&self) -> f64 {
        if S::EQUAL { UNIT_RADIUS } else { self.largest_radius }
    }

    /// True when disk `i` is falling lazily (the other disks must skip it).
    #[inline]
    pub(crate) fn is_lazy(&self, i: usize) -> bool {
        self.is_lazy[i]
    }

    /// The true height at the start of the current sweep of disk `k` stored at height
    /// `stored` (a lazy disk is stored where its lazy fall started).
    #[inline]
    pub(crate) fn height_now(&self, k: usize, stored: f64) -> f64 {
        self.lazy[k].map_or(stored, |f| f.height(stored, self.now, self.delta))
    }

    /// The earliest wake sweep of the lazy disks, if any disk is lazy.
    pub(crate) fn next_wake(&mut self) -> Option<u64> {
        if self.lazy_count == 0 {
            return None;
        }
        let lazy = &self.lazy;
        self.wake_queue.first_after(self.now, |t, i| lazy[i as usize].is_some_and(|f| f.wake == t))
    }

    /// Longest time a lazy disk's cell entry lags behind, as a height.
    fn staleness(&self) -> f64 {
        (self.max_skip + 1) as f64 * self.delta
    }

    /// Collects into `self.found` the lazy disks whose centres at the start of sweep
    /// `at` are within `G` (surface to surface) of a disk of radius `ri` at `p`: closer
    /// than `ri + r_k + G` to it (`1 + G` among equal disks).
    fn lazy_near(&mut self, p: Point, ri: f64, at: u64, positions: &[Point], grid: &CellGrid, skip_disk: usize) {
        self.found.clear();
        let guard = self.guard;
        // The farthest centre of a disk within `G`: `ri + r_max + G` (`1 + G`).
        let reach = ri + self.largest() + guard;
        let stale = self.staleness();
        let (lazy, found, radii) = (&self.lazy, &mut self.found, &self.radii);
        let delta = self.delta;
        let (x0, x1, y0, y1) = (p.x - reach, p.x + reach, p.y - reach, p.y + reach + stale);
        let visit = |k: u32| {
            let ku = k as usize;
            if ku == skip_disk {
                return;
            }
            if let Some(f) = lazy[ku] {
                let q = positions[ku];
                let qy = f.height(q.y, at, delta);
                let (dx, dy) = (q.x - p.x, qy - p.y);
                let near = ri + radius_in::<S>(radii, ku) + guard;
                if dx * dx + dy * dy < near * near {
                    found.push(k);
                }
            }
        };
        if self.cells.covers(y1) {
            self.cells.for_each_in(x0, x1, y0, y1, visit);
        } else {
            grid.for_each_in(x0, x1, y0, y1, visit);
        }
        if self.long_count > 0 {
            // The long fallers, by their true heights (found twice is harmless: every
            // use takes the found disks as a set).
            let far = reach + LONG_MARGIN;
            for_each_long(&self.long, p.x - far, p.x + far, |k| {
                let ku = k as usize;
                let f = lazy[ku].expect("a long faller is lazy");
                let q = positions[ku];
                let (dx, dy) = (q.x - p.x, f.height(q.y, at, delta) - p.y);
                let near = ri + radius_in::<S>(radii, ku) + guard + LONG_MARGIN;
                if ku != skip_disk && dx * dx + dy * dy < near * near {
                    found.push(k);
                }
            });
        }
    }

    /// Moves the wake of lazy disk `k` forward to sweep `t` (never later).
    fn wake_by(&mut self, k: usize, t: u64) {
        if let Some(f) = self.lazy[k].as_mut() {
            if t < f.wake {
                f.wake = t;
                self.wake_queue.push(t, k as u32);
            }
        }
    }

    /// Rule 2: disk `i` has just moved (during sweep `now`): the lazy disks that will be
    /// within `G` of it at the start of the next sweep (they fall δ meanwhile) wake then.
    pub(crate) fn after_move(&mut self, i: usize, positions: &[Point], grid: &CellGrid) {
        if self.lazy_count == 0 {
            return;
        }
        let t = self.now + 1;
        self.lazy_near(positions[i], self.radius(i), t, positions, grid, i);
        for n in 0..self.found.len() {
            let k = self.found[n] as usize;
            self.wake_by(k, t);
        }
    }

    /// Rule 3: disk `i` has come to rest at `positions[i]` (during sweep `now`): every
    /// lazy disk whose straight fall would bring it within `G` of it wakes before that.
    pub(crate) fn after_rest(&mut self, i: usize, positions: &[Point], grid: &CellGrid) {
        if self.lazy_count == 0 {
            return;
        }
        let p = positions[i];
        let (ri, guard) = (self.radius(i), self.guard);
        // The farthest centre of a disk within `G` of it: `ri + r_max + G` (`1 + G`).
        let reach = ri + self.largest() + guard;
        let top = p.y + reach + self.max_skip as f64 * self.delta + self.staleness();
        self.found.clear();
        let (lazy, found) = (&self.lazy, &mut self.found);
        let visit = |k: u32| {
            if lazy[k as usize].is_some() {
                found.push(k);
            }
        };
        if self.cells.covers(top) {
            self.cells.for_each_in(p.x - reach, p.x + reach, p.y - reach, top, visit);
        } else {
            grid.for_each_in(p.x - reach, p.x + reach, p.y - reach, top, visit);
        }
        for n in 0..self.found.len() {
            let k = self.found[n] as usize;
            let f = self.lazy[k].expect("found lazy");
            let q = positions[k];
            let y = f.height(q.y, self.now, self.delta);
            let travel = travel_to_within(Point::new(q.x, y), p, ri + self.radius(k) + guard);
            let t = self.now.saturating_add(sweeps_within(travel, self.delta).max(1));
            self.wake_by(k, t);
        }
        if self.long_count > 0 {
            // The long fallers above it, whatever their height: each wakes a margin
            // before its fall would bring it within `G` of the disk at rest.
            self.found.clear();
            let far = reach + LONG_MARGIN;
            let found = &mut self.found;
            for_each_long(&self.long, p.x - far, p.x + far, |k| found.push(k));
            for n in 0..self.found.len() {
                let k = self.found[n] as usize;
                let f = self.lazy[k].expect("a long faller is lazy");
                let q = positions[k];
                let y = f.height(q.y, self.now, self.delta);
                let travel = travel_to_within(Point::new(q.x, y), p, ri + self.radius(k) + guard + LONG_MARGIN);
                let t = self.now.saturating_add(sweeps_within(travel, self.delta).max(1));
                self.wake_by(k, t);
            }
        }
    }

    /// Puts back every lazy disk due to wake at sweep `now` at its lockstep position,
    /// refreshing its cell, and (rule 4) the lazy disks within `G` of it; calls
    /// `woken(disk, fall steps skipped)` for each.
    pub(crate) fn wake_due(
        &mut self,
        now: u64,
        positions: &mut [Point],
        grid: &mut CellGrid,
        mut woken: impl FnMut(u32, u64),
    ) {
        self.now = now;
        while let Some(i) = self.wake_queue.pop(now) {
            let iu = i as usize;
            let Some(f) = self.lazy[iu] else { continue };
            if f.wake != now {
                continue;
            }
            let steps = now - f.t_ref;
            if f.long {
                remove_long(&mut self.long, i, positions[iu]);
                self.long_count -= 1;
            } else {
                self.cells.remove(i, positions[iu]);
            }
            let y = f.height(positions[iu].y, now, self.delta);
            positions[iu].y = y;
            self.lazy[iu] = None;
            self.is_lazy[iu] = false;
            self.lazy_count -= 1;
            grid.update(i, &positions[iu]);
            self.lazy_falls += steps;
            woken(i, steps);
            self.lazy_near(positions[iu], self.radius(iu), now, positions, grid, iu);
            for n in 0..self.found.len() {
                let k = self.found[n] as usize;
                self.wake_by(k, now);
            }
        }
    }

    /// The positions at the start of sweep `at` (`t_ref <= at <= wake` of every lazy
    /// disk): the lazy disks where their falls have brought them, not where they are
    /// stored. For snapshots of a flow ([`super::Frames`]); the dynamics never needs it.
    pub(crate) fn positions_at(&self, positions: &[Point], at: u64) -> Vec<Point> {
        let mut out = positions.to_vec();
        for (p, f) in out.iter_mut().zip(&self.lazy) {
            if let Some(f) = f {
                p.y = f.height(p.y, at, self.delta);
            }
        }
        out
    }

    /// Debug builds: panics unless every lazy disk is at least `G` (surface to surface)
    /// from every disk that is not lazy, every fixed body and the base at the start of
    /// sweep `now` (the invariant above).
    #[cfg(debug_assertions)]
    pub(crate) fn check_invariant(&self, now: u64, positions: &[Point], grid: &CellGrid) {
        for (i, f) in self.lazy.iter().enumerate() {
            let Some(f) = f else { continue };
            let ri = self.radius(i);
            // The farthest centre of a disk within `G`; the non-lazy disks' cell entries
            // are where they are.
            let reach = ri + self.largest() + self.guard;
            let p = Point::new(positions[i].x, f.height(positions[i].y, now, self.delta));
            let gap = p.y - ri;
            assert!(gap >= self.guard - 1e-9, "sweep {now}: lazy disk {i} at {p:?} is {gap} from the base");
            grid.for_each_in(p.x - reach, p.x + reach, p.y - reach, p.y + reach, |k| {
                let ku = k as usize;
                if ku != i && self.lazy[ku].is_none() {
                    let gap = (positions[ku] - p).norm() - ri - self.radius(ku);
                    assert!(
                        gap >= self.guard - 1e-9,
                        "sweep {now}: lazy disk {i} at {p:?} (since {}, wake {}) is {gap} from disk {ku} at {:?}",
                        f.t_ref,
                        f.wake,
                        positions[ku]
                    );
                }
            });
            for part in self.bodies.parts() {
                let gap = part.gap(p, ri);
                assert!(gap >= self.guard - 1e-9, "sweep {now}: lazy disk {i} at {p:?} is {gap} from {:?}", part.owner);
            }
        }
    }

    /// Rule 1, at the start of sweep `now`: makes lazy the disks of `sweep` that fall
    /// freely and may go on doing so for at least [`MIN_SKIP`] sweeps, and removes them
    /// from `sweep`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn start_lazy_falls(
        &mut self,
        now: u64,
        sweep: &mut Vec<u32>,
        positions: &[Point],
        supports: &[[Support; 2]],
        is_stable: impl Fn(usize) -> bool,
        has_dependents: impl Fn(usize) -> bool,
        grid: &CellGrid,
    ) {
        self.now = now;
        self.cells.dense_rows = grid.dense_rows() as usize;
        self.cells.scale = grid.scale();
        self.batch.clear();
        for &i in sweep.iter() {
            let iu = i as usize;
            // Low enough to come within `G` of the base within `MIN_SKIP` sweeps.
            let floor_y = self.radius(iu) + self.guard + MIN_SKIP as f64 * self.delta;
            if supports[iu] == [Support::None, Support::None]
                && self.next_try[iu] <= now
                && positions[iu].y > floor_y
                && !has_dependents(iu)
            {
                self.slot[iu] = self.batch.len() as u32;
                self.batch.push(i);
            }
        }
        if self.batch.is_empty() {
            return;
        }
        self.judge_batch(positions, &is_stable, grid);
        let mut any = false;
        for b in 0..self.batch.len() {
            let i = self.batch[b] as usize;
            self.slot[i] = NOT_IN_BATCH;
            if self.verdict[b] == Verdict::Open {
                let wake = now + self.skip[b];
                let long = self.long_fall[b];
                self.lazy[i] = Some(LazyFall { t_ref: now, wake, long });
                self.is_lazy[i] = true;
                self.lazy_count += 1;
                if long {
                    insert_long(&mut self.long, i as u32, positions[i]);
                    self.long_count += 1;
                    self.long_falls += 1;
                } else {
                    self.cells.insert(i as u32, positions[i]);
                }
                self.wake_queue.push(wake, i as u32);
                self.failures[i] = 0;
                any = true;
            } else {
                self.next_try[i] = now + (1u64 << self.failures[i].min(MAX_BACKOFF_LOG2));
                self.failures[i] += 1;
            }
        }
        if any {
            sweep.retain(|&i| self.lazy[i as usize].is_none());
        }
    }

    /// Decides every candidate of the batch: `verdict[b]` and, if open, `skip[b]`.
    fn judge_batch(&mut self, positions: &[Point], is_stable: &impl Fn(usize) -> bool, grid: &CellGrid) {
        let (delta, guard, max_skip, now) = (self.delta, self.guard, self.max_skip, self.now);
        let fall = max_skip as f64 * delta;
        self.verdict.clear();
        self.skip.clear();
        self.long_fall.clear();
        self.near_pairs.clear();
        for b in 0..self.batch.len() {
            let i = self.batch[b] as usize;
            let p = positions[i];
            let ri = self.radius(i);
            // The farthest centre of a disk within `G`: `ri + r_max + G` (`1 + G`).
            let reach = ri + self.largest() + guard;
            // Within `G` of the base before the lazy fall ends: stop short of it.
            let to_base = p.y - ri - guard;
            let mut skip = max_skip.min(sweeps_within(to_base, delta));
            let mut verdict = Verdict::Open;
            let (lazy, slot, near_pairs, radii) = (&self.lazy, &self.slot, &mut self.near_pairs, &self.radii);
            // Up to `reach` above: a lazy disk has no say here (it falls in lockstep with
            // `i` and is not in the batch), so its stale cell entry need not be reached,
            // and a disk that is not lazy has its entry where it is; none higher than
            // `reach` above `p` is near or in the way (`travel_to_within` is infinite).
            grid.for_each_in(p.x - reach, p.x + reach, p.y - reach - fall, p.y + reach, |k| {
                let ku = k as usize;
                if ku == i || verdict == Verdict::Failed {
                    return;
                }
                let mut q = positions[ku];
                if let Some(f) = lazy[ku] {
                    q.y = f.height(q.y, now, delta);
                }
                let (dx, dy) = (q.x - p.x, q.y - p.y);
                // Within `G` of disk `k`, surface to surface.
                let within = ri + radius_in::<S>(radii, ku) + guard;
                let near = dx * dx + dy * dy < within * within;
                if lazy[ku].is_some() || slot[ku] != NOT_IN_BATCH {
                    // Falls in lockstep with `i`: their gap stays as it is, however
                    // small. A close candidate is recorded in case it stays behind.
                    // Both ways: the other one may have stopped looking (it failed).
                    if near && slot[ku] != NOT_IN_BATCH {
                        near_pairs.push((b as u32, slot[ku]));
                        near_pairs.push((slot[ku], b as u32));
                    }
                } else if is_stable(ku) {
                    let travel = travel_to_within(p, q, within);
                    skip = skip.min(sweeps_within(travel, delta));
                } else if near {
                    // A moving disk within `G`.
                    verdict = Verdict::Failed;
                }
            });
            // The fixed bodies below it are resting bodies: stop `G` short of them.
            skip =
                skip.min(sweeps_within(travel_to_fixed_bodies(p, ri, p.y - reach - fall, &self.bodies, guard), delta));
            if skip < MIN_SKIP {
                verdict = Verdict::Failed;
            }
            // Clear for the longest lazy fall, high up: perhaps clear much further.
            let mut long = false;
            if verdict == Verdict::Open && skip == max_skip && p.y > LONG_FALL_ABOVE {
                let far = long_fall_sweeps::<S>(
                    p,
                    i,
                    positions,
                    radii,
                    lazy,
                    is_stable,
                    grid,
                    reach,
                    guard,
                    delta,
                    &self.bodies,
                );
                if far > max_skip {
                    (skip, long) = (far, true);
                }
            }
            self.verdict.push(verdict);
            self.skip.push(skip);
            self.long_fall.push(long);
        }
        // A candidate that stays in the sweeps is a moving disk: its neighbours within
        // `G` cannot start a lazy fall either (rule 1), and so on.
        let mut failed: Vec<u32> =
            (0..self.batch.len() as u32).filter(|&b| self.verdict[b as usize] == Verdict::Failed).collect();
        if failed.is_empty() {
            return;
        }
        self.near_pairs.sort_unstable();
        while let Some(b) = failed.pop() {
            let from = self.near_pairs.partition_point(|&(a, _)| a < b);
            for e in from..self.near_pairs.len() {
                let (a, c) = self.near_pairs[e];
                if a != b {
                    break;
                }
                if self.verdict[c as usize] == Verdict::Open {
                    self.verdict[c as usize] = Verdict::Failed;
                    failed.push(c);
                }
            }
        }
    }
}

/// The sweeps a disk at `p` (disk `i`, high up and with nothing moving within `G`; `reach`
/// its `r_i + r_max + G`) may
/// fall lazily in one long fall: until a diameter ([`LONG_MARGIN`], plus a rounding
/// allowance of a few ulps of its height) before its straight fall brings it within `G`
/// of the base or of a resting disk, at any depth. The disks that move meanwhile are
/// the concern of rules 2 and 3, as for any lazy fall; the lazy ones fall with it.
#[allow(clippy::too_many_arguments)]
fn long_fall_sweeps<S: Sizes>(
    p: Point,
    i: usize,
    positions: &[Point],
    radii: &[f64],
    lazy: &[Option<LazyFall>],
    is_stable: &impl Fn(usize) -> bool,
    grid: &CellGrid,
    reach: f64,
    guard: f64,
    delta: f64,
    bodies: &FixedBodies,
) -> u64 {
    let ri = radius_in::<S>(radii, i);
    let mut travel = (p.y - ri - guard).min(travel_to_fixed_bodies(p, ri, 0.0, bodies, guard));
    // Every disk in the column below (and up to `reach` above), the far empty cells
    // costing nothing (`CellGrid::for_each_in` goes through the occupied sparse cells).
    grid.for_each_in(p.x - reach, p.x + reach, 0.0, p.y + reach, |k| {
        let ku = k as usize;
        if ku != i && lazy[ku].is_none() && is_stable(ku) {
            travel = travel.min(travel_to_within(p, positions[ku], ri + radius_in::<S>(radii, ku) + guard));
        }
    });
    let rounding = p.y * f64::EPSILON * 16.0;
    sweeps_within(travel - LONG_MARGIN - rounding, delta)
}

/// Calls `visit` with every long faller whose column meets `[x0, x1]`.
#[inline]
fn for_each_long(long: &[Vec<u32>], x0: f64, x1: f64, mut visit: impl FnMut(u32)) {
    // `as` truncates and saturates: a negative bound is column 0.
    let (c0, c1) = (x0 as usize, x1 as usize);
    if c0 >= long.len() {
        return;
    }
    for col in &long[c0..=c1.min(long.len() - 1)] {
        col.iter().for_each(|&k| visit(k));
    }
}

fn insert_long(long: &mut Vec<Vec<u32>>, i: u32, p: Point) {
    let c = p.x as usize;
    if c >= long.len() {
        long.resize_with(c + 1, Vec::new);
    }
    long[c].push(i);
}

fn remove_long(long: &mut [Vec<u32>], i: u32, p: Point) {
    let col = &mut long[p.x as usize];
    let at = col.iter().position(|&k| k == i).expect("a long faller is in its column");
    col.swap_remove(at);
}

/// Whole fall steps of `delta` in `travel` (`floor`, 0 for negative travel, saturating
/// for infinite travel: `as` truncates towards zero and saturates).
#[inline]
fn sweeps_within(travel: f64, delta: f64) -> u64 {
    (travel.max(0.0) / delta) as u64
}

/// How far a disk of radius `ri` at `p` falls straight down, at most to the height
/// `down_to`, before it comes within `guard` (surface to surface) of a fixed body whose
/// contact region reaches above `down_to` (0 if it is already; infinite if it meets none):
/// the least of the primitives' guard travels ([`crate::contact::Primitive::guard_travel`]).
fn travel_to_fixed_bodies(p: Point, ri: f64, down_to: f64, bodies: &FixedBodies, guard: f64) -> f64 {
    let mut travel = f64::INFINITY;
    for (_, part) in bodies.parts_near(p.x - guard, p.x + guard, down_to - guard, p.y + guard, ri) {
        travel = travel.min(part.guard_travel(p, ri, guard));
    }
    travel
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Equal;

    fn start(ff: &mut FreeFall<Equal>, sweep: &mut Vec<u32>, positions: &[Point], supports: &[[Support; 2]]) {
        let grid = CellGrid::new(8.0, positions);
        let stable = |k: usize| supports[k][0] == Support::Base || supports[k][1] != Support::None;
        ff.start_lazy_falls(0, sweep, positions, supports, stable, |_| false, &grid);
    }

    #[test]
    fn travel_to_within_reach() {
        let q = Point::new(0.0, 0.0);
        assert_eq!(travel_to_within(Point::new(0.0, 5.0), q, 1.0), 4.0);
        assert_eq!(travel_to_within(Point::new(1.5, 5.0), q, 1.0), f64::INFINITY);
        assert_eq!(travel_to_within(Point::new(0.0, -3.0), q, 1.0), f64::INFINITY);
        assert_eq!(travel_to_within(Point::new(0.0, 0.5), q, 1.0), 0.0);
    }

    #[test]
    fn a_lone_disk_falls_lazily_for_at_most_one_diameter() {
        let delta = 0.01;
        let positions = vec![Point::new(2.0, 10.5)];
        let supports = vec![[Support::None; 2]];
        let mut ff = FreeFall::<Equal>::new(1, delta, delta, FixedBodies::none(), &[]);
        let mut sweep = vec![0u32];
        start(&mut ff, &mut sweep, &positions, &supports);
        assert!(sweep.is_empty() && ff.is_lazy(0));
        assert_eq!(ff.next_wake(), Some(ff.max_skip));
        assert_eq!(ff.max_skip, 100);
    }

    #[test]
    fn the_wake_queue_holds_only_live_wakes_at_any_delta() {
        // δ = 1e-12: the ring of one bucket per sweep it replaces had 1e12 + 2 buckets
        // (24 TB, issue 11, F1). The map holds the one wake sweep there is.
        let positions = vec![Point::new(2.0, 10.5)];
        let supports = vec![[Support::None; 2]];
        let mut ff = FreeFall::<Equal>::new(1, 1e-12, 1e-12, FixedBodies::none(), &[]);
        let mut sweep = vec![0u32];
        start(&mut ff, &mut sweep, &positions, &supports);
        assert!(sweep.is_empty() && ff.is_lazy(0));
        assert_eq!(ff.wake_queue.buckets.len(), 1);
        assert_eq!(ff.next_wake(), Some(ff.max_skip));
        assert_eq!(ff.max_skip, 1_000_000_000_000);
    }

    #[test]
    fn the_wake_queue_keeps_the_order_of_a_ring_bucket() {
        let mut q = WakeQueue::new();
        for (t, i) in [(5, 1), (5, 2), (9, 3), (7, 4)] {
            q.push(t, i);
        }
        // A bucket whose entries are all stale is dropped on the way to the first live one.
        assert_eq!(q.first_after(0, |t, _| t != 5), Some(7));
        assert!(!q.buckets.contains_key(&5));
        assert_eq!((q.pop(7), q.pop(7)), (Some(4), None));
        // Last in, first out within a sweep, an entry pushed while the sweep is drained
        // included; nothing is left once every bucket is drained.
        q.push(9, 5);
        assert_eq!((q.pop(9), q.pop(9), q.pop(9)), (Some(5), Some(3), None));
        assert!(q.buckets.is_empty());
        assert_eq!(q.first_after(0, |_, _| true), None);
    }

    #[test]
    fn stops_short_of_a_resting_disk_below() {
        let delta = 0.01;
        let positions = vec![Point::new(2.0, 0.5), Point::new(2.3, 2.0)];
        let supports = vec![[Support::Base, Support::None], [Support::None; 2]];
        let mut ff = FreeFall::<Equal>::new(2, delta, delta, FixedBodies::none(), &[]);
        let mut sweep = vec![1u32];
        start(&mut ff, &mut sweep, &positions, &supports);
        let wake = ff.next_wake().unwrap();
        let travel = 1.5 - ((1.0 + ff.guard).powi(2) - 0.09f64).sqrt();
        assert_eq!(wake, (travel / delta).floor() as u64);
        // At its wake its gap to the resting disk is still at least the guard.
        let y = 2.0 - wake as f64 * delta;
        assert!(((y - 0.5).hypot(0.3) - 1.0) >= ff.guard - 1e-12);
    }

    #[test]
    fn a_moving_neighbour_keeps_a_disk_stepping_but_a_close_falling_one_does_not() {
        let delta = 0.01;
        // Disk 1 is moving (rolling on disk 2) and within the guard gap of disk 0.
        let positions = vec![Point::new(2.0, 5.0), Point::new(3.01, 5.0), Point::new(3.5, 4.2)];
        let supports = vec![[Support::None; 2], [Support::Disk(2), Support::None], [Support::Base, Support::None]];
        let mut ff = FreeFall::<Equal>::new(3, delta, delta, FixedBodies::none(), &[]);
        let mut sweep = vec![0u32];
        start(&mut ff, &mut sweep, &positions, &supports);
        assert_eq!(sweep, vec![0]);
        // Two falling disks, one just above the other or side by side, nearly touching:
        // they fall lazily together and keep their gap.
        for other in [Point::new(2.0, 6.000001), Point::new(3.000001, 5.0)] {
            let positions = vec![Point::new(2.0, 5.0), other];
            let supports = vec![[Support::None; 2]; 2];
            let mut ff = FreeFall::<Equal>::new(2, delta, delta, FixedBodies::none(), &[]);
            let mut sweep = vec![0u32, 1];
            start(&mut ff, &mut sweep, &positions, &supports);
            assert!(sweep.is_empty());
        }
        // If one of them cannot fall lazily (disk 0 is about to land on disk 2), the
        // other keeps stepping too, although its own way down is clear.
        let positions = vec![Point::new(2.0, 1.53), Point::new(3.000001, 1.53), Point::new(2.0, 0.5)];
        let supports = vec![[Support::None; 2], [Support::None; 2], [Support::Base, Support::None]];
        let mut ff = FreeFall::<Equal>::new(3, delta, delta, FixedBodies::none(), &[]);
        let mut sweep = vec![0u32, 1];
        start(&mut ff, &mut sweep, &positions, &supports);
        assert_eq!(sweep, vec![0, 1]);
    }

    #[test]
    fn a_move_near_a_lazy_disk_wakes_it_and_its_close_neighbours() {
        let delta = 0.01;
        let mut positions = vec![Point::new(2.0, 5.0), Point::new(3.000001, 5.0), Point::new(5.0, 5.0)];
        let supports = vec![[Support::None; 2]; 3];
        let mut ff = FreeFall::<Equal>::new(3, delta, delta, FixedBodies::none(), &[]);
        let mut sweep = vec![0u32, 1];
        start(&mut ff, &mut sweep, &positions, &supports);
        let mut grid = CellGrid::new(8.0, &positions);
        // Disk 2 moves next to disk 1 during sweep 0 (its true place is unchanged).
        positions[2] = Point::new(4.01, 5.0);
        grid.update(2, &positions[2]);
        ff.after_move(2, &positions, &grid);
        assert_eq!(ff.next_wake(), Some(1));
        let mut woken = vec![];
        ff.wake_due(1, &mut positions, &mut grid, |i, s| woken.push((i, s)));
        woken.sort();
        assert_eq!(woken, vec![(0, 1), (1, 1)]);
        assert!((positions[0].y - (5.0 - delta)).abs() < 1e-15);
    }
}
