//! A fixed polygonal obstacle or insert: a simple polygon, convex or not, in either
//! orientation, whose faces the disks slide down or rest on (a horizontal face holds a
//! disk alone, as the base does) and whose vertices they roll over
//! (`docs/reference/model.md`, "Polygonal obstacles").
//!
//! As a contact body it is a closed chain of faces, each a wall segment from vertex `j`
//! to vertex `j + 1` with its two ends (points), appended to the scene's walls
//! ([`crate::FixedBodies::walls`]): a disk touches them from outside only, and the
//! kernels' rules of walls meeting end to end apply unchanged, with one more: a
//! horizontal face holds a disk alone ([`crate::FixedBodies::holds_alone`]). Its inside
//! is a loop of walls, which the packing fraction leaves out (`closed_regions`).

use crate::closed_regions::twice_area;
use crate::error::{Error, Result};
use crate::limits::MAX_WIDTH;
use crate::math::Point;
use crate::wall::Wall;

/// The most vertices a polygon may have (every move scans its faces and vertices, as a
/// wall's; `docs/reference/limits.md`, "Fixed bodies").
pub const MAX_POLYGON_VERTICES: usize = 1024;

/// A simple polygon given by its vertices in order (either orientation), with its faces.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// Its vertices, in the order given.
    pub vertices: Vec<Point>,
    /// Face `j` from vertex `j` to vertex `j + 1` (the last back to the first).
    pub faces: Vec<Wall>,
}

impl Polygon {
    /// The polygon of `vertices` (unchecked: [`Polygon::check`]).
    pub fn new(vertices: Vec<Point>) -> Polygon {
        let n = vertices.len();
        let faces: Vec<Wall> = (0..n)
            .map(|j| {
                let (a, b) = (vertices[j], vertices[(j + 1) % n]);
                Wall::new(a.x, a.y, b.x, b.y)
            })
            .collect();
        Polygon { vertices, faces }
    }

    /// Its area.
    pub fn area(&self) -> f64 {
        0.5 * twice_area(&self.vertices).abs()
    }

    /// True when `p` is inside the polygon or on its boundary.
    pub fn contains(&self, p: Point) -> bool {
        crate::closed_regions::contains(&self.vertices, p)
    }

    /// The distance from `p` to the polygon's boundary.
    pub fn distance(&self, p: Point) -> f64 {
        self.faces.iter().map(|w| w.distance(p)).fold(f64::INFINITY, f64::min)
    }

    /// Checks the polygon against a box `width` wide: 3 to [`MAX_POLYGON_VERTICES`]
    /// finite vertices, faces at least 1e-6 long, a simple polygon (no two faces cross or
    /// touch but neighbours at their shared vertex) with an area, inside the box above
    /// the base (it may touch the walls and the base, as a wall may), its vertices on the
    /// base, on a wall of the box or at `y >= 0.5` (a disk rolling over a lower vertex
    /// would go below the base level, [`Wall::check`]), below [`MAX_WIDTH`], and room for
    /// a disk to pass it: a gap of at least one diameter between it and a wall of the
    /// box, on one side at least (else it closes the container off from the base).
    pub fn check(&self, width: f64) -> Result<()> {
        let n = self.vertices.len();
        let bad = |why: String| Err(Error::InvalidParameter(format!("polygon of {n} vertices: {why}")));
        if !(3..=MAX_POLYGON_VERTICES).contains(&n) {
            return bad(format!("a polygon has 3 to {MAX_POLYGON_VERTICES} vertices"));
        }
        if let Some(p) = self.vertices.iter().find(|p| !p.x.is_finite() || !p.y.is_finite()) {
            return bad(format!("its vertices must be finite, got ({}, {})", p.x, p.y));
        }
        for (j, w) in self.faces.iter().enumerate() {
            if w.length.is_nan() || w.length < 1e-6 {
                return bad(format!("vertices {j} and {} must be at least 1e-6 apart", (j + 1) % n));
            }
        }
        for p in &self.vertices {
            if p.x < 0.0 || p.x > width || p.y < 0.0 {
                return bad(format!(
                    "vertex ({}, {}) must lie inside the box between the walls at 0 and {width}, above the base (it may touch them)",
                    p.x, p.y
                ));
            }
            if p.y > 0.0 && p.y < 0.5 && p.x != 0.0 && p.x != width {
                return bad(format!(
                    "vertex ({}, {}) must be on the base (y = 0), on a wall of the box, or at y >= 0.5 (a disk rolling over a lower vertex would go below the base level)",
                    p.x, p.y
                ));
            }
            if p.y > MAX_WIDTH {
                return bad(format!("its vertices must be below y = {MAX_WIDTH} (docs/reference/limits.md)"));
            }
        }
        if let Some((a, b)) = self.self_crossing() {
            return bad(format!(
                "faces {a} and {b} cross or touch: a polygon must be simple (its faces meet only at the vertices they share)"
            ));
        }
        if twice_area(&self.vertices) == 0.0 {
            return bad("it has no area".into());
        }
        let (lo, hi) = self.x_range();
        if lo < 1.0 && hi > width - 1.0 {
            return bad(format!(
                "it spans the box from x = {lo} to {hi}, leaving no room for a disk to pass it (a gap of at least one diameter from a wall of the box on one side)"
            ));
        }
        Ok(())
    }

    /// The least and greatest `x` of its vertices.
    pub fn x_range(&self) -> (f64, f64) {
        self.vertices.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.x), h.max(p.x)))
    }

    /// The first pair of faces that cross or touch other than neighbours at their shared
    /// vertex (neighbours folding back onto each other count as touching).
    fn self_crossing(&self) -> Option<(usize, usize)> {
        let n = self.faces.len();
        for a in 0..n {
            for b in a + 1..n {
                let neighbours = b == a + 1 || (a == 0 && b == n - 1);
                let (fa, fb) = (&self.faces[a], &self.faces[b]);
                if neighbours {
                    // They share one vertex; they must not overlap beyond it.
                    let shared = if b == a + 1 { fa.b } else { fa.a };
                    let (pa, pb) = (if fa.a == shared { fa.b } else { fa.a }, if fb.a == shared { fb.b } else { fb.a });
                    let (u, v) = (pa - shared, pb - shared);
                    let cross = u.x * v.y - u.y * v.x;
                    if cross == 0.0 && u.x * v.x + u.y * v.y > 0.0 {
                        return Some((a, b));
                    }
                } else if segments_meet(fa.a, fa.b, fb.a, fb.b) {
                    return Some((a, b));
                }
            }
        }
        None
    }
}

/// True when the closed segments `ab` and `cd` have a point in common.
fn segments_meet(a: Point, b: Point, c: Point, d: Point) -> bool {
    let orient = |p: Point, q: Point, r: Point| (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
    let on = |p: Point, q: Point, r: Point| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    let (d1, d2, d3, d4) = (orient(c, d, a), orient(c, d, b), orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    (d1 == 0.0 && on(c, d, a)) || (d2 == 0.0 && on(c, d, b)) || (d3 == 0.0 && on(a, b, c)) || (d4 == 0.0 && on(a, b, d))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(v: &[(f64, f64)]) -> Polygon {
        Polygon::new(v.iter().map(|&(x, y)| Point::new(x, y)).collect())
    }

    #[test]
    fn a_polygon_has_its_area_and_inside_in_either_orientation() {
        for v in [[(4.0, 2.0), (6.0, 2.0), (5.0, 4.0)], [(5.0, 4.0), (6.0, 2.0), (4.0, 2.0)]] {
            let p = poly(&v);
            p.check(10.0).unwrap();
            assert!((p.area() - 2.0).abs() < 1e-15);
            assert!(p.contains(Point::new(5.0, 3.0)) && !p.contains(Point::new(5.0, 4.1)));
            assert!((p.distance(Point::new(5.0, 1.5)) - 0.5).abs() < 1e-15);
        }
    }

    #[test]
    fn bad_polygons_are_refused_by_name() {
        for (v, why) in [
            (vec![(1.0, 1.0), (2.0, 1.0)], "3 to"),
            (vec![(1.0, 1.0), (3.0, 3.0), (3.0, 1.0), (1.0, 3.0)], "cross or touch"),
            (vec![(1.0, 1.0), (2.0, 1.0), (3.0, 1.0)], "cross or touch"),
            (vec![(1.0, 1.0), (1.0, 1.0), (2.0, 2.0)], "1e-6 apart"),
            (vec![(-1.0, 1.0), (2.0, 1.0), (2.0, 2.0)], "inside the box"),
            (vec![(1.0, 0.2), (2.0, 1.0), (2.0, 2.0)], "y >= 0.5"),
            (vec![(0.5, 1.0), (9.5, 1.0), (5.0, 2.0)], "no room for a disk"),
            (vec![(1.0, 1.0), (f64::NAN, 1.0), (2.0, 2.0)], "finite"),
        ] {
            let message = poly(&v).check(10.0).unwrap_err().to_string();
            assert!(message.contains(why), "{v:?}: {message}");
        }
        // A plate on the base against the left wall, and a non-convex insert, are valid.
        poly(&[(0.0, 0.0), (3.0, 0.0), (3.0, 1.0), (0.0, 1.0)]).check(10.0).unwrap();
        poly(&[(2.0, 1.0), (6.0, 1.0), (6.0, 3.0), (4.0, 2.0), (2.0, 3.0)]).check(10.0).unwrap();
    }
}
