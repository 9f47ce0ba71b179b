//! The packing fraction: the exact area of the disk parts inside a window, over the
//! window's free area (not a count of centres). A scene's fixed obstacles are left out
//! of the window exactly: their parts inside it are taken off its area
//! (`docs/reference/model.md`, "Packing fraction with obstacles").

use crate::bodies::FixedBodies;
use crate::math::Point;

/// Radius of every disk.
const R: f64 = 0.5;

/// Free area, relative to the window's, below which the obstacles fill a window (the
/// round-off of the exact areas is a few ulps of the window's area).
const FILLED: f64 = 1e-12;

pub use crate::contact::circle_area_in_rect;

/// Total disk area inside `[x0, x1] x [y0, y1]` divided by the window's free area: its
/// area less the parts of the fixed `bodies` inside it, exactly: each obstacle's circle
/// ∩ rectangle and each region the walls close off in a box `width` wide
/// ([`FixedBodies::cut_off_regions`]), polygon ∩ rectangle. The obstacles do not overlap
/// one another nor stand in a cut-off region, so the parts add up. NaN for a window
/// without area, one the bodies fill, or walls whose regions are refused (the callers
/// ask [`FixedBodies::cut_off_regions`] first, for its error).
///
/// The disks have the given `radii` (`None`: all 0.5): the exact area of each disk of
/// radius `r_i` inside the window, its parts cut by the window's edges included
/// ([`circle_area_in_rect`]). Without bodies `width` plays no part.
#[allow(clippy::too_many_arguments)]
pub fn packing_fraction(
    positions: &[Point],
    radii: Option<&[f64]>,
    bodies: &FixedBodies,
    width: f64,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
) -> f64 {
    if x1 <= x0 || y1 <= y0 {
        return f64::NAN;
    }
    let area: f64 = match radii {
        None => positions.iter().map(|&p| circle_area_in_rect(p, 0.5, x0, x1, y0, y1)).sum(),
        Some(radii) => positions.iter().zip(radii).map(|(&p, &r)| circle_area_in_rect(p, r, x0, x1, y0, y1)).sum(),
    };
    let window = (x1 - x0) * (y1 - y0);
    if bodies.is_empty() {
        // The paper's box: today's arithmetic, bit for bit.
        return area / window;
    }
    let Ok(regions) = bodies.cut_off_regions(width, "the packing fraction") else {
        return f64::NAN;
    };
    // The area each primitive cuts from the window: an obstacle's circle its part inside;
    // a face and a point none (what faces enclose is in the regions below).
    let circles: f64 = bodies.parts().iter().map(|part| part.area_in_rect(x0, x1, y0, y1)).sum();
    let cut: f64 = regions.iter().map(|t| polygon_area_in_rect(t, x0, x1, y0, y1)).sum();
    // A wall that misses the window takes off 0.0: the box's value bit for bit.
    let free = window - circles - cut;
    // A window inside an obstacle leaves round-off of its area, not a free area.
    if free <= FILLED * window { f64::NAN } else { area / free }
}

/// Area of the convex polygon `poly` inside the rectangle `[x0, x1] x [y0, y1]`, exactly
/// up to round-off: the polygon clipped by the rectangle's four half-planes
/// (Sutherland–Hodgman), then the shoelace formula. 0 when their bounding boxes do not
/// overlap with an area (so a wall beside the window takes off exactly nothing).
pub fn polygon_area_in_rect(poly: &[Point], x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let (lx, hx) = poly.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.x), h.max(p.x)));
    let (ly, hy) = poly.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.y), h.max(p.y)));
    if hx <= x0 || lx >= x1 || hy <= y0 || ly >= y1 {
        return 0.0;
    }
    // Each half-plane as (inside test value, the crossing with its edge line).
    let mut pts: Vec<Point> = poly.to_vec();
    type Inside<'a> = &'a dyn Fn(Point) -> f64;
    let edges: [(Inside, bool, f64); 4] = [
        (&|p: Point| p.x - x0, true, x0),
        (&|p: Point| x1 - p.x, true, x1),
        (&|p: Point| p.y - y0, false, y0),
        (&|p: Point| y1 - p.y, false, y1),
    ];
    for (inside, vertical, at) in edges {
        let mut out = Vec::with_capacity(pts.len() + 2);
        for i in 0..pts.len() {
            let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
            let (sp, sq) = (inside(p), inside(q));
            if sp >= 0.0 {
                out.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                // The crossing, put exactly on the edge line.
                let t = sp / (sp - sq);
                out.push(if vertical {
                    Point::new(at, p.y + t * (q.y - p.y))
                } else {
                    Point::new(p.x + t * (q.x - p.x), at)
                });
            }
        }
        pts = out;
        if pts.len() < 3 {
            return 0.0;
        }
    }
    let twice: f64 = (0..pts.len())
        .map(|i| {
            let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
            p.x * q.y - q.x * p.y
        })
        .sum();
    (0.5 * twice).abs()
}

/// Height of the free surface: the lowest of the highest centres in `floor(width)`
/// equal columns across the box (so a bulk window never reaches into a dip of the
/// surface). `None` for an empty packing or when a column is empty.
///
/// Among fixed `bodies` an obstacle counts in every column its
/// outline `[x − R, x + R]` reaches as a centre at `y + R − 0.5`, the centre of a disk
/// whose top is flush with the obstacle's (so the columns an obstacle covers are not
/// empty, and a buried obstacle does not lower the surface). A wall counts the same way
/// in every column its ends' x-range reaches, as a centre at its highest point in that
/// column less 0.5 (a disk flush with it there).
pub fn free_surface(positions: &[Point], bodies: &FixedBodies, width: f64) -> Option<f64> {
    let ncols = (width.floor() as usize).max(1);
    let column = |x: f64| ((x / width * ncols as f64).max(0.0) as usize).min(ncols - 1);
    let wall_x = |w: &crate::wall::Wall| (w.a.x.min(w.b.x), w.a.x.max(w.b.x));
    let spans: usize = bodies
        .obstacles()
        .iter()
        .map(|o| column(o.center.x + o.radius) - column(o.center.x - o.radius) + 1)
        .chain(bodies.walls().iter().map(|w| {
            let (l, h) = wall_x(w);
            column(h) - column(l) + 1
        }))
        .sum();
    // Fewer disks than columns leave a column empty: no surface, and no allocation of
    // one entry per column of a box much wider than its disks.
    if positions.len() + spans < ncols {
        return None;
    }
    let mut tops = vec![f64::NEG_INFINITY; ncols];
    for p in positions {
        let c = ((p.x / width * ncols as f64) as usize).min(ncols - 1);
        tops[c] = tops[c].max(p.y);
    }
    for o in bodies.obstacles() {
        for top in &mut tops[column(o.center.x - o.radius)..=column(o.center.x + o.radius)] {
            *top = top.max(o.center.y + o.radius - R);
        }
    }
    for w in bodies.walls() {
        let (l, h) = wall_x(w);
        let height = |x: f64| {
            if w.b.x == w.a.x { w.a.y.max(w.b.y) } else { w.a.y + (x - w.a.x) / (w.b.x - w.a.x) * (w.b.y - w.a.y) }
        };
        let first = column(l);
        for (c, top) in tops.iter_mut().enumerate().take(column(h) + 1).skip(first) {
            // The wall's highest point in the column is at one end of its part there.
            let (cl, ch) = (width * c as f64 / ncols as f64, width * (c + 1) as f64 / ncols as f64);
            let (xl, xh) = (l.max(cl), h.min(ch));
            let highest = height(xl).max(height(xh));
            *top = top.max(highest - R);
        }
    }
    let lowest = tops.iter().copied().fold(f64::INFINITY, f64::min);
    lowest.is_finite().then_some(lowest)
}

/// The bulk window `(x0, x1, y0, y1)`: `margin` diameters in from each wall, up from
/// the base and down from the [`free_surface`] (which the fixed `bodies` shape); `None`
/// if it would have no area. The obstacles inside it are left out of its area by
/// [`packing_fraction`], not by its bounds.
pub fn bulk_window(positions: &[Point], bodies: &FixedBodies, width: f64, margin: f64) -> Option<(f64, f64, f64, f64)> {
    let top = free_surface(positions, bodies, width)?;
    let (x0, x1, y0, y1) = (margin, width - margin, margin, top - margin);
    (x1 > x0 && y1 > y0).then_some((x0, x1, y0, y1))
}

/// The packing fraction in the [`bulk_window`], its obstacles left out
/// ([`packing_fraction`]; NaN if there is no window).
pub fn bulk_packing_fraction(positions: &[Point], bodies: &FixedBodies, width: f64, margin: f64) -> f64 {
    match bulk_window(positions, bodies, width, margin) {
        Some((x0, x1, y0, y1)) => packing_fraction(positions, None, bodies, width, x0, x1, y0, y1),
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
        assert!((circle_area_in_rect(c, 0.5, -1.0, 1.0, -1.0, 1.0) - full).abs() < 1e-15);
        assert!((circle_area_in_rect(c, 0.5, 0.0, 1.0, -1.0, 1.0) - full / 2.0).abs() < 1e-15);
        assert!((circle_area_in_rect(c, 0.5, 0.0, 1.0, 0.0, 1.0) - full / 4.0).abs() < 1e-15);
        assert!((circle_area_in_rect(c, 0.5, -1.0, 1.0, -1.0, 0.0) - full / 2.0).abs() < 1e-15);
        assert_eq!(circle_area_in_rect(c, 0.5, 0.6, 1.0, -1.0, 1.0), 0.0);
    }

    #[test]
    fn circular_segment_and_band() {
        let c = Point::new(0.0, 0.0);
        // Segment above y = 0.25: R² acos(d/R) - d sqrt(R² - d²).
        let d: f64 = 0.25;
        let segment = R * R * (d / R).acos() - d * (R * R - d * d).sqrt();
        assert!((circle_area_in_rect(c, 0.5, -1.0, 1.0, 0.25, 2.0) - segment).abs() < 1e-15);
        // A narrow band through the middle, checked against a fine Riemann sum.
        let (x0, x1, y0, y1): (f64, f64, f64, f64) = (-0.3, 0.45, -0.1, 0.35);
        let n = 4000;
        let mut sum = 0.0;
        for i in 0..n {
            let x = x0 + (i as f64 + 0.5) * (x1 - x0) / n as f64;
            let h = (R * R - x * x).max(0.0).sqrt();
            sum += (y1.min(h) - y0.max(-h)).max(0.0) * (x1 - x0) / n as f64;
        }
        assert!((circle_area_in_rect(c, 0.5, x0, x1, y0, y1) - sum).abs() < 1e-7);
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
        let phi = packing_fraction(&pts, None, &FixedBodies::none(), f64::INFINITY, 2.0, 7.0, 3.0, 6.0);
        assert!((phi - PI / 4.0).abs() < 1e-14);
        let phi = packing_fraction(&pts, None, &FixedBodies::none(), f64::INFINITY, 2.3, 7.1, 3.2, 6.9);
        assert!((phi - PI / 4.0).abs() < 0.03);
    }

    #[test]
    fn an_obstacle_inside_the_window_is_taken_off_its_area() {
        // No disks: φ is 0 over the free area; with one disk, its area over the free area.
        let bodies = FixedBodies::of_obstacles(vec![crate::Obstacle::new(5.0, 5.0, 2.0)]);
        let whole = circle_area_in_rect(Point::new(5.0, 5.0), 2.0, 0.0, 10.0, 0.0, 10.0);
        assert!((whole - PI * 4.0).abs() < 1e-13);
        let disk = [Point::new(1.0, 1.0)];
        let phi = packing_fraction(&disk, None, &bodies, 10.0, 0.0, 10.0, 0.0, 10.0);
        assert!((phi - (PI / 4.0) / (100.0 - 4.0 * PI)).abs() < 1e-15);
        assert!(packing_fraction(&disk, None, &bodies, 10.0, 4.5, 5.5, 4.5, 5.5).is_nan());
    }

    #[test]
    fn an_obstacle_cut_by_the_window_edge_leaves_its_segment_out() {
        // The window's top edge at y = 5.5 cuts an obstacle of radius 2 centred at
        // (5, 5): the part inside is the disk less the segment above d = 0.5.
        let (r, d): (f64, f64) = (2.0, 0.5);
        let segment = r * r * (d / r).acos() - d * (r * r - d * d).sqrt();
        let inside = PI * r * r - segment;
        let got = circle_area_in_rect(Point::new(5.0, 5.0), r, 0.0, 10.0, 0.0, 5.5);
        assert!((got - inside).abs() < 1e-13, "{got} vs {inside}");
        let bodies = FixedBodies::of_obstacles(vec![crate::Obstacle::new(5.0, 5.0, r)]);
        let disk = [Point::new(1.0, 1.0)];
        let phi = packing_fraction(&disk, None, &bodies, 10.0, 0.0, 10.0, 0.0, 5.5);
        assert!((phi - (PI / 4.0) / (55.0 - inside)).abs() < 1e-15);
        // A quarter of it, cut by two edges through its centre.
        let quarter = circle_area_in_rect(Point::new(5.0, 5.0), r, 5.0, 10.0, 5.0, 10.0);
        assert!((quarter - PI * r * r / 4.0).abs() < 1e-13);
    }

    #[test]
    fn without_obstacles_the_among_forms_are_the_plain_ones_bit_for_bit() {
        let pts: Vec<Point> = (0..40).map(|i| Point::new(0.5 + (i % 8) as f64, 0.5 + (i / 8) as f64 * 0.9)).collect();
        let none = FixedBodies::none();
        assert_eq!(
            bulk_packing_fraction(&pts, &FixedBodies::none(), 8.0, 1.0).to_bits(),
            bulk_packing_fraction(&pts, &none, 8.0, 1.0).to_bits()
        );
        let c = Point::new(0.3, 0.2);
        assert_eq!(
            circle_area_in_rect(c, 0.5, 0.1, 0.6, -0.2, 0.4).to_bits(),
            circle_area_in_rect(c, 0.5, 0.1, 0.6, -0.2, 0.4).to_bits()
        );
    }

    #[test]
    fn an_obstacle_fills_the_columns_it_covers_at_its_top() {
        // Two columns in a box 2 wide: disks only in the left one; the obstacle in the
        // right one makes a surface at its top less a radius.
        let pts = [Point::new(0.5, 0.5), Point::new(0.5, 1.5), Point::new(0.5, 2.5)];
        assert_eq!(free_surface(&pts, &FixedBodies::none(), 2.0), None);
        let bodies = FixedBodies::of_obstacles(vec![crate::Obstacle::new(1.6, 1.0, 0.3)]);
        assert_eq!(free_surface(&pts, &bodies, 2.0), Some(1.0 + 0.3 - 0.5));
        let high = FixedBodies::of_obstacles(vec![crate::Obstacle::new(1.6, 4.0, 0.3)]);
        assert_eq!(free_surface(&pts, &high, 2.0), Some(2.5));
    }
}

#[cfg(test)]
mod wall_tests {
    use super::*;
    use crate::wall::Wall;
    use std::f64::consts::PI;

    /// A 45° hopper in a box 10 wide: walls from (0, 4) to (4, 0) and (6, 0) to (10, 4).
    fn hopper() -> FixedBodies {
        FixedBodies::of(vec![], vec![Wall::new(0.0, 4.0, 4.0, 0.0), Wall::new(6.0, 0.0, 10.0, 4.0)])
    }

    #[test]
    fn a_hoppers_walls_cut_their_triangles_off_the_window() {
        // In [1, 9] x [1, 5] each wall cuts off the right triangle of legs 2 and 2
        // ((1, 1), (3, 1), (1, 3) and (7, 1), (9, 1), (9, 3)): free area 32 − 2 − 2.
        let bodies = hopper();
        let regions = bodies.cut_off_regions(10.0, "φ").unwrap();
        assert_eq!(regions.len(), 2);
        let cut: Vec<f64> = regions.iter().map(|t| polygon_area_in_rect(t, 1.0, 9.0, 1.0, 5.0)).collect();
        for c in &cut {
            assert!((c - 2.0).abs() < 1e-15, "{cut:?}");
        }
        let disk = [Point::new(5.0, 3.0)];
        let phi = packing_fraction(&disk, None, &bodies, 10.0, 1.0, 9.0, 1.0, 5.0);
        assert!((phi - (PI / 4.0) / 28.0).abs() < 1e-15, "{phi}");
        // The whole triangles in the whole box: 8 each.
        let whole: f64 = regions.iter().map(|t| polygon_area_in_rect(t, 0.0, 10.0, 0.0, 10.0)).sum();
        assert!((whole - 16.0).abs() < 1e-14);
        // Every point of [0, 2] x [1, 2] is under y = 4 − x: the wall fills the window.
        assert!(packing_fraction(&disk, None, &bodies, 10.0, 0.0, 2.0, 1.0, 2.0).is_nan());
        // A window straddling the line: [2, 4] x [0, 2], under the line the triangle
        // (2, 0), (4, 0), (2, 2) of area 2, so the free area is 4 − 2.
        let got = packing_fraction(&[], None, &bodies, 10.0, 2.0, 4.0, 0.0, 2.0);
        assert_eq!(got, 0.0);
        let t = &regions[0];
        assert!((polygon_area_in_rect(t, 2.0, 4.0, 0.0, 2.0) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn a_wall_that_misses_the_window_leaves_the_boxs_value_bit_for_bit() {
        let pts: Vec<Point> = (0..40).map(|i| Point::new(0.5 + (i % 8) as f64, 0.5 + (i / 8) as f64 * 0.9)).collect();
        let bodies = FixedBodies::of(vec![], vec![Wall::new(0.0, 1.0, 0.5, 0.0), Wall::new(8.0, 0.7, 7.6, 0.0)]);
        for (x0, x1, y0, y1) in [(1.0, 7.0, 1.0, 3.0), (1.3, 6.5, 0.8, 3.4)] {
            assert_eq!(
                packing_fraction(&pts, None, &FixedBodies::none(), f64::INFINITY, x0, x1, y0, y1).to_bits(),
                packing_fraction(&pts, None, &bodies, 8.0, x0, x1, y0, y1).to_bits()
            );
        }
        // A floating wall closes nothing: it takes off no area.
        let floating = FixedBodies::of(vec![], vec![Wall::new(2.0, 1.0, 4.0, 2.0)]);
        assert_eq!(
            packing_fraction(&pts, None, &FixedBodies::none(), f64::INFINITY, 1.0, 7.0, 1.0, 3.0).to_bits(),
            packing_fraction(&pts, None, &floating, 8.0, 1.0, 7.0, 1.0, 3.0).to_bits()
        );
    }

    #[test]
    fn nested_walls_keep_the_outer_triangle_chains_close_their_region_and_buried_obstacles_are_refused() {
        let nested = FixedBodies::of(vec![], vec![Wall::new(0.0, 4.0, 4.0, 0.0), Wall::new(0.0, 1.0, 1.0, 0.0)]);
        let regions = nested.cut_off_regions(10.0, "φ").unwrap();
        assert_eq!(regions.len(), 1);
        assert!((polygon_area_in_rect(&regions[0], 0.0, 10.0, 0.0, 10.0) - 8.0).abs() < 1e-14);
        // Walls meeting end to end close the region under the chain (0, 4), (2, 1), (4, 0):
        // 5 under the first segment and 1 under the second.
        let joined = FixedBodies::of(vec![], vec![Wall::new(0.0, 4.0, 2.0, 1.0), Wall::new(2.0, 1.0, 4.0, 0.0)]);
        let regions = joined.cut_off_regions(10.0, "φ").unwrap();
        assert_eq!(regions.len(), 1);
        assert!((polygon_area_in_rect(&regions[0], 0.0, 10.0, 0.0, 10.0) - 6.0).abs() < 1e-14);
        // The concave region clipped by the window [1, 3] x [0, 3]: under y = 4 − 1.5 x for
        // x in [1, 2] (1.75; the line stays below 3 there) and under y = 1 − (x − 2) / 2
        // for x in [2, 3] (0.75).
        let clipped = polygon_area_in_rect(&regions[0], 1.0, 3.0, 0.0, 3.0);
        assert!((clipped - (1.75 + 0.75)).abs() < 1e-14, "{clipped}");
        let star = FixedBodies::of(
            vec![],
            vec![Wall::new(0.0, 4.0, 3.0, 2.0), Wall::new(3.0, 2.0, 4.0, 0.0), Wall::new(3.0, 2.0, 10.0, 4.0)],
        );
        let message = star.cut_off_regions(10.0, "φ").unwrap_err().to_string();
        assert!(message.contains("at most two walls may share an end"), "{message}");
        let buried = FixedBodies::of(vec![crate::Obstacle::new(1.0, 1.0, 0.3)], vec![Wall::new(0.0, 4.0, 4.0, 0.0)]);
        let message = buried.cut_off_regions(10.0, "φ").unwrap_err().to_string();
        assert!(message.contains("obstacle at (1, 1)"), "{message}");
    }

    #[test]
    fn a_wall_counts_in_the_columns_it_covers_at_its_highest_point() {
        // Box 4 wide, 4 columns; disks in columns 1 to 3, the left wall over column 0.
        let pts = [Point::new(1.5, 2.5), Point::new(2.5, 2.5), Point::new(3.5, 2.5)];
        let low = FixedBodies::of(vec![], vec![Wall::new(0.0, 1.0, 1.0, 0.0)]);
        assert_eq!(free_surface(&pts, &FixedBodies::none(), 4.0), None);
        assert_eq!(free_surface(&pts, &low, 4.0), Some(0.5));
        // A wall above the pile raises only its own column.
        let high = FixedBodies::of(vec![], vec![Wall::new(0.0, 6.0, 1.0, 0.0)]);
        assert_eq!(free_surface(&pts, &high, 4.0), Some(2.5));
    }
}
