//! Contact primitives: the shapes a disk can touch that never move (the shape of
//! parry's queries: the shapes answer, the moves do not know them).
//!
//! A scene's fixed bodies are one list of [`Primitive`]s ([`crate::FixedBodies::parts`]),
//! each a [`Circle`] (centre and radius; radius 0 for a point) or a face (a segment with
//! its upward normal, [`crate::Wall`]'s geometry), with an *owner*: the support code a
//! move records when it touches it. An obstacle is one circle; a wall is its face and its
//! two ends, points. Every move asks each primitive near it the one question it needs
//! (the first contact of a fall, a lift, a slide along a ray, a roll step; a gap for the
//! overlap and the Monte Carlo test; the fast kernel's guard), in one loop, and keeps the
//! earliest hit by [`crate::geometry::Hit`]'s rank; the rules that depend on the kind of
//! support (a disk whose only support is a face slides on it, one on a circle rolls on it)
//! are stated by the owner, in the kernel's support rules.
//!
//! The box's base and walls are not in the list: they are faces with their own exact
//! formulas (the paper's box, pinned bit for bit by `tests/data/golden_e6c568a.json`), and
//! the base is also the opening's edge.
//!
//! The pure-Python reference kernel mirrors this module (`granjam.reference.contact`),
//! formula for formula, so both kernels take the same decisions bit for bit.

mod circle;
mod face;
mod roll;
mod tolerance;

pub use circle::{Circle, circle_area_in_rect};
pub use roll::Roll;
pub(crate) use roll::wrap;
pub use tolerance::{CONTACT_TOL, LEVEL_TOL, ZERO_MOVE, touching};

use crate::math::{Point, Vector};
use crate::support::Support;
use crate::wall::Wall;

/// The shape of a contact primitive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A circle (an obstacle) or a point (a circle of radius 0: a wall's end).
    Circle(Circle),
    /// A face: a segment's interior on either side, with its upward normal.
    Face(Wall),
}

/// A contact primitive with its owner: the support a move records when a disk touches it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primitive {
    /// Its shape.
    pub shape: Shape,
    /// The body it belongs to: [`Support::Obstacle`] or [`Support::Wall`].
    pub owner: Support,
}

/// Straight down, the direction of a fall.
const DOWN: Vector = Vector::new(0.0, -1.0);
/// Straight up, the direction of the tap's lift.
const UP: Vector = Vector::new(0.0, 1.0);

impl Primitive {
    /// True when a disk of radius `r` whose centre stays in `[x0, x1] x [y0, y1]` may
    /// touch it: its contact region (the circle of radius `r + R`, the segment's box
    /// widened by `r`), widened by [`CONTACT_TOL`], meets the rectangle. A superset of
    /// the primitives within reach: one left out is farther than its contact distance
    /// plus the tolerance from every point of the rectangle, beyond any round-off of the
    /// contact tests, so searches that take every primitive (the reference kernel's)
    /// find the same contacts.
    #[inline]
    pub fn near(&self, x0: f64, x1: f64, y0: f64, y1: f64, r: f64) -> bool {
        match &self.shape {
            Shape::Circle(c) => {
                let reach = c.contact_distance(r) + CONTACT_TOL;
                let q = c.center;
                q.x + reach >= x0 && q.x - reach <= x1 && q.y + reach >= y0 && q.y - reach <= y1
            }
            Shape::Face(w) => {
                let reach = r + CONTACT_TOL;
                let (lx, hx) = (w.a.x.min(w.b.x), w.a.x.max(w.b.x));
                let (ly, hy) = (w.a.y.min(w.b.y), w.a.y.max(w.b.y));
                hx + reach >= x0 && lx - reach <= x1 && hy + reach >= y0 && ly - reach <= y1
            }
        }
    }

    /// How far a disk of radius `r` at `p` falls straight down before it touches this
    /// primitive (0 if it touches or overlaps it from above), if it ever does.
    #[inline]
    pub fn fall(&self, p: Point, r: f64) -> Option<f64> {
        match &self.shape {
            Shape::Circle(c) => c.fall(p, r),
            Shape::Face(w) => w.face_travel(p, DOWN, r),
        }
    }

    /// The height of the centre of a disk of radius `r` at `p` that fell `travel` onto
    /// this primitive: on its contact circle exactly, or `p.y − travel` on a face.
    #[inline]
    pub fn landing_after_fall(&self, p: Point, r: f64, travel: f64) -> f64 {
        match &self.shape {
            Shape::Circle(c) => c.landing_after_fall(p, r),
            Shape::Face(_) => p.y - travel,
        }
    }

    /// How far a disk of radius `r` at `p` rises straight up before it touches this
    /// primitive (0 if it touches or overlaps it from below), if it ever does.
    #[inline]
    pub fn lift(&self, p: Point, r: f64) -> Option<f64> {
        match &self.shape {
            Shape::Circle(c) => c.lift(p, r),
            Shape::Face(w) => w.face_travel(p, UP, r),
        }
    }

    /// The height of the centre of a disk of radius `r` at `p` that rose `travel` into
    /// this primitive.
    #[inline]
    pub fn landing_after_lift(&self, p: Point, r: f64, travel: f64) -> f64 {
        match &self.shape {
            Shape::Circle(c) => c.landing_after_lift(p, r),
            Shape::Face(_) => p.y + travel,
        }
    }

    /// How far a disk of radius `r` at `p` moves along the unit vector `d` before it
    /// touches this primitive (a slide down a face), if it does.
    #[inline]
    pub fn ray(&self, p: Point, d: Vector, r: f64) -> Option<f64> {
        match &self.shape {
            Shape::Circle(c) => crate::wall::straight_to_circle(p, d, c.center, c.contact_distance(r)),
            Shape::Face(w) => w.face_travel(p, d, r),
        }
    }

    /// The angle a roll step turns before the rolling disk (radius `roll.own`) touches
    /// this primitive, if it does within the step.
    #[inline]
    pub fn roll(&self, roll: &Roll) -> Option<f64> {
        match &self.shape {
            Shape::Circle(c) => c.roll(roll),
            Shape::Face(w) => w.face_roll(roll),
        }
    }

    /// The gap between a disk of radius `r` centred at `p` and this primitive, surface to
    /// surface (negative when they overlap). A face's gap is the one to its whole segment,
    /// ends included.
    #[inline]
    pub fn gap(&self, p: Point, r: f64) -> f64 {
        match &self.shape {
            Shape::Circle(c) => (p - c.center).norm() - c.contact_distance(r),
            Shape::Face(w) => w.distance(p) - r,
        }
    }

    /// How far a disk of radius `r` at `p` falls straight down before its centre comes
    /// within `r + guard` of this primitive's contact region (0 if it already is;
    /// infinite if it never does): the fast kernel's guard against the fixed bodies.
    #[inline]
    pub fn guard_travel(&self, p: Point, r: f64, guard: f64) -> f64 {
        match &self.shape {
            Shape::Circle(c) => travel_to_within(p, c.center, c.contact_distance(r) + guard),
            Shape::Face(w) => w.face_guard_travel(p, r + guard),
        }
    }

    /// The area this primitive cuts from the rectangle `[x0, x1] x [y0, y1]`, exactly up
    /// to round-off: a circle's part inside it ([`circle_area_in_rect`]);
    /// 0 for a point and a face (a face has no area; the regions faces close off are
    /// [`crate::FixedBodies::cut_off_regions`]).
    #[inline]
    pub fn area_in_rect(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
        match &self.shape {
            Shape::Circle(c) if c.radius > 0.0 => circle_area_in_rect(c.center, c.radius, x0, x1, y0, y1),
            _ => 0.0,
        }
    }

    /// True when this primitive is a point (a circle of radius 0) at `q`: a wall's end
    /// there, or a polygon's vertex.
    #[inline]
    pub fn is_point_at(&self, q: Point) -> bool {
        matches!(self.shape, Shape::Circle(c) if c.radius == 0.0 && c.center == q)
    }

    /// True when the straight path of a centre from `p` to `q` crosses this primitive (a
    /// face: a Monte Carlo move must not jump through a thin wall; a circle is never
    /// jumped through, its overlap is tested at `q`).
    #[inline]
    pub fn crossed_by(&self, p: Point, q: Point) -> bool {
        match &self.shape {
            Shape::Circle(_) => false,
            Shape::Face(w) => w.crossed_by(p, q),
        }
    }
}

/// How far a disk at `p` falls straight down before its centre comes within `reach` of
/// `q` (0 if it is already; infinite if it never does).
#[inline]
pub(crate) fn travel_to_within(p: Point, q: Point, reach: f64) -> f64 {
    let dx = p.x - q.x;
    if dx.abs() >= reach {
        return f64::INFINITY;
    }
    let above = p.y - q.y;
    let h = (reach * reach - dx * dx).sqrt();
    if above + h <= 0.0 {
        // Already below and out of reach: falling only takes it further away.
        f64::INFINITY
    } else {
        (above - h).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle(x: f64, y: f64, radius: f64) -> Primitive {
        Primitive { shape: Shape::Circle(Circle { center: Point::new(x, y), radius }), owner: Support::Obstacle(0) }
    }

    fn face(ax: f64, ay: f64, bx: f64, by: f64) -> Primitive {
        Primitive { shape: Shape::Face(Wall::new(ax, ay, bx, by)), owner: Support::Wall(0) }
    }

    #[test]
    fn a_fall_onto_a_circle_lands_at_its_contact_distance() {
        let o = circle(3.0, 2.0, 2.0);
        let p = Point::new(4.5, 9.0);
        let t = o.fall(p, 0.5).unwrap();
        let y = o.landing_after_fall(p, 0.5, t);
        // 2.5 from the centre, 1.5 beside it: 2 above it.
        assert!((y - 4.0).abs() < 1e-15 && (p.y - t - y).abs() < 1e-14);
        assert!(o.gap(Point::new(4.5, y), 0.5).abs() < 1e-15);
        // Beside the contact circle, or below the centre: never met.
        assert_eq!(o.fall(Point::new(5.5, 9.0), 0.5), None);
        assert_eq!(o.fall(Point::new(4.0, 1.0), 0.5), None);
        // The lift is the mirror image.
        let q = Point::new(4.5, -3.0);
        let rise = o.lift(q, 0.5).unwrap();
        assert!((o.landing_after_lift(q, 0.5, rise) - 0.0).abs() < 1e-15);
    }

    #[test]
    fn a_fall_onto_a_face_lands_on_its_parallel() {
        // The face from (0, 4) to (4, 0): its parallel at 1/2 above it is x + y = 4 + sqrt(2)/2.
        let f = face(0.0, 4.0, 4.0, 0.0);
        let p = Point::new(1.0, 9.0);
        let t = f.fall(p, 0.5).unwrap();
        let y = f.landing_after_fall(p, 0.5, t);
        assert!((1.0 + y - (4.0 + 0.5 * 2f64.sqrt())).abs() < 1e-14);
        assert!(f.gap(Point::new(1.0, y), 0.5).abs() < 1e-14);
        // Past its end the face is not met (the end is a point of its own).
        assert_eq!(f.fall(Point::new(4.5, 9.0), 0.5), None);
        // A slide along the face never meets it; a ray across it does.
        let down = Vector::new(1.0, -1.0) / 2f64.sqrt();
        assert_eq!(f.ray(Point::new(1.0, y), down, 0.5), None);
        assert!(f.ray(Point::new(1.0, y), Vector::new(0.0, -1.0), 0.5).unwrap() < 1e-15);
    }

    #[test]
    fn a_point_is_a_circle_of_radius_zero() {
        let e = circle(2.0, 3.0, 0.0);
        let p = Point::new(2.3, 8.0);
        let t = e.fall(p, 0.5).unwrap();
        let y = e.landing_after_fall(p, 0.5, t);
        assert!((y - (3.0 + 0.4)).abs() < 1e-14);
        assert!(e.gap(Point::new(2.3, y), 0.5).abs() < 1e-14);
    }

    #[test]
    fn a_roll_on_a_disk_stops_where_it_touches_a_circle_or_a_face() {
        use std::f64::consts::PI;
        let pivot = Point::new(5.0, 0.5);
        let p = pivot + Vector::new((PI / 3.0).cos(), (PI / 3.0).sin());
        let roll = Roll::new(pivot, 1.0, p, -1.0, 2.0, 0.5);
        let o = circle(6.6, 0.6, 0.4);
        let angle = o.roll(&roll).unwrap();
        assert!(o.gap(roll.position(angle), 0.5).abs() < 1e-12);
        let f = face(5.5, 0.5, 7.5, 2.5);
        let angle = f.roll(&roll).unwrap();
        assert!(f.gap(roll.position(angle), 0.5).abs() < 1e-12);
        // Rolling away from them: no contact.
        let back = Roll::new(pivot, 1.0, p, 1.0, 0.5, 0.5);
        assert_eq!(o.roll(&back), None);
        assert_eq!(f.roll(&back), None);
    }

    #[test]
    fn the_guard_travel_is_the_fall_to_within_the_guard() {
        let o = circle(3.0, 2.0, 1.0);
        let p = Point::new(3.0, 9.0);
        // Down to 1.5 + 0.25 above the centre.
        assert!((o.guard_travel(p, 0.5, 0.25) - (7.0 - 1.75)).abs() < 1e-15);
        let f = face(0.0, 1.0, 6.0, 4.0);
        let t = f.guard_travel(Point::new(2.0, 9.0), 0.5, 0.25);
        let q = Point::new(2.0, 9.0 - t);
        assert!((f.gap(q, 0.5) - 0.25).abs() < 1e-14);
        assert_eq!(f.guard_travel(Point::new(7.0, 9.0), 0.5, 0.25), f64::INFINITY);
        assert_eq!(f.guard_travel(Point::new(2.0, 2.3), 0.5, 0.25), 0.0);
    }
}
