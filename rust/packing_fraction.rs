//! The packing fraction: the exact area of the disk parts inside a window, over the
//! window's area (not a count of centres).

use crate::math::Point;

/// Radius of every disk.
const R: f64 = 0.5;

/// `∫ sqrt(R² - u²) du` from 0 to `u`.
fn half_chord_integral(u: f64) -> f64 {
    let u = u.clamp(-R, R);
    0.5 * (u * (R * R - u * u).max(0.0).sqrt() + R * R * (u / R).asin())
}

/// Area of the disk of radius 0.5 centred at `c` inside the rectangle
/// `[x0, x1] x [y0, y1]`, exactly (piecewise closed form of the chord integral).
pub fn disk_area_in_rect(c: Point, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let (a, b) = (x0.max(c.x - R), x1.min(c.x + R));
    if a >= b || y0 >= c.y + R || y1 <= c.y - R || y0 >= y1 {
        return 0.0;
    }
    // Breakpoints where a window edge meets the circle.
    let mut xs = vec![a, b];
    for y in [y0, y1] {
        let dy = y - c.y;
        if dy.abs() < R {
            let h = (R * R - dy * dy).sqrt();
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
        let (l, r) = (w[0], w[1]);
        if r <= l {
            continue;
        }
        let mid = 0.5 * (l + r) - c.x;
        let h = (R * R - mid * mid).max(0.0).sqrt();
        let chord = half_chord_integral(r - c.x) - half_chord_integral(l - c.x);
        // Upper boundary: the window's top or the circle's upper arc.
        let top = if y1 < c.y + h { y1 * (r - l) } else { c.y * (r - l) + chord };
        let bottom = if y0 > c.y - h { y0 * (r - l) } else { c.y * (r - l) - chord };
        let top_mid = (y1).min(c.y + h);
        let bottom_mid = (y0).max(c.y - h);
        if top_mid > bottom_mid {
            area += top - bottom;
        }
    }
    area.max(0.0)
}

/// Total disk area inside `[x0, x1] x [y0, y1]` divided by the window's area.
pub fn packing_fraction(positions: &[Point], x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    if x1 <= x0 || y1 <= y0 {
        return f64::NAN;
    }
    let area: f64 = positions.iter().map(|&p| disk_area_in_rect(p, x0, x1, y0, y1)).sum();
    area / ((x1 - x0) * (y1 - y0))
}

/// Height of the free surface: the lowest of the highest centres in `floor(width)`
/// equal columns across the box (so a bulk window never reaches into a dip of the
/// surface). `None` for an empty packing or when a column is empty.
pub fn free_surface(positions: &[Point], width: f64) -> Option<f64> {
    let ncols = (width.floor() as usize).max(1);
    // Fewer disks than columns leave a column empty: no surface, and no allocation of
    // one entry per column of a box much wider than its disks.
    if positions.len() < ncols {
        return None;
    }
    let mut tops = vec![f64::NEG_INFINITY; ncols];
    for p in positions {
        let c = ((p.x / width * ncols as f64) as usize).min(ncols - 1);
        tops[c] = tops[c].max(p.y);
    }
    let lowest = tops.iter().copied().fold(f64::INFINITY, f64::min);
    lowest.is_finite().then_some(lowest)
}

/// The bulk window `(x0, x1, y0, y1)`: `margin` diameters in from each wall, up from
/// the base and down from the [`free_surface`]; `None` if it would have no area.
pub fn bulk_window(positions: &[Point], width: f64, margin: f64) -> Option<(f64, f64, f64, f64)> {
    let top = free_surface(positions, width)?;
    let (x0, x1, y0, y1) = (margin, width - margin, margin, top - margin);
    (x1 > x0 && y1 > y0).then_some((x0, x1, y0, y1))
}

/// The packing fraction in the [`bulk_window`] (NaN if there is none).
pub fn bulk_packing_fraction(positions: &[Point], width: f64, margin: f64) -> f64 {
    match bulk_window(positions, width, margin) {
        Some((x0, x1, y0, y1)) => packing_fraction(positions, x0, x1, y0, y1),
        None => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn whole_half_quarter_and_none() {
        let c = Point::new(0.0, 0.0);
        let full = PI / 4.0;
        assert!((disk_area_in_rect(c, -1.0, 1.0, -1.0, 1.0) - full).abs() < 1e-15);
        assert!((disk_area_in_rect(c, 0.0, 1.0, -1.0, 1.0) - full / 2.0).abs() < 1e-15);
        assert!((disk_area_in_rect(c, 0.0, 1.0, 0.0, 1.0) - full / 4.0).abs() < 1e-15);
        assert!((disk_area_in_rect(c, -1.0, 1.0, -1.0, 0.0) - full / 2.0).abs() < 1e-15);
        assert_eq!(disk_area_in_rect(c, 0.6, 1.0, -1.0, 1.0), 0.0);
    }

    #[test]
    fn circular_segment_and_band() {
        let c = Point::new(0.0, 0.0);
        // Segment above y = 0.25: R² acos(d/R) - d sqrt(R² - d²).
        let d: f64 = 0.25;
        let segment = R * R * (d / R).acos() - d * (R * R - d * d).sqrt();
        assert!((disk_area_in_rect(c, -1.0, 1.0, 0.25, 2.0) - segment).abs() < 1e-15);
        // A narrow band through the middle, checked against a fine Riemann sum.
        let (x0, x1, y0, y1): (f64, f64, f64, f64) = (-0.3, 0.45, -0.1, 0.35);
        let n = 4000;
        let mut sum = 0.0;
        for i in 0..n {
            let x = x0 + (i as f64 + 0.5) * (x1 - x0) / n as f64;
            let h = (R * R - x * x).max(0.0).sqrt();
            sum += (y1.min(h) - y0.max(-h)).max(0.0) * (x1 - x0) / n as f64;
        }
        assert!((disk_area_in_rect(c, x0, x1, y0, y1) - sum).abs() < 1e-7);
    }

    #[test]
    fn square_lattice_fraction() {
        // Disks on a unit square lattice fill π/4 of any window aligned with the cells.
        let mut pts = vec![];
        for i in 0..10 {
            for j in 0..10 {
                pts.push(Point::new(0.5 + i as f64, 0.5 + j as f64));
            }
        }
        let phi = packing_fraction(&pts, 2.0, 7.0, 3.0, 6.0);
        assert!((phi - PI / 4.0).abs() < 1e-14);
        let phi = packing_fraction(&pts, 2.3, 7.1, 3.2, 6.9);
        assert!((phi - PI / 4.0).abs() < 0.03);
    }
}
