//! The circle primitive: an obstacle of radius `R`, or a point (`R = 0`, a wall's end).

use super::Roll;
use crate::math::Point;

/// A fixed circle of radius `radius` (0 for a point) centred at `center`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Its centre.
    pub center: Point,
    /// Its radius, in diameters of the mobile disks (0 for a point).
    pub radius: f64,
}

impl Circle {
    /// The distance between its centre and the centre of a disk of radius `r` touching
    /// it: `r + R` (`r` about a point).
    #[inline]
    pub fn contact_distance(&self, r: f64) -> f64 {
        r + self.radius
    }

    /// The first contact of a straight fall of the disk of radius `r` at `p`: the disk
    /// counts when its centre is strictly above the circle's and less than the contact
    /// distance away horizontally (the formula of a fall onto a disk). A point (a wall's
    /// end) is a circle like any other: before walls were made of primitives it took the
    /// general ray (`straight_to_circle`), which rounds differently (the one change of
    /// bits of issue 31, `CHANGELOG.md`).
    #[inline]
    pub fn fall(&self, p: Point, r: f64) -> Option<f64> {
        let d = self.contact_distance(r);
        let dx = p.x - self.center.x;
        let above = p.y - self.center.y;
        if dx.abs() >= d || above <= 0.0 {
            return None;
        }
        Some((above - (d * d - dx * dx).sqrt()).max(0.0))
    }

    /// The height of the centre after a fall of `travel` onto the circle: on its
    /// contact circle, exactly above the circle's centre by `sqrt(d² − dx²)`.
    #[inline]
    pub fn landing_after_fall(&self, p: Point, r: f64) -> f64 {
        let (d, dx) = (self.contact_distance(r), p.x - self.center.x);
        self.center.y + (d * d - dx * dx).sqrt()
    }

    /// The first contact of a straight rise: the mirror image of [`Circle::fall`].
    #[inline]
    pub fn lift(&self, p: Point, r: f64) -> Option<f64> {
        let d = self.contact_distance(r);
        let dx = p.x - self.center.x;
        let below = self.center.y - p.y;
        if dx.abs() >= d || below <= 0.0 {
            return None;
        }
        Some((below - (d * d - dx * dx).sqrt()).max(0.0))
    }

    /// The height of the centre after a rise of `travel` into the circle.
    #[inline]
    pub fn landing_after_lift(&self, p: Point, r: f64) -> f64 {
        let (d, dx) = (self.contact_distance(r), p.x - self.center.x);
        self.center.y - (d * d - dx * dx).sqrt()
    }

    /// The angle of a roll step to the circle: the rolling centre's circle enters the
    /// contact circle (radius `roll.own + R`) over an arc about the circle's direction
    /// from the pivot ([`Roll::travel_into`]); never for circles out of its reach.
    #[inline]
    pub fn roll(&self, roll: &Roll) -> Option<f64> {
        let d = self.center - roll.pivot;
        let dist = d.norm();
        let rk = self.contact_distance(roll.own);
        if dist >= roll.radius + rk || dist <= (roll.radius - rk).abs() {
            return None;
        }
        roll.travel_into(d, roll.contact_half_angle(dist, rk))
    }
}
