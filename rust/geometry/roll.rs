//! Roll-to-contact: a disk rolling without slipping over its one support, a disk or a
//! fixed obstacle.
//!
//! The centre of the rolling disk moves on the circle of radius `r` about the support's
//! centre, `r` the contact distance: 1 (one diameter) on a disk, `0.5 + R` on an
//! obstacle of radius `R`. A step turns the centre by an angle ([`Roll::max_angle`]; the
//! kernel makes it from δ and the support's radius, `Rules::roll_angle_on`). The circle
//! is recomputed from the support at every step: a disk never rolls on a circle of the
//! wrong radius, however its position was rounded.
//!
//! On a disk (`r = 1`) every formula is the one of the paper's box, bit for bit: the
//! general ones differ from it only by products and quotients with `r = 1.0`, which are
//! exact, and the one that would not be (the contact angle with a neighbour) keeps its
//! own expression for `r = 1`.

use super::Hit;
use crate::contact::{Primitive, Roll};
use crate::math::Point;
use crate::support::Support;
use std::f64::consts::PI;

/// The first contact of a roll step with a disk among `candidates` (index, centre and
/// radius of each, touched at `roll.own + radius`), a contact primitive among `parts`
/// (index and primitive: an obstacle's circle, a wall's face or end;
/// [`crate::contact::Primitive::roll`]), the base (where the rolling centre comes down to
/// `roll.own`: a large disk rolling on a small one on the base) or the box's wall the
/// disk rolls towards (the box is `width` wide). `candidates` must not contain the
/// rolling disk or its pivot, nor `parts` the pivot's own primitives (the circle rolled
/// on; about a wall's end, that end and the wall's face, whose parallel is the roll's
/// stop, `Deposition::roll_on`); a superset of the bodies within reach is fine.
///
/// For a body `k` the arc of the rolling circle inside its contact circle is
/// `|θ - φ| < α` with `φ` the direction of `k` from the pivot (see
/// [`Roll::contact_half_angle`]). A disk that already touches `k` (or overlaps it by
/// round-off) hits it at angle 0 only if the step goes deeper into that arc; a disk
/// rolling *away* from a neighbour it touches is not stopped by it.
#[inline(always)]
pub fn roll_to_contact<'o>(
    roll: &Roll,
    width: f64,
    parts: impl IntoIterator<Item = (u32, &'o Primitive)>,
    candidates: impl IntoIterator<Item = (u32, Point, f64)>,
) -> Option<Hit> {
    let mut best = None;
    let own = roll.own;
    // The wall ahead: the rolling centre reaches it where cos θ = c (in units of the
    // circle's radius).
    let (wall, c) = if roll.dir < 0.0 {
        (Support::RightWall, (width - own - roll.pivot.x) / roll.radius)
    } else {
        (Support::LeftWall, (own - roll.pivot.x) / roll.radius)
    };
    // `cos θ0` lies in [−1, 1]: when the wall is farther than the circle reaches
    // (`c > 1` ahead on the right, `c < −1` on the left) the disk is not already there and
    // the wall is out of reach (`|c| >= 1`), which is decided without computing it.
    let out_of_reach = if roll.dir < 0.0 { c > 1.0 } else { c < -1.0 };
    if !out_of_reach {
        let cos0 = roll.theta0.cos();
        let already_there = if roll.dir < 0.0 { cos0 >= c } else { cos0 <= c };
        let wall_travel = if already_there {
            Some(0.0)
        } else if c.abs() < 1.0 {
            Some(((c.acos() - roll.theta0) * roll.dir).max(0.0))
        } else {
            None // beyond the reach of this circle
        };
        if let Some(travel) = wall_travel.filter(|&t| t <= roll.max_angle) {
            best = Hit::earliest(best, Hit::new(travel, wall));
        }
    }
    // The base, below the pivot's centre by less than the rolling disk's radius (a disk
    // larger than its pivot, which stands on the base or low on an obstacle): the
    // rolling centre comes down to `own` where sin θ = s. Never among equal disks (every
    // pivot's centre is at least 0.5 up).
    if own > roll.pivot.y {
        let s = (own - roll.pivot.y) / roll.radius;
        let already_there = roll.theta0.sin() <= s;
        let travel = if already_there {
            0.0
        } else if roll.dir < 0.0 {
            (roll.theta0 - s.asin()).max(0.0)
        } else {
            ((PI - s.asin()) - roll.theta0).max(0.0)
        };
        if travel <= roll.max_angle {
            best = Hit::earliest(best, Hit::new(travel, Support::Base));
        }
    }
    for (k, part) in parts {
        if let Some(travel) = part.roll(roll) {
            best = Hit::earliest(best, Hit { travel, obstacle: part.owner, part: k });
        }
    }
    let rel_norm = roll.rel.norm();
    // The contact circles of two disks touch where their centres are `rk = own + r_k`
    // apart (1 among equal disks): they meet the rolling circle for `|r − rk| < dist <
    // r + rk` (`0 < dist < 2` on a disk of the same size).
    for (k, q, r_k) in candidates {
        let rk = own + r_k;
        let d = q - roll.pivot;
        let dist = d.norm();
        if dist >= roll.radius + rk || dist <= (roll.radius - rk).abs() {
            continue;
        }
        // A disk clearly behind the rolling one (its direction from the pivot less than
        // 90° from the rolling centre's, and more than 1e-9 rad behind it in the
        // direction of the roll) is never hit: its `centre` in `travel_into` is negative
        // (its round-off, about 1e-15, is far below the margin), which gives no contact
        // in either branch. Deciding it from the cross product spares two of the three
        // `acos` and `atan2` of half the candidates; the result is the same bit for bit.
        let cross = roll.rel.x * d.y - roll.rel.y * d.x;
        let dot = roll.rel.x * d.x + roll.rel.y * d.y;
        if dot > 0.0 && roll.dir * cross < -1e-9 * rel_norm * dist {
            continue;
        }
        if let Some(travel) = roll.travel_into(d, roll.contact_half_angle(dist, rk)) {
            best = Hit::earliest(best, Hit::new(travel, Support::Disk(k)));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector;
    use std::iter::empty;

    /// Equal disks (radius 0.5) as the candidates of the one radius-taking form.
    fn equal(candidates: impl IntoIterator<Item = (u32, Point)>) -> impl Iterator<Item = (u32, Point, f64)> {
        candidates.into_iter().map(|(k, q)| (k, q, 0.5))
    }
    use crate::rng::Rng;

    /// `roll_to_contact` as it was before issue 13 (every candidate through `acos` and
    /// `atan2`, `fmod` always, `cos θ0` always): the shortcuts must give the same hits,
    /// bit for bit.
    fn roll_to_contact_unfiltered(roll: &Roll, width: f64, candidates: &[(u32, Point)]) -> Option<Hit> {
        fn wrap_fmod(a: f64) -> f64 {
            let mut a = a % (2.0 * PI);
            if a <= -PI {
                a += 2.0 * PI;
            } else if a > PI {
                a -= 2.0 * PI;
            }
            a
        }
        let mut best = None;
        let (wall, c) = if roll.dir < 0.0 {
            (Support::RightWall, width - 0.5 - roll.pivot.x)
        } else {
            (Support::LeftWall, 0.5 - roll.pivot.x)
        };
        let cos0 = roll.theta0.cos();
        let already_there = if roll.dir < 0.0 { cos0 >= c } else { cos0 <= c };
        let wall_travel = if already_there {
            Some(0.0)
        } else if c.abs() < 1.0 {
            Some(((c.acos() - roll.theta0) * roll.dir).max(0.0))
        } else {
            None
        };
        if let Some(travel) = wall_travel.filter(|&t| t <= roll.max_angle) {
            best = Hit::earliest(best, Hit::new(travel, wall));
        }
        for &(k, q) in candidates {
            let d = q - roll.pivot;
            let dist = d.norm();
            if dist >= 2.0 || dist == 0.0 {
                continue;
            }
            let alpha = (0.5 * dist).acos();
            let centre = wrap_fmod(roll.dir * (d.y.atan2(d.x) - roll.theta0));
            let travel = if centre.abs() < alpha {
                if centre > 0.0 {
                    0.0
                } else {
                    continue;
                }
            } else {
                centre - alpha
            };
            if travel >= 0.0 && travel <= roll.max_angle {
                best = Hit::earliest(best, Hit::new(travel, Support::Disk(k)));
            }
        }
        best
    }

    #[test]
    fn the_shortcuts_give_the_same_hits_bit_for_bit() {
        // Random scenes of the kinds a roll meets: neighbours touching the rolling disk
        // (to round-off) all around it, neighbours at random, walls near and far, steps
        // from 1e-4 to beyond a quarter turn; the candidates a move hands over are those
        // within `Roll::reach` (as `Deposition::roll` filters them).
        let mut rng = Rng::new(13);
        let mut hits = 0;
        for case in 0..200_000 {
            let width = 2.0 + 6.0 * rng.uniform();
            let pivot = Point::new(0.5 + (width - 1.0) * rng.uniform(), 0.5 + 3.0 * rng.uniform());
            let a = 0.02 + (PI - 0.04) * rng.uniform();
            let r = 1.0 + (rng.uniform() - 0.5) * 2e-12;
            let p = pivot + Vector::new(a.cos(), a.sin()) * r;
            let dir = if p.x > pivot.x { -1.0 } else { 1.0 };
            let delta = [1e-4, 0.0062, 0.02, 0.1, 0.5, 2.0][case % 6];
            let roll = Roll::new(pivot, 1.0, p, dir, delta, 0.5);
            let mut candidates = Vec::new();
            let touching = rng.below(4) as u32;
            for k in 0..8u32 {
                let q = if k < touching {
                    let b = 2.0 * PI * rng.uniform();
                    p + Vector::new(b.cos(), b.sin()) * (1.0 + (rng.uniform() - 0.5) * 2e-12)
                } else {
                    pivot + Vector::new(4.0 * rng.uniform() - 2.0, 4.0 * rng.uniform() - 2.0)
                };
                candidates.push((k, q));
            }
            let old = roll_to_contact_unfiltered(&roll, width, &candidates);
            let near = roll.reach(p, 1.0);
            let kept = candidates.iter().copied().filter(|&(_, q)| (q - p).norm_squared() < near * near);
            let new = roll_to_contact(&roll, width, empty(), equal(kept));
            assert_eq!(old.map(|h| (h.travel.to_bits(), h.obstacle)), new.map(|h| (h.travel.to_bits(), h.obstacle)));
            hits += usize::from(old.is_some());
        }
        // Both outcomes are well represented.
        assert!(hits > 20_000 && hits < 180_000, "{hits} hits of 200000");
    }

    fn roll_from(pivot: Point, p: Point, delta: f64) -> Roll {
        let dir = if p.x > pivot.x { -1.0 } else { 1.0 };
        Roll::new(pivot, 1.0, p, dir, delta, 0.5)
    }

    #[test]
    fn rolls_on_an_obstacle_circle_into_a_disk_or_an_obstacle() {
        let pivot = Point::new(5.0, 3.0);
        let r = 2.5;
        let p = pivot + Vector::new(0.5, (r * r - 0.25f64).sqrt());
        let roll = Roll::new(pivot, r, p, -1.0, 3.0, 0.5);
        assert!(roll.reaches_horizontal());
        assert_eq!(roll.horizontal_position(), Point::new(7.5, 3.0));
        assert!(roll_to_contact(&roll, 20.0, empty(), equal([])).is_none());
        let k = Point::new(8.0, 3.5);
        let hit = roll_to_contact(&roll, 20.0, empty(), equal([(1, k)])).unwrap();
        assert_eq!(hit.obstacle, Support::Disk(1));
        let at = roll.position(hit.travel);
        assert!(((at - pivot).norm() - r).abs() < 1e-14 && ((at - k).norm() - 1.0).abs() < 1e-12);
        let o = crate::FixedBodies::of_obstacles(vec![crate::Obstacle::new(8.5, 2.0, 1.0)]);
        let hit = roll_to_contact(&roll, 20.0, o.parts_near(0.0, 20.0, 0.0, 20.0, 0.5), equal([])).unwrap();
        assert_eq!(hit.obstacle, Support::Obstacle(0));
        let at = roll.position(hit.travel);
        assert!(((at - o.obstacle(0).center).norm() - 1.5).abs() < 1e-12);
        // The wall ahead, on the larger circle.
        let hit = roll_to_contact(&roll, 7.5, empty(), equal([])).unwrap();
        assert_eq!(hit.obstacle, Support::RightWall);
        assert!((roll.position(hit.travel).x - 7.0).abs() < 1e-14);
    }

    #[test]
    fn free_roll_stops_at_horizontal() {
        let pivot = Point::new(5.0, 0.5);
        let r = roll_from(pivot, pivot + Vector::new(0.6, 0.8), 10.0);
        assert!(r.reaches_horizontal());
        assert!(roll_to_contact(&r, 20.0, empty(), equal([])).is_none());
        assert_eq!(r.horizontal_position(), Point::new(6.0, 0.5));
    }

    #[test]
    fn hits_a_neighbour_at_exact_distance() {
        let pivot = Point::new(5.0, 0.5);
        let k = Point::new(6.2, 0.5);
        let r = roll_from(pivot, pivot + Vector::new(0.1, 0.995_f64.sqrt()), 3.0);
        let hit = roll_to_contact(&r, 20.0, empty(), equal([(1, k)])).unwrap();
        assert_eq!(hit.obstacle, Support::Disk(1));
        let at = r.position(hit.travel);
        assert!(((at - k).norm() - 1.0).abs() < 1e-14);
        assert!((at.x - 5.6).abs() < 1e-14 && (at.y - 1.3).abs() < 1e-14);
    }

    #[test]
    fn touching_and_moving_away_is_not_a_hit() {
        let pivot = Point::new(5.0, 0.5);
        // On top of the pivot slightly right, touching a disk on its upper left.
        let p = pivot + Vector::new(0.2, (1.0f64 - 0.04).sqrt());
        let k = p + Vector::new(-0.8, 0.6);
        let r = roll_from(pivot, p, 0.1);
        assert!(roll_to_contact(&r, 20.0, empty(), equal([(1, k)])).is_none());
    }

    #[test]
    fn touching_and_moving_in_is_a_hit_at_zero() {
        let pivot = Point::new(5.0, 0.5);
        let p = pivot + Vector::new(0.2, (1.0f64 - 0.04).sqrt());
        let k = p + Vector::new(0.8, -0.6 + 1e-16);
        let r = roll_from(pivot, p, 0.1);
        let hit = roll_to_contact(&r, 20.0, empty(), equal([(1, k)])).unwrap();
        assert_eq!(hit.travel, 0.0);
    }

    #[test]
    fn wall_contact_found_even_at_round_off_distance() {
        let width = 3.0;
        let pivot = Point::new(1.6, 0.5);
        // Already at the right wall to within 1e-17: hit at zero, never past it.
        let theta = (width - 0.5 - pivot.x).acos();
        let p = pivot + Vector::new(theta.cos() + 1e-17, theta.sin());
        let r = roll_from(pivot, p, 0.1);
        let hit = roll_to_contact(&r, width, empty(), equal([])).unwrap();
        assert_eq!(hit.obstacle, Support::RightWall);
        assert!(hit.travel < 1e-15);
    }

    #[test]
    fn wall_ahead() {
        let width = 3.0;
        let pivot = Point::new(1.7, 0.5);
        let p = pivot + Vector::new(0.3, (1.0f64 - 0.09).sqrt());
        let r = roll_from(pivot, p, 2.0);
        let hit = roll_to_contact(&r, width, empty(), equal([])).unwrap();
        assert_eq!(hit.obstacle, Support::RightWall);
        let at = r.position(hit.travel);
        assert!((at.x - 2.5).abs() < 1e-14);
    }
}
