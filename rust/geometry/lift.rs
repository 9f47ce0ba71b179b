//! Lift-to-contact: a disk moving straight up, as the tap's expansion moves it in a
//! scene with fixed bodies (`docs/reference/model.md`, "Tap").

use super::Hit;
use crate::contact::Primitive;
use crate::math::Point;
use crate::support::Support;

/// The first contact of a disk of radius `r` at `p` rising straight up by at most
/// `max_rise`, along the whole path, with a disk among `candidates` (index, centre and
/// radius, met at `r + radius`) or a contact primitive among `parts` (index and
/// primitive, [`Primitive::lift`]): the mirror image of [`super::fall_to_contact`]. A
/// disk counts only when its centre is strictly above `p` and less than the contact
/// distance away horizontally; one already touching (or overlapping by round-off) from
/// below is hit at rise 0. Ties go by [`Hit`]'s rank (obstacles by index, walls by
/// index, then disks by index), so the result does not depend on the order of the
/// candidates.
pub fn lift_to_contact<'o>(
    p: Point,
    r: f64,
    max_rise: f64,
    parts: impl IntoIterator<Item = (u32, &'o Primitive)>,
    candidates: impl IntoIterator<Item = (u32, Point, f64)>,
) -> Option<Hit> {
    let mut best = None;
    for (k, part) in parts {
        if let Some(rise) = part.lift(p, r) {
            if rise <= max_rise {
                best = Hit::earliest(best, Hit { travel: rise, obstacle: part.owner, part: k });
            }
        }
    }
    for (j, q, rj) in candidates {
        let d = r + rj;
        let dx = p.x - q.x;
        let below = q.y - p.y;
        if dx.abs() >= d || below <= 0.0 {
            continue;
        }
        let rise = (below - (d * d - dx * dx).sqrt()).max(0.0);
        if rise <= max_rise {
            best = Hit::earliest(best, Hit::new(rise, Support::Disk(j)));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Equal disks (radius 0.5) as the candidates of the one radius-taking form.
    fn equal(candidates: impl IntoIterator<Item = (u32, Point)>) -> impl Iterator<Item = (u32, Point, f64)> {
        candidates.into_iter().map(|(k, q)| (k, q, 0.5))
    }

    #[test]
    fn rises_into_the_lowest_body_above() {
        let bodies = crate::FixedBodies::of_obstacles(vec![crate::Obstacle::new(5.0, 6.0, 1.5)]);
        let o = &bodies.parts()[0];
        let p = Point::new(5.0, 1.0);
        let hit = lift_to_contact(p, 0.5, 10.0, [(0, o)], equal([(3, Point::new(5.6, 2.0))])).unwrap();
        // The disk above is met first: 0.2 above it, at sqrt(1 - 0.36) = 0.8.
        assert_eq!(hit.obstacle, Support::Disk(3));
        assert!((hit.travel - 0.2).abs() < 1e-15);
        let hit = lift_to_contact(p, 0.5, 10.0, [(0, o)], equal([])).unwrap();
        assert_eq!((hit.obstacle, hit.travel), (Support::Obstacle(0), 3.0));
        assert!(lift_to_contact(p, 0.5, 2.9, [(0, o)], equal([])).is_none());
        // Below it or beside it: never met.
        assert!(lift_to_contact(Point::new(5.0, 7.0), 0.5, 10.0, [(0, o)], equal([])).is_none());
        assert!(lift_to_contact(Point::new(7.0, 1.0), 0.5, 10.0, [(0, o)], equal([])).is_none());
    }
}
