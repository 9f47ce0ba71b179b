//! One roll step about a pivot: the motion the primitives' roll query takes
//! ([`super::Primitive::roll`]). The centre of the rolling disk moves on the circle of
//! radius `r` about the support's centre, `r` the contact distance: `r_i + r_j` on a disk
//! (1 among equal disks), `r_i + R` on an obstacle of radius `R`, `r_i` about a point.

use crate::math::{Point, Vector};
use std::f64::consts::PI;

/// One roll step about a pivot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roll {
    /// Centre of the support rolled on.
    pub pivot: Point,
    /// Radius of the circle the rolling centre moves on: 1 about a disk, `0.5 + R`
    /// about an obstacle of radius `R`.
    pub radius: f64,
    /// Polar angle of the rolling centre about the pivot at the start, in `(0, π)`.
    pub theta0: f64,
    /// `-1.0` rolls clockwise (the disk is right of the pivot and moves right and
    /// down); `+1.0` rolls anticlockwise (left and down).
    pub dir: f64,
    /// Largest angle of the step, cut at the horizontal through the pivot (the disk
    /// then loses the pivot and falls; it never rolls underneath it).
    pub max_angle: f64,
    /// The rolling centre relative to the pivot at the start (`p − pivot`), whose polar
    /// angle is `theta0`.
    pub rel: Vector,
    /// The rolling disk's radius (0.5 among equal disks): it touches a disk of radius
    /// `r_k` at `own + r_k`, the box's walls and the base at `own`.
    pub own: f64,
}

impl Roll {
    /// A roll step of angle at most `angle` of the disk of radius `own` at `p` about the
    /// support at `pivot`, at contact distance `radius` from it (`own + r_j` about a disk
    /// of radius `r_j`: 1 among equal disks; `own + R` about an obstacle), in the
    /// direction `dir` (see [`Roll::dir`]). `p` must be above the pivot's centre.
    pub fn new(pivot: Point, radius: f64, p: Point, dir: f64, angle: f64, own: f64) -> Roll {
        let rel = p - pivot;
        let theta0 = rel.y.atan2(rel.x);
        let to_horizontal = if dir < 0.0 { theta0 } else { PI - theta0 };
        Roll { pivot, radius, theta0, dir, max_angle: angle.min(to_horizontal).max(0.0), rel, own }
    }

    /// A distance from `p` (the rolling centre this step was made from) beyond which no
    /// disk can be touched in this step: the centre moves along an arc of at most
    /// `radius × max_angle` on its circle about the pivot, so it stays within that of the
    /// circle's point at `theta0`, which is `| |p − pivot| − radius |` from `p`. The
    /// margin of 1e-6 (times the radius, when above 1) is far above the round-off of
    /// [`crate::geometry::roll_to_contact`]'s angles (at worst about 1e-8 rad, where `acos` is evaluated
    /// near 1). A candidate at this distance or more never gives a hit with travel at
    /// most `max_angle`, so leaving it out changes no result, bit for bit. `contact` is
    /// the largest contact distance with a disk (`own + r_max`; 1 among equal disks).
    pub fn reach(&self, p: Point, contact: f64) -> f64 {
        debug_assert_eq!(p - self.pivot, self.rel);
        let off = (self.rel.norm() - self.radius).abs();
        contact + self.radius * self.max_angle + off + 1e-6 * self.radius.max(1.0)
    }

    /// True when the step ends on the horizontal through the pivot.
    pub fn reaches_horizontal(&self) -> bool {
        let to_horizontal = if self.dir < 0.0 { self.theta0 } else { PI - self.theta0 };
        self.max_angle >= to_horizontal
    }

    /// The centre after rolling by `angle`.
    pub fn position(&self, angle: f64) -> Point {
        let theta = self.theta0 + self.dir * angle;
        self.pivot + Vector::new(self.radius * theta.cos(), self.radius * theta.sin())
    }

    /// The centre on the horizontal through the pivot, exactly.
    pub fn horizontal_position(&self) -> Point {
        Point::new(self.pivot.x - self.dir * self.radius, self.pivot.y)
    }

    /// The angle about the pivot between the rolling centre and a point at the contact
    /// distance `rk` from a body whose centre is `dist` from the pivot: `cos α =
    /// (dist² + r² − rk²) / (2 r dist)` (law of cosines), `dist / 2` for two disks
    /// (`r = rk = 1`), written as before so that the box keeps its bits.
    #[inline]
    pub(crate) fn contact_half_angle(&self, dist: f64, rk: f64) -> f64 {
        let r = self.radius;
        if r == 1.0 && rk == 1.0 {
            (0.5 * dist).acos()
        } else {
            ((dist * dist + r * r - rk * rk) / (2.0 * r * dist)).clamp(-1.0, 1.0).acos()
        }
    }

    /// The travel of this step to a body whose centre is at `d` from the pivot and
    /// `dist = |d|` away, the rolling centre's circle entering its contact circle over
    /// the arc `|θ − φ| < alpha` (`φ` the direction of `d`); `None` if it is not
    /// touched within the step. A disk that already touches the body (or overlaps it by
    /// round-off) hits it at angle 0 only if the step goes deeper into that arc.
    #[inline]
    pub(crate) fn travel_into(&self, d: Vector, alpha: f64) -> Option<f64> {
        let centre = wrap(self.dir * (d.y.atan2(d.x) - self.theta0));
        let travel = if centre.abs() < alpha {
            if centre > 0.0 {
                0.0 // touching or overlapping by round-off, and moving in
            } else {
                return None; // touching and moving away
            }
        } else {
            centre - alpha
        };
        (travel >= 0.0 && travel <= self.max_angle).then_some(travel)
    }
}

/// Wraps an angle into `(-π, π]`.
pub(crate) fn wrap(a: f64) -> f64 {
    // `a % 2π` is `a` itself when `|a| < 2π` (always, for a difference of two `atan2`
    // values, but at exactly ±2π): the `fmod` call is made only when it can change `a`.
    let mut a = if a.abs() < 2.0 * PI { a } else { a % (2.0 * PI) };
    if a <= -PI {
        a += 2.0 * PI;
    } else if a > PI {
        a -= 2.0 * PI;
    }
    a
}
