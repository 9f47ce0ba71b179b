//! The regions of the box that its walls close off from the container: the parts no
//! disk can reach from above, which the packing fraction leaves out of its window's
//! free area (`docs/reference/model.md`, "Packing fraction among walls").
//!
//! Walls never cross (the scene refuses it); they may meet at their ends. Walls that
//! meet end to end form a chain, a polyline; at most two walls may share an end (three
//! would split a region in ways no rule here decides). A chain closes a region when both
//! of its free ends lie on the box's boundary (the base or a side): the region between
//! the chain and the stretch of boundary below it, the one that does not pass through
//! the open top. The boundary is walked as one line, from the top of the left side down
//! to the corner `(0, 0)`, along the base to `(width, 0)` and up the right side, so the
//! stretch between two points on it is the interval between their positions on that
//! line, with the corners it passes. A chain that closes on itself (a loop) closes its
//! inside. Regions nest or are disjoint (walls never cross); the outermost are kept.
//!
//! A single wall from the base to a side gives the triangle `[foot, side end, corner]`
//! as before chains existed, vertex for vertex, so every hopper's φ keeps its bits.

use crate::math::Point;
use crate::wall::Wall;

/// The regions `walls` close off in a box `width` wide, each a simple polygon (a region
/// whose chain touches the base between its ends may be pinched at that point, as a
/// wedge's two triangles are; its shoelace area is still the sum of its parts). An
/// `Err` with the reason when three or more walls share an end.
pub(crate) fn closed_regions(walls: &[Wall], width: f64) -> Result<Vec<Vec<Point>>, String> {
    let at = |p: Point| -> Vec<usize> { (0..walls.len()).filter(|&k| walls[k].ends().contains(&p)).collect() };
    for w in walls {
        for p in w.ends() {
            let sharing = at(p);
            if sharing.len() > 2 {
                return Err(format!(
                    "walls {sharing:?} meet at one end ({}, {}); at most two walls may share an end",
                    p.x, p.y
                ));
            }
        }
    }
    let other_end = |k: usize, p: Point| {
        let [a, b] = walls[k].ends();
        if a == p { b } else { a }
    };
    let mut used = vec![false; walls.len()];
    // Walk from `start` along wall `k`, end to end, until a free end or back at `start`.
    let walk = |k: usize, start: Point, used: &mut Vec<bool>| -> Vec<Point> {
        let (mut points, mut k, mut p) = (vec![start], k, start);
        loop {
            used[k] = true;
            p = other_end(k, p);
            points.push(p);
            match at(p).into_iter().find(|&j| j != k && !used[j]) {
                Some(j) => k = j,
                None => return points,
            }
        }
    };
    let mut regions: Vec<Vec<Point>> = Vec::new();
    // Open chains first, each from one of its free ends.
    for k in 0..walls.len() {
        for p in walls[k].ends() {
            if used[k] || at(p).len() != 1 {
                continue;
            }
            let mut chain = walk(k, p, &mut used);
            // The end on the base first, so that a single wall from the base to a side
            // gives the triangle [foot, side end, corner] of before.
            let on_base = |q: &Point| q.y == 0.0 && q.x > 0.0 && q.x < width;
            if !on_base(&chain[0]) && on_base(chain.last().expect("a chain has two ends")) {
                chain.reverse();
            }
            if let Some(region) = close_along_boundary(chain, width) {
                regions.push(region);
            }
        }
    }
    // What is left are loops: each closes its inside.
    for k in 0..walls.len() {
        if !used[k] {
            let mut chain = walk(k, walls[k].a, &mut used);
            chain.pop(); // back at its start
            if twice_area(&chain) != 0.0 {
                regions.push(chain);
            }
        }
    }
    let inner: Vec<Point> = regions.iter().map(|r| inner_point(r)).collect();
    let kept = (0..regions.len())
        .filter(|&i| !(0..regions.len()).any(|j| j != i && contains(&regions[j], inner[i])))
        .map(|i| regions[i].clone())
        .collect();
    Ok(kept)
}

/// Where `p` lies on the boundary line (left side top-down, base, right side bottom-up),
/// or `None` when it is not on the boundary.
fn boundary_position(p: Point, width: f64) -> Option<f64> {
    if p.x == 0.0 {
        Some(-p.y)
    } else if p.x == width {
        Some(width + p.y)
    } else if p.y == 0.0 {
        Some(p.x)
    } else {
        None
    }
}

/// The region between an open chain whose ends are on the boundary and the stretch of
/// boundary from its last point back to its first (the corners passed, in order); `None`
/// when an end is not on the boundary (the chain floats: disks reach both its sides) or
/// the region has no area.
fn close_along_boundary(mut chain: Vec<Point>, width: f64) -> Option<Vec<Point>> {
    let first = boundary_position(chain[0], width)?;
    let last = boundary_position(*chain.last().expect("a chain has two ends"), width)?;
    let corners = [(0.0, Point::new(0.0, 0.0)), (width, Point::new(width, 0.0))];
    if last > first {
        chain.extend(corners.iter().rev().filter(|(t, _)| *t < last && *t > first).map(|&(_, c)| c));
    } else {
        chain.extend(corners.iter().filter(|(t, _)| *t > last && *t < first).map(|&(_, c)| c));
    }
    (twice_area(&chain) != 0.0).then_some(chain)
}

/// Twice the signed area of a polygon (shoelace): > 0 counterclockwise.
pub(crate) fn twice_area(poly: &[Point]) -> f64 {
    (0..poly.len())
        .map(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            p.x * q.y - q.x * p.y
        })
        .sum()
}

/// A point strictly inside a region near the middle of its first edge (a wall's: the
/// chain comes first), a millionth of that edge's length in from it.
fn inner_point(poly: &[Point]) -> Point {
    let (p, q) = (poly[0], poly[1]);
    let (dx, dy) = (q.x - p.x, q.y - p.y);
    // Inside is to the left of the edges of a counterclockwise polygon.
    let side = twice_area(poly).signum();
    Point::new(0.5 * (p.x + q.x) - side * 1e-6 * dy, 0.5 * (p.y + q.y) + side * 1e-6 * dx)
}

/// True when `p` is inside the polygon or on its boundary: an even number of its edges'
/// crossings with the horizontal ray to the right of `p` is outside.
pub(crate) fn contains(poly: &[Point], p: Point) -> bool {
    let mut inside = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let cross = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
        let between = |u: f64, v: f64, w: f64| u.min(v) <= w && w <= u.max(v);
        if cross == 0.0 && between(a.x, b.x, p.x) && between(a.y, b.y, p.y) {
            return true; // on this edge
        }
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
            inside = !inside;
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(poly: &[Point]) -> f64 {
        0.5 * twice_area(poly).abs()
    }

    #[test]
    fn a_single_wall_from_base_to_side_gives_the_triangle_of_before() {
        let regions = closed_regions(&[Wall::new(0.0, 4.0, 4.0, 0.0), Wall::new(6.0, 0.0, 10.0, 4.0)], 10.0).unwrap();
        assert_eq!(
            regions,
            vec![
                vec![Point::new(4.0, 0.0), Point::new(0.0, 4.0), Point::new(0.0, 0.0)],
                vec![Point::new(6.0, 0.0), Point::new(10.0, 4.0), Point::new(10.0, 0.0)],
            ]
        );
    }

    #[test]
    fn a_kinked_wall_closes_the_region_under_both_segments() {
        // (0, 4) to (2, 1) to (4, 0): under it 5 + 1.
        let regions = closed_regions(&[Wall::new(0.0, 4.0, 2.0, 1.0), Wall::new(2.0, 1.0, 4.0, 0.0)], 10.0).unwrap();
        assert_eq!(regions.len(), 1);
        assert!((area(&regions[0]) - 6.0).abs() < 1e-14);
    }

    #[test]
    fn a_wedge_closes_its_two_triangles_and_a_shelf_everything_below_it() {
        // A wedge: from (0, 5) down to its apex on the base at (5, 0), up to (10, 5).
        let wedge = closed_regions(&[Wall::new(0.0, 5.0, 5.0, 0.0), Wall::new(5.0, 0.0, 10.0, 5.0)], 10.0).unwrap();
        assert_eq!(wedge.len(), 1);
        assert!((area(&wedge[0]) - 25.0).abs() < 1e-12);
        // A V-shaped floor from side to side, its apex above the base: all below it.
        let floor = closed_regions(&[Wall::new(0.0, 3.0, 5.0, 1.0), Wall::new(5.0, 1.0, 10.0, 3.0)], 10.0).unwrap();
        assert!((area(&floor[0]) - (10.0 * 3.0 - 10.0)).abs() < 1e-12);
        // A roof from the base to the base (a tent): the region under it.
        let tent = closed_regions(&[Wall::new(2.0, 0.0, 4.0, 2.0), Wall::new(4.0, 2.0, 6.0, 0.0)], 10.0).unwrap();
        assert!((area(&tent[0]) - 4.0).abs() < 1e-14);
    }

    #[test]
    fn inner_regions_are_dropped_loops_close_their_inside_and_three_walls_at_an_end_are_refused() {
        // A small triangle under the big one is inside it.
        let nested = [Wall::new(0.0, 4.0, 4.0, 0.0), Wall::new(0.0, 1.0, 1.0, 0.0)];
        let regions = closed_regions(&nested, 10.0).unwrap();
        assert_eq!(regions.len(), 1);
        assert!((area(&regions[0]) - 8.0).abs() < 1e-14);
        // A triangle of walls floating in the box.
        let lp = [Wall::new(3.0, 3.0, 5.0, 3.0), Wall::new(5.0, 3.0, 4.0, 5.0), Wall::new(4.0, 5.0, 3.0, 3.0)];
        let regions = closed_regions(&lp, 10.0).unwrap();
        assert!((area(&regions[0]) - 2.0).abs() < 1e-14);
        // A floating chain closes nothing.
        let floating = [Wall::new(2.0, 1.0, 4.0, 2.0), Wall::new(4.0, 2.0, 6.0, 1.0)];
        assert!(closed_regions(&floating, 10.0).unwrap().is_empty());
        let star = [Wall::new(0.0, 4.0, 3.0, 2.0), Wall::new(3.0, 2.0, 4.0, 0.0), Wall::new(3.0, 2.0, 10.0, 4.0)];
        let message = closed_regions(&star, 10.0).unwrap_err();
        assert!(message.contains("meet at one end (3, 2)"), "{message}");
    }

    #[test]
    fn contains_counts_the_boundary_in() {
        let t = [Point::new(0.0, 0.0), Point::new(4.0, 0.0), Point::new(0.0, 4.0)];
        assert!(contains(&t, Point::new(1.0, 1.0)) && contains(&t, Point::new(2.0, 2.0)));
        assert!(contains(&t, Point::new(2.0, 0.0)) && !contains(&t, Point::new(2.1, 2.0)));
    }
}
