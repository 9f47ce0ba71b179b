//! The tap: a vertical expansion by `A`, Monte Carlo disordering, and a new deposition
//! (`docs/reference/model.md`, "Tap").

use crate::bodies::FixedBodies;
use crate::error::{Error, Result};
use crate::geometry::{Hit, lift_to_contact};
use crate::grid::CellGrid;
use crate::interrupt::{Interrupt, Poller};
use crate::kernel::{DepositParams, DepositStats, Equal, PerDisk, Sizes, deposit, radius_in};
use crate::math::{Point, Vector};
use crate::packing::Packing;
use crate::rng::Rng;
use crate::rules::{McOrder, McStep, check_mc_loops, check_scale_from};
use crate::support::Support;

/// Parameters of a tap, made from a model ([`crate::Model::tap_params`]), which holds
/// their defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TapParams {
    /// Expansion factor `A > 1`; the tap intensity is `Γ = sqrt(A - 1)`.
    pub amplitude: f64,
    /// Monte Carlo loops over all disks after the expansion (the paper: about 20).
    pub mc_loops: u32,
    /// Order of the disks within a loop.
    pub mc_order: McOrder,
    /// Distribution of a displacement.
    pub mc_step: McStep,
    /// Height the expansion is measured from: `y -> scale_from + A (y - scale_from)`.
    /// The paper multiplies `y` by `A` (`scale_from = 0`); `0.5` keeps the first layer
    /// on the base.
    pub scale_from: f64,
    /// The deposition after the disordering.
    pub deposit: DepositParams,
}

impl TapParams {
    /// Checks the parameters (the rules' checks are those of [`crate::rules`]).
    pub fn check(&self) -> Result<()> {
        if !self.amplitude.is_finite() || self.amplitude <= 1.0 {
            return Err(Error::InvalidParameter(format!("amplitude A must be > 1, got {}", self.amplitude)));
        }
        check_scale_from(self.scale_from)?;
        check_mc_loops(self.mc_loops.into())?;
        self.deposit.check()
    }
}

/// Counts of what a tap did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TapStats {
    /// Monte Carlo displacements accepted.
    pub mc_accepted: u64,
    /// Monte Carlo displacements rejected for an overlap.
    pub mc_rejected: u64,
    /// The deposition.
    pub deposit: DepositStats,
}

/// Taps `packing` in place: expand, disorder, clear all supports, deposit.
///
/// Disordering: `mc_loops` loops; in each, every disk in turn (increasing index, or a
/// fresh permutation drawn with [`Rng::shuffle`] for [`McOrder::Shuffled`]) draws a
/// displacement from two uniforms `u1, u2` and moves by it unless the new centre
/// overlaps another disk (centres closer than `r_i + r_k`, 1 among equal disks), a wall
/// or the base (closer than `r_i`). The step's length is the same for every disk. With `s = A − 1`:
/// [`McStep::Length`] moves a length `s u1` in the direction `2π u2`; [`McStep::Area`]
/// a length `s √u1` in the direction `2π u2`; [`McStep::Axes`] by
/// `(s (2 u1 − 1), s (2 u2 − 1))`.
pub fn tap(packing: &mut Packing, params: &TapParams, rng: &mut Rng, interrupt: &dyn Interrupt) -> Result<TapStats> {
    params.check()?;
    expand(packing, params.amplitude, params.scale_from);
    // The deposition checks δ against the heights it starts from; checking the expanded
    // heights now refuses a δ too fine for them before the Monte Carlo loops, not after.
    let top = packing.positions.iter().map(|p| p.y).fold(0.5, f64::max);
    params.deposit.check_scene(packing.width, top)?;
    let mut stats = TapStats::default();
    let width = packing.width;
    let mut grid = CellGrid::with_cell(width, &packing.positions, packing.cell_size());
    let rmax = packing.largest_radius();
    // Among equal disks the overlap test takes the constant radius 0.5 (the loop of
    // before radii, constants folded); among disks of several sizes, each disk's.
    if packing.is_monodisperse() {
        disorder::<Equal>(packing, params, rng, interrupt, &mut grid, rmax, &mut stats)?;
    } else {
        disorder::<PerDisk>(packing, params, rng, interrupt, &mut grid, rmax, &mut stats)?;
    }
    packing.supports.iter_mut().for_each(|s| *s = [Support::None; 2]);
    stats.deposit = deposit(packing, &params.deposit, rng, interrupt)?;
    Ok(stats)
}

/// The Monte Carlo loops of [`tap`], the radii read as `S` says.
fn disorder<S: Sizes>(
    packing: &mut Packing,
    params: &TapParams,
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
    grid: &mut CellGrid,
    rmax: f64,
    stats: &mut TapStats,
) -> Result<()> {
    let width = packing.width;
    let max_step = params.amplitude - 1.0;
    let mut order: Vec<usize> = (0..packing.len()).collect();
    // Polled per displacement, not per loop: one loop over 10^7 disks takes seconds.
    let mut poller = Poller::new(interrupt);
    for _ in 0..params.mc_loops {
        if params.mc_order == McOrder::Shuffled {
            order.iter_mut().enumerate().for_each(|(k, i)| *i = k);
            rng.shuffle(&mut order);
        }
        for &i in &order {
            poller.work(1)?;
            let p = packing.positions[i];
            let q = p + displacement(params.mc_step, max_step, rng);
            let r = radius_in::<S>(&packing.radii, i);
            if accept::<S>(&packing.positions, &packing.radii, rmax, grid, i, q, width)
                && clear_of_bodies(&packing.bodies, p, q, r)
            {
                packing.positions[i] = q;
                grid.update(i as u32, &q);
                stats.mc_accepted += 1;
            } else {
                stats.mc_rejected += 1;
            }
        }
    }
    Ok(())
}

/// The expansion: the centre of every disk goes from `y` to `base + a (y − base)`; the
/// fixed bodies stay. Among fixed bodies the disks are lifted one at a time, the highest
/// first (ties by index), each straight up towards that height and stopped at its first
/// contact with an obstacle or a disk already lifted ([`crate::geometry::lift_to_contact`], placed at
/// contact exactly): the disks under an obstacle are held down by it, and no disk ever
/// overlaps one. Without bodies nothing can stop a lift (the expansion only widens the
/// vertical gaps), so the literal loop runs: the paper's box keeps its bits.
fn expand(packing: &mut Packing, a: f64, base: f64) {
    if packing.bodies.is_empty() {
        if packing.is_monodisperse() {
            for p in &mut packing.positions {
                p.y = base + a * (p.y - base);
            }
        } else {
            // A disk smaller than the height the expansion is measured from (radius
            // below `scale_from = 0.5`) would go below the base: it stays on it.
            for (p, &r) in packing.positions.iter_mut().zip(&packing.radii) {
                p.y = (base + a * (p.y - base)).max(r);
            }
        }
        return;
    }
    let cell = packing.cell_size();
    let rmax = packing.largest_radius();
    let radii = &packing.radii;
    let positions = &mut packing.positions;
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.sort_by(|&i, &j| positions[j].y.total_cmp(&positions[i].y).then(i.cmp(&j)));
    let mut grid = CellGrid::with_cell(packing.width, positions, cell);
    for &i in &order {
        let p = positions[i];
        let ri = radii[i];
        let reach = ri + rmax;
        let target = base + a * (p.y - base);
        let rise = target - p.y;
        let parts = packing.bodies.parts_near(p.x, p.x, p.y, target, ri);
        let mut candidates = Vec::new();
        grid.for_each_in(p.x - reach, p.x + reach, p.y, target + reach, |k| {
            if k as usize != i {
                candidates.push((k, positions[k as usize], radii[k as usize]));
            }
        });
        let y = match lift_to_contact(p, ri, rise, parts, candidates) {
            Some(Hit { obstacle: Support::Disk(k), .. }) => {
                let q = positions[k as usize];
                let d = ri + radii[k as usize];
                let dx = p.x - q.x;
                q.y - (d * d - dx * dx).sqrt()
            }
            // A fixed body's primitive stops it at its contact exactly.
            Some(hit) => packing.bodies.parts()[hit.part as usize].landing_after_lift(p, ri, hit.travel),
            None => target,
        };
        // Never below where it was (a contact met at rise 0 leaves it there).
        positions[i].y = y.max(p.y);
        grid.update(i as u32, &positions[i]);
    }
}

/// True when a disk of radius `r` centred at `q` overlaps no fixed body (touching is
/// allowed, as between disks): an obstacle closer than `r + R`, a wall closer than `r`,
/// or a straight path from `p` that crosses a wall.
#[inline]
fn clear_of_bodies(bodies: &FixedBodies, p: Point, q: Point, r: f64) -> bool {
    bodies.is_empty() || (bodies.overlap(q, r, 0.0).is_none() && !bodies.path_crosses_a_face(p, q))
}

/// One Monte Carlo displacement of largest length (or side) `s` (see [`tap`]).
fn displacement(step: McStep, s: f64, rng: &mut Rng) -> Vector {
    let (u1, u2) = (rng.uniform(), rng.uniform());
    match step {
        McStep::Length | McStep::Area => {
            let r = if step == McStep::Length { s * u1 } else { s * u1.sqrt() };
            let angle = 2.0 * std::f64::consts::PI * u2;
            Vector::new(r * angle.cos(), r * angle.sin())
        }
        McStep::Axes => Vector::new(s * (2.0 * u1 - 1.0), s * (2.0 * u2 - 1.0)),
    }
}

/// True when disk `i` (radius `r_i`) moved to `q` is inside the box (its centre at
/// least `r_i` from the walls and the base) and no closer than `r_i + r_k` to any other
/// disk `k` (touching is allowed): `|q − q_k|² >= d * d`, `d * d = 1.0` among equal disks.
fn accept<S: Sizes>(
    positions: &[Point],
    radii: &[f64],
    rmax: f64,
    grid: &CellGrid,
    i: usize,
    q: Point,
    width: f64,
) -> bool {
    let r = radius_in::<S>(radii, i);
    if q.x < r || q.x > width - r || q.y < r {
        return false;
    }
    let mut free = true;
    let reach = r + if S::EQUAL { crate::packing::UNIT_RADIUS } else { rmax };
    grid.for_each_in(q.x - reach, q.x + reach, q.y - reach, q.y + reach, |k| {
        let d = r + radius_in::<S>(radii, k as usize);
        free &= k as usize == i || (positions[k as usize] - q).norm_squared() >= d * d;
    });
    free
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Kernel, Model, NeverInterrupt, random_initial};

    /// The tap of intensity `gamma` (`A = 1 + Γ²`) with the plain kernel at δ = 0.01.
    fn plain_tap(gamma: f64) -> TapParams {
        Model { delta: 0.01, kernel: Kernel::Plain, ..Model::default() }.tap_params(1.0 + gamma * gamma).unwrap()
    }

    #[test]
    fn taps_leave_valid_deposits() {
        let pos =
            random_initial(300, 10.0, &FixedBodies::none(), 0.3, None, &mut Rng::new(1), &NeverInterrupt).unwrap();
        let mut p = Packing::new(10.0, FixedBodies::none(), pos, None, None).unwrap();
        let mut rng = Rng::new(2);
        deposit(&mut p, &plain_tap(0.5).deposit, &mut rng, &NeverInterrupt).unwrap();
        for gamma in [0.173, 0.5, 1.0, 1.414] {
            let stats = tap(&mut p, &plain_tap(gamma), &mut rng, &NeverInterrupt).unwrap();
            p.check_deposited().unwrap();
            assert!(stats.mc_accepted > 0);
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        let mut p = Packing::new(3.0, FixedBodies::none(), vec![], None, None).unwrap();
        for amplitude in [1.0, 0.5, f64::NAN] {
            let params = TapParams { amplitude, ..plain_tap(0.5) };
            assert!(tap(&mut p, &params, &mut Rng::new(0), &NeverInterrupt).is_err());
        }
        assert!(Model::default().tap_params(f64::NAN).is_err());
        let params = TapParams { mc_loops: crate::rules::MAX_MC_LOOPS + 1, ..plain_tap(0.5) };
        assert!(params.check().unwrap_err().to_string().contains("mc_loops"));
        let params = TapParams { scale_from: 0.7, ..plain_tap(0.5) };
        assert!(params.check().unwrap_err().to_string().contains("scale_from"));
        // The deposition's parameters are checked with the tap's, before anything moves.
        let mut params = plain_tap(0.5);
        params.deposit.kernel = Kernel::Fast;
        params.deposit.rules.move_order = crate::MoveOrder::RandomPick;
        assert!(params.check().unwrap_err().to_string().contains("move_order"));
    }
}
