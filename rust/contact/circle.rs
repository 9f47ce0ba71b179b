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
    /// from the pivot (`Roll::travel_into`); never for circles out of its reach.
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

/// `∫ sqrt(r² - u²) du` from 0 to `u`.
fn half_chord_integral(r: f64, u: f64) -> f64 {
    let u = u.clamp(-r, r);
    0.5 * (u * (r * r - u * u).max(0.0).sqrt() + r * r * (u / r).asin())
}

/// Area of the disk of radius `r` centred at `c` inside the rectangle
/// `[x0, x1] x [y0, y1]`, exactly. At `r = 0.5` it does the operations of the
/// disks' own formula, bit for bit (the paper's box's φ is unchanged).
pub fn circle_area_in_rect(c: Point, r: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let (a, b) = (x0.max(c.x - r), x1.min(c.x + r));
    if a >= b || y0 >= c.y + r || y1 <= c.y - r || y0 >= y1 {
        return 0.0;
    }
    // Breakpoints where a window edge meets the circle.
    let mut xs = vec![a, b];
    for y in [y0, y1] {
        let dy = y - c.y;
        if dy.abs() < r {
            let h = (r * r - dy * dy).sqrt();
            for x in [c.x - h, c.x + h] {
                if x > a && x < b {
                    xs.push(x);
                }
            }
        }
    }
    xs.sort_by(f64::total_cmp);
    let mut area = 0.0;
    for w in xs.windows(2) {
        let (l, rt) = (w[0], w[1]);
        if rt <= l {
            continue;
        }
        let mid = 0.5 * (l + rt) - c.x;
        let h = (r * r - mid * mid).max(0.0).sqrt();
        let chord = half_chord_integral(r, rt - c.x) - half_chord_integral(r, l - c.x);
        // Upper boundary: the window's top or the circle's upper arc.
        let top = if y1 < c.y + h { y1 * (rt - l) } else { c.y * (rt - l) + chord };
        let bottom = if y0 > c.y - h { y0 * (rt - l) } else { c.y * (rt - l) - chord };
        let top_mid = (y1).min(c.y + h);
        let bottom_mid = (y0).max(c.y - h);
        if top_mid > bottom_mid {
            area += top - bottom;
        }
    }
    area.max(0.0)
}
