//! The face primitive: a segment's interior, touched by a disk of radius `r` where its
//! centre is `r` from the segment's line with the foot of the contact on the segment
//! (its ends are [`super::Circle`]s of radius 0 of their own).

use super::{Roll, wrap};
use crate::math::{Point, Vector};
use crate::wall::Wall;

impl Wall {
    /// How far a disk of radius `r` at `p` moves along the unit vector `d` before its
    /// centre comes onto the face's parallel at `r` on its side, with the foot on the
    /// segment (0 if it already is closer and moves in); `None` if it moves parallel to
    /// the face or away from it, or passes beside it.
    #[inline]
    pub fn face_travel(&self, p: Point, d: Vector, r: f64) -> Option<f64> {
        let s0 = self.signed(p);
        let side = if s0 >= 0.0 { 1.0 } else { -1.0 };
        let rate = side * (self.normal.x * d.x + self.normal.y * d.y);
        if rate >= 0.0 {
            return None; // parallel or moving away from the face on its side
        }
        let gap = side * s0 - r;
        let t = if gap <= 0.0 { 0.0 } else { gap / -rate };
        let u = self.along_of(Point::new(p.x + t * d.x, p.y + t * d.y));
        (u >= 0.0 && u <= self.length).then_some(t)
    }

    /// The angle of a roll step to the face on the rolling disk's side: `σ s(θ) = σ
    /// s(pivot) + R cos(θ − ψ)` (`R` the rolling circle's radius, `ψ` the direction of
    /// `σ n`) is below the disk's radius `ρ` where `cos(θ − ψ) < c`, the arc of
    /// half-width `acos(−c)` about the direction `−σ n`; taken only where the foot of the
    /// contact lies on the segment.
    #[inline]
    pub fn face_roll(&self, roll: &Roll) -> Option<f64> {
        let p = roll.pivot + roll.rel;
        let side = if self.signed(p) >= 0.0 { 1.0 } else { -1.0 };
        let c = (roll.own - side * self.signed(roll.pivot)) / roll.radius;
        if c <= -1.0 {
            return None;
        }
        let alpha = (-c).clamp(-1.0, 1.0).acos();
        let towards = Vector::new(-side * self.normal.x, -side * self.normal.y);
        let band = roll.travel_into(towards, alpha).filter(|&travel| {
            let at = if travel == 0.0 { p } else { roll.position(travel) };
            let u = self.along_of(at);
            u >= 0.0 && u <= self.length
        });
        if roll.pivot != self.a && roll.pivot != self.b {
            return band;
        }
        // About one of the face's own ends (a vertex it shares with the body rolled on: a
        // polygon's, the apex of two walls): the rolling circle only touches the face's
        // parallel, where the centre comes onto the face's normal through that end, and
        // enters the face's capsule there; the band's arc above sees that point as a
        // tangent and misses it (the disk would roll on into the face).
        let normal = Vector::new(side * self.normal.x, side * self.normal.y);
        let onto = wrap(roll.dir * (normal.y.atan2(normal.x) - roll.theta0));
        let onto = (onto > 0.0 && onto <= roll.max_angle).then_some(onto);
        match (band, onto) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// How far a disk at `p` falls straight down before its centre comes within `reach`
    /// of the segment (0 if it already is; infinite if the face alone never brings it
    /// there): its face from above, the parallel at `reach` on the upper side with the
    /// foot on the segment (the ends are circles of their own).
    #[inline]
    pub fn face_guard_travel(&self, p: Point, reach: f64) -> f64 {
        if self.distance(p) <= reach {
            return 0.0;
        }
        let s = self.signed(p);
        if self.inclined() && s > 0.0 {
            let t = (s - reach) / self.normal.y;
            let foot = self.along_of(Point::new(p.x, p.y - t));
            if foot >= 0.0 && foot <= self.length {
                return t.max(0.0);
            }
        }
        f64::INFINITY
    }

    /// True when the straight path from `p` to `q` crosses the segment: the boxes
    /// overlap (so that a collinear segment elsewhere on the line is no crossing), and
    /// each segment's ends are not strictly on one side of the other.
    #[inline]
    pub fn crossed_by(&self, p: Point, q: Point) -> bool {
        let orient = |a: Point, b: Point, c: Point| (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        let (x0, x1, y0, y1) = (p.x.min(q.x), p.x.max(q.x), p.y.min(q.y), p.y.max(q.y));
        self.a.x.max(self.b.x) >= x0
            && self.a.x.min(self.b.x) <= x1
            && self.a.y.max(self.b.y) >= y0
            && self.a.y.min(self.b.y) <= y1
            && orient(self.a, self.b, p) * orient(self.a, self.b, q) <= 0.0
            && orient(p, q, self.a) * orient(p, q, self.b) <= 0.0
    }
}
