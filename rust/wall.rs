//! A fixed wall segment at any angle: a straight segment from `a` to `b` that the disks
//! touch at centre distance 1/2, a disk of radius `r` at `r` (`docs/reference/model.md`,
//! "Inclined walls").
//!
//! The set of centres that touch it is a capsule: the band of half-width 1/2 about the
//! segment and the two half-disks of radius 1/2 about its ends (`r` for a disk of radius
//! `r`: the radius taken by [`Wall::face_travel`] and [`Wall::on_face`], which at
//! `r = 0.5` do the operations of equal disks). A disk touches the segment's interior (its
//! *face*, the primitive of `crate::contact::face`) or one of its ends, a point (a circle
//! of radius 0 among the contact primitives). Every formula here is evaluated the same way by the
//! reference kernel (`granjam.reference.walls`), so both take the same decisions bit for
//! bit: the unit vectors are made once, from the endpoints, by the same operations.

use crate::error::{Error, Result};
use crate::limits::MAX_WIDTH;
use crate::math::{Point, Vector};

/// A fixed wall segment from `a` to `b`, with its unit vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// One end.
    pub a: Point,
    /// The other end.
    pub b: Point,
    /// Its length `|b − a|`.
    pub length: f64,
    /// The unit vector from `a` to `b`.
    pub along: Vector,
    /// The unit normal on its upper side (`normal.y > 0`; `(1, 0)` for a vertical wall).
    pub normal: Vector,
}

impl Wall {
    /// The segment from `(ax, ay)` to `(bx, by)`.
    pub fn new(ax: f64, ay: f64, bx: f64, by: f64) -> Wall {
        let (dx, dy) = (bx - ax, by - ay);
        let length = (dx * dx + dy * dy).sqrt();
        let along = Vector::new(dx / length, dy / length);
        // The normal with a positive y: the left-hand normal of a segment drawn left to
        // right, the right-hand one of a segment drawn right to left.
        let normal = if along.x > 0.0 {
            Vector::new(-along.y, along.x)
        } else if along.x < 0.0 {
            Vector::new(along.y, -along.x)
        } else {
            Vector::new(1.0, 0.0)
        };
        Wall { a: Point::new(ax, ay), b: Point::new(bx, by), length, along, normal }
    }

    /// The signed distance of `p` from the wall's line, positive on the upper side.
    #[inline]
    pub fn signed(&self, p: Point) -> f64 {
        self.normal.x * (p.x - self.a.x) + self.normal.y * (p.y - self.a.y)
    }

    /// The position of `p`'s projection along the wall, from `a` (0 at `a`, `length` at `b`).
    #[inline]
    pub fn along_of(&self, p: Point) -> f64 {
        self.along.x * (p.x - self.a.x) + self.along.y * (p.y - self.a.y)
    }

    /// The point of the segment nearest to `p`: where a disk centred at `p` touches it.
    #[inline]
    pub fn nearest(&self, p: Point) -> Point {
        let u = self.along_of(p);
        if u <= 0.0 {
            self.a
        } else if u >= self.length {
            self.b
        } else {
            Point::new(self.a.x + u * self.along.x, self.a.y + u * self.along.y)
        }
    }

    /// The distance from `p` to the segment.
    #[inline]
    pub fn distance(&self, p: Point) -> f64 {
        let q = self.nearest(p);
        let (dx, dy) = (p.x - q.x, p.y - q.y);
        (dx * dx + dy * dy).sqrt()
    }

    /// The centre of a disk of radius `r` on the upper face's parallel at distance `r`,
    /// at position `u` along it.
    #[inline]
    pub fn on_face(&self, u: f64, r: f64) -> Point {
        Point::new(self.a.x + u * self.along.x + r * self.normal.x, self.a.y + u * self.along.y + r * self.normal.y)
    }

    /// The downhill unit vector along the wall (`along` or its opposite; the wall is
    /// never horizontal).
    #[inline]
    pub fn downhill(&self) -> Vector {
        if self.along.y < 0.0 { self.along } else { -self.along }
    }

    /// The two ends.
    #[inline]
    pub fn ends(&self) -> [Point; 2] {
        [self.a, self.b]
    }

    /// True when the wall is not vertical: only then can its face hold a disk.
    #[inline]
    pub fn inclined(&self) -> bool {
        self.normal.y > 0.0
    }

    /// Checks the wall against a box `width` wide: finite ends, a length of at least
    /// 1e-6, not horizontal (the base is the one horizontal support), inside the box (it
    /// may touch the walls and the base), ends on the base (`y = 0`), on a wall of the
    /// box or at `y >= 0.5` (a disk rolling over an end lower than that would roll below
    /// the base level, as on an obstacle smaller than a disk), below [`MAX_WIDTH`].
    pub fn check(&self, width: f64) -> Result<()> {
        let (a, b) = (self.a, self.b);
        let bad = |why: String| {
            Err(Error::InvalidParameter(format!("wall from ({}, {}) to ({}, {}): {why}", a.x, a.y, b.x, b.y)))
        };
        if ![a.x, a.y, b.x, b.y].iter().all(|v| v.is_finite()) {
            return bad("its ends must be finite".into());
        }
        if self.length.is_nan() || self.length < 1e-6 {
            return bad("its ends must be at least 1e-6 apart".into());
        }
        if a.y == b.y {
            return bad("a horizontal wall is not supported (the base is the one horizontal support)".into());
        }
        for p in [a, b] {
            if p.x < 0.0 || p.x > width || p.y < 0.0 {
                return bad(format!("it must lie inside the box between the walls at 0 and {width}, above the base"));
            }
            // An end on a wall of the box is out of every disk's reach (no centre comes
            // within 1/2 of it there), so it may stand at any height.
            if p.y > 0.0 && p.y < 0.5 && p.x != 0.0 && p.x != width {
                return bad("its ends must be on the base (y = 0), on a wall of the box, or at y >= 0.5 (a disk rolling over a lower end would go below the base level)".into());
            }
            if p.y > MAX_WIDTH {
                return bad(format!("its ends must be below y = {MAX_WIDTH} (docs/reference/limits.md)"));
            }
        }
        Ok(())
    }

    /// Checks the wall's ends against the largest disk's radius `rmax` of a packing (the
    /// scene's check, [`Wall::check`], is made for disks of diameter 1): an end off the
    /// base and off the box's walls must stand at `y >= rmax`. A disk of radius `r` rolls
    /// over an end on the circle of radius `r` about it, down to the horizontal through
    /// it: below `y = r` that is below the base level, where no rule stops a roll (the
    /// reason of [`Wall::check`], read with the disk's own radius). Nothing to check for
    /// `rmax <= 0.5`, which the scene's check covers.
    pub fn check_reach(&self, width: f64, rmax: f64) -> Result<()> {
        for p in [self.a, self.b] {
            if p.y > 0.0 && p.y < rmax && p.x != 0.0 && p.x != width {
                return Err(Error::InvalidParameter(format!(
                    "wall from ({}, {}) to ({}, {}): its end at y = {} is below the largest disk's radius {rmax}; among these disks an end must be on the base (y = 0), on a wall of the box, or at y >= {rmax} (a disk rolling over a lower end would go below the base level; docs/reference/model.md, \"Inclined walls\")",
                    self.a.x, self.a.y, self.b.x, self.b.y, p.y
                )));
            }
        }
        Ok(())
    }

    /// True when the segments `self` and `other` cross or overlap (share more than an
    /// end): a shared end (a corner) is allowed.
    pub fn crosses(&self, other: &Wall) -> bool {
        let orient = |p: Point, q: Point, r: Point| (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
        let (d1, d2) = (orient(other.a, other.b, self.a), orient(other.a, other.b, self.b));
        let (d3, d4) = (orient(self.a, self.b, other.a), orient(self.a, self.b, other.b));
        if d1 * d2 < 0.0 && d3 * d4 < 0.0 {
            return true; // a proper crossing
        }
        // Collinear and overlapping over more than a point.
        if d1 == 0.0 && d2 == 0.0 {
            let (lo, hi) = (self.along_of(other.a), self.along_of(other.b));
            let (lo, hi) = (lo.min(hi), lo.max(hi));
            return hi.min(self.length) - lo.max(0.0) > 0.0;
        }
        // One end on the other segment's interior (a T): the end's neighbourhood on both
        // sides is cut, which is a crossing for the container.
        let inside = |w: &Wall, p: Point| {
            let u = w.along_of(p);
            w.signed(p).abs() <= 1e-12 && u > 1e-12 && u < w.length - 1e-12
        };
        inside(other, self.a) || inside(other, self.b) || inside(self, other.a) || inside(self, other.b)
    }
}

/// How far a disk at `p` moves along the unit vector `d` before its centre is `r` from
/// `q`, if it does: the first root of `|p + t d − q| = r`. One already within `r` (by
/// round-off) is met at 0 if it moves towards `q`, never if it moves away; one it would
/// only graze (the path tangent to the circle) is not met.
#[inline]
pub fn straight_to_circle(p: Point, d: Vector, q: Point, r: f64) -> Option<f64> {
    let (wx, wy) = (q.x - p.x, q.y - p.y);
    let b = wx * d.x + wy * d.y;
    let c = wx * wx + wy * wy - r * r;
    if c <= 0.0 {
        return (b > 0.0).then_some(0.0);
    }
    if b <= 0.0 {
        return None;
    }
    let disc = b * b - c;
    if disc <= 0.0 {
        return None;
    }
    Some((b - disc.sqrt()).max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wall_knows_its_sides_and_its_nearest_point() {
        let w = Wall::new(0.0, 4.0, 4.0, 0.0);
        assert!(w.normal.y > 0.0 && w.normal.x > 0.0);
        assert!((w.signed(Point::new(4.0, 4.0)) - 8.0f64.sqrt()).abs() < 1e-15);
        assert_eq!(w.nearest(Point::new(-3.0, 9.0)), w.a);
        assert_eq!(w.downhill(), w.along);
        let q = w.nearest(Point::new(3.0, 3.0));
        assert!((q.x - 2.0).abs() < 1e-15 && (q.y - 2.0).abs() < 1e-15);
    }

    /// The first contact of a straight fall with the wall's capsule of radius `r`: the
    /// earliest of its primitives' (its face and its two ends).
    fn fall_onto(w: &Wall, p: Point, r: f64) -> Option<f64> {
        let bodies = crate::FixedBodies::of(Vec::new(), vec![*w]);
        bodies.parts().iter().filter_map(|part| part.fall(p, r)).reduce(f64::min)
    }

    #[test]
    fn a_fall_meets_the_face_or_an_end() {
        let w = Wall::new(0.0, 4.0, 4.0, 0.0);
        // Over the face: it stops 1/2 from the line.
        let t = fall_onto(&w, Point::new(2.0, 9.0), 0.5).unwrap();
        let at = Point::new(2.0, 9.0 - t);
        assert!((w.signed(at) - 0.5).abs() < 1e-14);
        // Beside the upper end: it meets the end as a point.
        let t = fall_onto(&w, Point::new(-0.0, 9.0), 0.5).unwrap();
        assert!((9.0 - t - 4.5).abs() < 1e-14);
        // Below the wall it falls away from it.
        assert!(fall_onto(&w, Point::new(1.0, 1.0), 0.5).is_none());
    }

    #[test]
    fn a_disk_of_radius_r_meets_the_capsule_of_radius_r() {
        let w = Wall::new(0.0, 4.0, 4.0, 0.0);
        for r in [0.25, 0.5, 0.7, 1.5] {
            let t = fall_onto(&w, Point::new(2.0, 9.0), r).unwrap();
            assert!((w.signed(Point::new(2.0, 9.0 - t)) - r).abs() < 1e-14, "{r}");
            // Beside the upper end it meets the end at distance r, straight above it.
            let t = fall_onto(&w, Point::new(0.0, 9.0), r).unwrap();
            assert!((9.0 - t - (4.0 + r)).abs() < 1e-14, "{r}");
            let c = w.on_face(1.0, r);
            assert!((w.signed(c) - r).abs() < 1e-15 && (w.along_of(c) - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn an_end_below_the_largest_radius_is_refused() {
        let w = Wall::new(0.0, 4.0, 4.0, 0.6);
        w.check(10.0).unwrap();
        w.check_reach(10.0, 0.6).unwrap();
        let message = w.check_reach(10.0, 0.7).unwrap_err().to_string();
        assert!(message.contains("below the largest disk's radius 0.7"), "{message}");
        // On the base or on a wall of the box, an end is out of reach at any radius.
        Wall::new(0.0, 0.2, 4.0, 0.0).check_reach(10.0, 3.0).unwrap();
    }

    #[test]
    fn crossings_and_corners() {
        let a = Wall::new(0.0, 4.0, 4.0, 0.0);
        assert!(a.crosses(&Wall::new(0.0, 0.0, 4.0, 4.0)));
        assert!(!a.crosses(&Wall::new(4.0, 0.0, 8.0, 4.0)));
        assert!(a.crosses(&Wall::new(2.0, 2.0, 4.0, 6.0)));
        assert!(!a.crosses(&Wall::new(5.0, 0.0, 9.0, 4.0)));
        assert!(a.crosses(&Wall::new(1.0, 3.0, 3.0, 1.0)));
    }

    #[test]
    fn walls_are_checked_against_the_box() {
        Wall::new(0.0, 4.0, 4.0, 0.0).check(10.0).unwrap();
        for (w, why) in [
            (Wall::new(0.0, 4.0, 4.0, 4.0), "horizontal"),
            (Wall::new(-1.0, 4.0, 4.0, 0.0), "inside the box"),
            (Wall::new(0.0, 4.0, 11.0, 0.0), "inside the box"),
            (Wall::new(0.0, 4.0, 4.0, 0.2), "y >= 0.5"),
            (Wall::new(0.0, 4.0, 0.0, 4.0), "apart"),
            (Wall::new(0.0, f64::NAN, 4.0, 0.0), "finite"),
        ] {
            let message = w.check(10.0).unwrap_err().to_string();
            assert!(message.contains(why), "{message}");
        }
    }
}
