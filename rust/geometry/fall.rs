//! Fall-to-contact: a disk moving straight down.

use super::Hit;
use crate::contact::Primitive;
use crate::math::Point;
use crate::support::Support;

/// The first contact of a disk of radius `r` at `p` falling straight down by at most
/// `max_travel`, along the whole path (no tunnelling at any step length), against the
/// base (when `base`; `false` over the opening of a discharge whose disks fall through
/// it) and the `candidates` (index, centre and radius of each disk that could be in the
/// way; others are ignored, so a superset is fine), each met at `r + radius`.
///
/// A disk counts only when its centre is strictly below `p` and less than the contact
/// distance away horizontally: a disk level with `p` is grazed, not hit, which keeps
/// a disk that has just rolled off its support to the horizontal from landing on it
/// again. A disk already in contact (or overlapping by round-off) from above is hit
/// at travel 0.
pub fn fall_to_contact(
    p: Point,
    r: f64,
    max_travel: f64,
    base: bool,
    candidates: impl IntoIterator<Item = (u32, Point, f64)>,
) -> Option<Hit> {
    let mut search = FallSearch::new(p, r, max_travel, base);
    for (j, q, rj) in candidates {
        search.consider(j, q, rj);
    }
    search.hit()
}

/// [`fall_to_contact`] one candidate at a time: a move hands each disk to it as its
/// cell search visits the disk, with no buffer in between. The earliest hit does not
/// depend on the order of the candidates ([`Hit::earliest`] breaks ties by rank), so the
/// result is the same, bit for bit.
pub(crate) struct FallSearch {
    p: Point,
    /// The falling disk's radius (0.5 among equal disks).
    r: f64,
    max_travel: f64,
    best: Option<Hit>,
}

impl FallSearch {
    /// A search for the disk of radius `r` at `p` falling by at most `max_travel`, with
    /// the base under it if `base`: it meets the base when its centre is `r` above it.
    #[inline]
    pub(crate) fn new(p: Point, r: f64, max_travel: f64, base: bool) -> FallSearch {
        let mut best = None;
        let to_base = (p.y - r).max(0.0);
        if base && to_base <= max_travel {
            best = Hit::earliest(best, Hit::new(to_base, Support::Base));
        }
        FallSearch { p, r, max_travel, best }
    }

    /// Takes disk `j` at `q` of radius `rj` into account: contact at `d = r + rj` (the
    /// falling disk's radius first), `d * d` for its square: among equal disks `d = 1.0`
    /// and `d * d = 1.0` exactly, the paper's formulas bit for bit.
    #[inline]
    pub(crate) fn consider(&mut self, j: u32, q: Point, rj: f64) {
        let d = self.r + rj;
        let dx = self.p.x - q.x;
        let above = self.p.y - q.y;
        if dx.abs() >= d || above <= 0.0 {
            return;
        }
        let travel = (above - (d * d - dx * dx).sqrt()).max(0.0);
        if travel <= self.max_travel {
            self.best = Hit::earliest(self.best, Hit::new(travel, Support::Disk(j)));
        }
    }

    /// Takes contact primitive `k` into account ([`Primitive::fall`]): a fixed body's
    /// circle, face or end.
    #[inline]
    pub(crate) fn consider_part(&mut self, k: u32, part: &Primitive) {
        if let Some(travel) = part.fall(self.p, self.r) {
            if travel <= self.max_travel {
                self.best = Hit::earliest(self.best, Hit { travel, obstacle: part.owner, part: k });
            }
        }
    }

    /// The first contact among the candidates considered.
    #[inline]
    pub(crate) fn hit(self) -> Option<Hit> {
        self.best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Equal disks (radius 0.5) as the candidates of the one radius-taking form.
    fn equal(candidates: impl IntoIterator<Item = (u32, Point)>) -> impl Iterator<Item = (u32, Point, f64)> {
        candidates.into_iter().map(|(k, q)| (k, q, 0.5))
    }

    #[test]
    fn lands_on_base() {
        let hit = fall_to_contact(Point::new(3.0, 2.0), 0.5, 10.0, true, equal([])).unwrap();
        assert_eq!(hit.obstacle, Support::Base);
        assert_eq!(hit.travel, 1.5);
        assert!(fall_to_contact(Point::new(3.0, 2.0), 0.5, 1.0, true, equal([])).is_none());
    }

    #[test]
    fn lands_on_disk_at_exact_contact_height() {
        let q = Point::new(1.0, 0.5);
        let p = Point::new(1.6, 5.0);
        let hit = fall_to_contact(p, 0.5, 100.0, true, equal([(0, q)])).unwrap();
        assert_eq!(hit.obstacle, Support::Disk(0));
        assert!((p.y - hit.travel - (0.5 + 0.8)).abs() < 1e-15);
    }

    #[test]
    fn no_tunnelling_with_a_huge_step() {
        let hit = fall_to_contact(Point::new(0.0, 50.0), 0.5, 1e6, true, equal([(4, Point::new(0.3, 10.0))])).unwrap();
        assert_eq!(hit.obstacle, Support::Disk(4));
    }

    #[test]
    fn level_neighbour_is_grazed_not_hit() {
        let hit = fall_to_contact(Point::new(2.0, 3.0), 0.5, 0.1, true, equal([(1, Point::new(1.0, 3.0))]));
        assert!(hit.is_none());
    }

    #[test]
    fn round_off_overlap_from_above_is_contact_at_zero() {
        let q = Point::new(0.0, 1.0);
        let p = Point::new(0.6, 1.0 + 0.8 - 1e-16);
        let hit = fall_to_contact(p, 0.5, 0.1, true, equal([(2, q)])).unwrap();
        assert_eq!(hit.travel, 0.0);
        assert_eq!(hit.obstacle, Support::Disk(2));
    }

    #[test]
    fn lands_on_an_obstacle_at_its_contact_distance() {
        let bodies = crate::FixedBodies::of_obstacles(vec![crate::Obstacle::new(3.0, 2.0, 2.0)]);
        let o = &bodies.parts()[0];
        let p = Point::new(4.5, 9.0);
        let mut search = FallSearch::new(p, 0.5, 100.0, true);
        search.consider_part(0, o);
        let hit = search.hit().unwrap();
        assert_eq!(hit.obstacle, Support::Obstacle(0));
        // At contact: 2.5 from the centre, 1.5 beside it, so 2 above it.
        assert!((p.y - hit.travel - 4.0).abs() < 1e-15);
        // Beside it (|dx| >= 2.5) or below its centre: not hit.
        for q in [Point::new(5.5, 9.0), Point::new(5.6, 1.5)] {
            let mut search = FallSearch::new(q, 0.5, 100.0, false);
            search.consider_part(0, o);
            assert!(search.hit().is_none());
        }
    }

    #[test]
    fn exact_tie_goes_to_lower_index() {
        let p = Point::new(0.6, 3.0);
        let hit = fall_to_contact(p, 0.5, 10.0, true, equal([(5, Point::new(0.0, 0.5)), (3, Point::new(1.2, 0.5))]));
        assert_eq!(hit.unwrap().obstacle, Support::Disk(3));
    }
}
