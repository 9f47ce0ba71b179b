//! A loose random placement of disks to deposit from.

use crate::bodies::FixedBodies;
use crate::error::{Error, Result};
use crate::grid::CellGrid;
use crate::interrupt::{Interrupt, Poller};
use crate::math::Point;
use crate::packing::{UNIT_RADIUS, check_disk_count, check_radii, check_width, largest_radius};
use crate::rng::Rng;

/// Largest area fraction accepted: random sequential addition jams near 0.547.
pub const MAX_INITIAL_PACKING: f64 = 0.5;

/// `n` non-overlapping centres placed by random sequential addition in the box
/// `[0, width] x [0, height]` among the fixed `bodies` (an attempt that overlaps one is
/// rejected), of disks of the given `radii` (one per disk, checked by [`check_radii`];
/// `None` for equal disks of diameter 1), polling `interrupt` every few thousand attempts
/// (a placement near the highest packing makes millions of rejected attempts; issue 11,
/// F8). `height` makes the disks' areas `π r_i²` cover the fraction `packing` of the box up
/// to it (`height = n π / (4 width packing)` among equal disks; at least the largest
/// diameter; the bodies' area is not taken out of it). The disks are placed largest first
/// (ties by index: a large disk finds no room once the small ones fill the box), each
/// attempt drawing `x` then `y` uniformly over the centres that keep it inside the box
/// (`r_i <= x <= width − r_i`, `r_i <= y <= height − r_i`), rejected closer than
/// `r_i + r_k` to a placed disk `k`.
pub fn random_initial(
    n: usize,
    width: f64,
    bodies: &FixedBodies,
    packing: f64,
    radii: Option<&[f64]>,
    rng: &mut Rng,
    interrupt: &dyn Interrupt,
) -> Result<Vec<Point>> {
    check_width(width)?;
    bodies.check(width)?;
    if !packing.is_finite() || packing <= 0.0 || packing > MAX_INITIAL_PACKING {
        return Err(Error::InvalidParameter(format!("packing must be in (0, {MAX_INITIAL_PACKING}], got {packing}")));
    }
    // Before the allocations below, which would abort the process for a huge n.
    check_disk_count(n)?;
    if let Some(radii) = radii {
        check_radii(radii, n, width)?;
        if !bodies.walls().is_empty() {
            bodies.check_reach(width, largest_radius(radii))?;
        }
    }
    let rmax = radii.map_or(UNIT_RADIUS, largest_radius);
    let height = match radii {
        None => (n as f64 * std::f64::consts::PI / (4.0 * width * packing)).max(1.0),
        Some(radii) => {
            let area: f64 = radii.iter().map(|&r| std::f64::consts::PI * r * r).sum();
            (area / (width * packing)).max(2.0 * rmax)
        }
    };
    let above_walls = bodies.walls().iter().map(|w| w.a.y.max(w.b.y)).reduce(f64::max);
    let mut grid = CellGrid::empty_with_cell(width, height + above_walls.unwrap_or(0.0), n, 2.0 * rmax);
    // The order of placement: by index for equal disks (the stream of before radii),
    // largest first among disks of several sizes. `placed[k]` is disk `order[k]`.
    let mut order: Vec<usize> = (0..n).collect();
    if let Some(radii) = radii {
        order.sort_by(|&i, &j| radii[j].total_cmp(&radii[i]));
    }
    let radius_of = |k: usize| radii.map_or(UNIT_RADIUS, |radii| radii[order[k]]);
    let mut placed: Vec<Point> = Vec::with_capacity(n);
    let max_attempts = 10_000 * (n as u64 + 10);
    let mut attempts = 0u64;
    let mut poller = Poller::new(interrupt);
    while placed.len() < n {
        attempts += 1;
        poller.work(1)?;
        if attempts > max_attempts {
            return Err(Error::InvalidParameter(format!(
                "could not place {n} disks at packing {packing} in width {width} (placed {}); try a lower packing",
                placed.len()
            )));
        }
        let r = radius_of(placed.len());
        // `width - 2r` is `width - 1.0` for equal disks, bit for bit.
        let (xs, ys) = (width - 2.0 * r, height - 2.0 * r);
        let mut p = Point::new(r + xs * rng.uniform(), r + ys * rng.uniform());
        if let Some(above) = above_walls {
            // Among walls the placement starts above the highest of them, so that no disk
            // starts under a wall (outside the container it closes).
            p.y += above;
        }
        let mut free = true;
        let reach = r + rmax;
        grid.for_each_in(p.x - reach, p.x + reach, p.y - reach, p.y + reach, |k| {
            let d = if radii.is_some() { r + radius_of(k as usize) } else { 1.0 };
            free &= (placed[k as usize] - p).norm_squared() > d * d;
        });
        if free && !bodies.is_empty() {
            free = bodies.overlap(p, r, 0.0).is_none();
        }
        if free {
            grid.insert(placed.len() as u32, &p);
            placed.push(p);
        }
    }
    if radii.is_none() {
        return Ok(placed);
    }
    let mut positions = vec![Point::new(0.0, 0.0); n];
    for (k, p) in placed.into_iter().enumerate() {
        positions[order[k]] = p;
    }
    Ok(positions)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interrupt::{NeverInterrupt, POLL_WORK};
    use std::sync::atomic::{AtomicU64, Ordering};

    #[test]
    fn a_huge_n_is_refused_before_anything_is_allocated() {
        // Issue 11, F3: 300 million disks aborted the process on allocation.
        let err =
            random_initial(300_000_000, 10.0, &FixedBodies::none(), 0.35, None, &mut Rng::new(0), &NeverInterrupt)
                .unwrap_err();
        assert!(matches!(&err, Error::InvalidParameter(m) if m.contains("300000000")), "{err}");
        assert!(random_initial(2, 1e12, &FixedBodies::none(), 0.35, None, &mut Rng::new(0), &NeverInterrupt).is_err());
    }

    #[test]
    fn no_disk_is_placed_over_an_obstacle() {
        let bodies = FixedBodies::of_obstacles(vec![crate::Obstacle::new(5.0, 4.0, 2.0)]);
        let placed = random_initial(150, 10.0, &bodies, 0.35, None, &mut Rng::new(3), &NeverInterrupt).unwrap();
        assert_eq!(placed.len(), 150);
        assert!(placed.iter().all(|&p| bodies.overlap(p, 0.5, 0.0).is_none()));
        // Without bodies: the placement of `random_initial`.
        let none = random_initial(150, 10.0, &FixedBodies::none(), 0.35, None, &mut Rng::new(3), &NeverInterrupt);
        assert_eq!(
            none.unwrap(),
            random_initial(150, 10.0, &FixedBodies::none(), 0.35, None, &mut Rng::new(3), &NeverInterrupt).unwrap()
        );
    }

    #[test]
    fn polls_the_interrupt_while_placing() {
        // Issue 11, F8: the placement ignored Ctrl-C. Interrupted after a few polls, and
        // the same placement as without an interrupt otherwise.
        let polls = AtomicU64::new(0);
        let after_three = || polls.fetch_add(1, Ordering::Relaxed) >= 3;
        let err = random_initial(200_000, 10.0, &FixedBodies::none(), 0.5, None, &mut Rng::new(1), &after_three);
        assert_eq!(err, Err(Error::Interrupted));
        assert_eq!(polls.load(Ordering::Relaxed), 4);
        let never = || false;
        let a = random_initial(3 * POLL_WORK as usize, 20.0, &FixedBodies::none(), 0.3, None, &mut Rng::new(2), &never)
            .unwrap();
        assert_eq!(
            a,
            random_initial(
                3 * POLL_WORK as usize,
                20.0,
                &FixedBodies::none(),
                0.3,
                None,
                &mut Rng::new(2),
                &NeverInterrupt
            )
            .unwrap()
        );
    }
}
