//! The fixed bodies of a scene: everything a disk can touch that never moves, other
//! than the box's base and walls: circular obstacles and wall segments at any angle.
//! The scene describes them by kind (their checks, their support codes, the regions they
//! close off); the moves see them as one list of contact primitives
//! ([`FixedBodies::parts`], [`crate::contact`]), so a new kind of body is a new way of
//! making primitives, without touching the kernels' searches.
//!
//! The bodies are kept out of the cell grid: there are few of them, each of any size,
//! and a scene without any (the paper's box) pays one empty-list test per move.

use crate::contact::{Circle, Primitive, Shape};
use crate::error::{Error, Result};
use crate::geometry::CONTACT_TOL;
use crate::math::Point;
use crate::obstacle::Obstacle;
use crate::opening::Opening;
use crate::polygon::Polygon;
use crate::support::Support;
use crate::wall::Wall;

/// The most walls a scene may hold. Every contact search scans the walls' bounding
/// boxes one by one (the bodies are kept out of the cell grid, above), so each wall adds
/// to every move of every disk (about 2.3 ns a wall, measured: 4000 walls make a move
/// 56 times dearer), and the scene's check compares every pair. At this bound the check
/// takes tens of milliseconds; beyond it a scene is refused before any work
/// (`docs/reference/limits.md`, "Fixed bodies").
pub const MAX_WALLS: usize = 4096;

/// How far inside a face, along it, the foot of a disk's contact must be for the disk to
/// be on the face rather than at its end (a disk put at an end by a step is there to
/// round-off; `docs/reference/model.md`, "Inclined walls").
pub const AT_END: f64 = 1e-9;

/// The most obstacles a scene may hold, for the reasons of [`MAX_WALLS`].
pub const MAX_OBSTACLES: usize = 4096;

/// Refuses more than [`MAX_WALLS`] walls or [`MAX_OBSTACLES`] obstacles, naming the
/// count and the bound: what bounds the work of [`FixedBodies::check`] and of every move.
pub fn check_counts(obstacles: usize, walls: usize) -> Result<()> {
    for (count, limit, what) in [(walls, MAX_WALLS, "walls"), (obstacles, MAX_OBSTACLES, "obstacles")] {
        if count > limit {
            return Err(Error::InvalidParameter(format!(
                "a scene holds at most {limit} {what}, got {count}: every move scans them one by one and the \
                 scene's check compares every pair (docs/reference/limits.md, \"Fixed bodies\")"
            )));
        }
    }
    Ok(())
}

/// The fixed bodies of a scene, by kind, and the contact primitives they are made of.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FixedBodies {
    /// The circular obstacles; an obstacle's index here is its support code's index
    /// ([`crate::Support::Obstacle`]).
    obstacles: Vec<Obstacle>,
    /// The wall segments: the scene's walls, then each polygon's faces in order; a
    /// segment's index here is its support code's index ([`crate::Support::Wall`]).
    walls: Vec<Wall>,
    /// How many of `walls` are the scene's own walls (the others are polygons' faces).
    scene_walls: usize,
    /// The polygons, whose faces follow the scene's walls in `walls`.
    polygons: Vec<Polygon>,
    /// The contact primitives, in the order of [`FixedBodies::parts`].
    parts: Vec<Primitive>,
}

impl FixedBodies {
    /// No fixed bodies (the paper's box).
    pub fn none() -> FixedBodies {
        FixedBodies::default()
    }

    /// The bodies of these obstacles.
    pub fn of_obstacles(obstacles: Vec<Obstacle>) -> FixedBodies {
        FixedBodies::of(obstacles, Vec::new())
    }

    /// The bodies of these obstacles and walls (no polygon).
    pub fn of(obstacles: Vec<Obstacle>, walls: Vec<Wall>) -> FixedBodies {
        FixedBodies::with_polygons(obstacles, walls, Vec::new())
    }

    /// The bodies of these obstacles, walls and polygons, and their primitives: each
    /// obstacle a circle, then each wall, the scene's and then the polygons' faces in
    /// order, its face and its two ends (points), in index order. A polygon's face `j`
    /// is the segment after the scene's walls and the faces of the polygons before it:
    /// a support code of a wall ([`FixedBodies::polygon_faces`]).
    pub fn with_polygons(obstacles: Vec<Obstacle>, scene_walls: Vec<Wall>, polygons: Vec<Polygon>) -> FixedBodies {
        let n = scene_walls.len();
        let mut walls = scene_walls;
        for polygon in &polygons {
            walls.extend_from_slice(&polygon.faces);
        }
        let mut parts = Vec::with_capacity(obstacles.len() + 3 * walls.len());
        for (k, o) in obstacles.iter().enumerate() {
            let circle = Circle { center: o.center, radius: o.radius };
            parts.push(Primitive { shape: Shape::Circle(circle), owner: Support::Obstacle(k as u32) });
        }
        for (k, w) in walls.iter().enumerate() {
            let owner = Support::Wall(k as u32);
            parts.push(Primitive { shape: Shape::Face(*w), owner });
            for end in w.ends() {
                parts.push(Primitive { shape: Shape::Circle(Circle { center: end, radius: 0.0 }), owner });
            }
        }
        FixedBodies { obstacles, walls, scene_walls: n, polygons, parts }
    }

    /// The highest point of the fixed bodies (an obstacle's top, a wall's or a
    /// polygon's highest vertex; `-inf` with none): the level above which a disk can
    /// be put anywhere across the box without meeting one.
    pub fn highest_point(&self) -> f64 {
        let obstacles = self.obstacles.iter().map(|o| o.center.y + o.radius);
        let walls = self.walls.iter().map(|w| w.a.y.max(w.b.y));
        obstacles.chain(walls).fold(f64::NEG_INFINITY, f64::max)
    }

    /// The polygons, in the order they were given.
    #[inline]
    pub fn polygons(&self) -> &[Polygon] {
        &self.polygons
    }

    /// The scene's own walls (the first of [`FixedBodies::walls`]).
    #[inline]
    pub fn scene_walls(&self) -> &[Wall] {
        &self.walls[..self.scene_walls]
    }

    /// The indices in [`FixedBodies::walls`] of polygon `m`'s faces (face `j` of the
    /// polygon is the range's `j`-th).
    pub fn polygon_faces(&self, m: usize) -> std::ops::Range<usize> {
        let start = self.scene_walls + self.polygons[..m].iter().map(|p| p.faces.len()).sum::<usize>();
        start..start + self.polygons[m].faces.len()
    }

    /// True when wall `k` (a polygon's face: the scene's walls are never horizontal)
    /// holds a disk centred at `p` alone: a horizontal face below the centre with the
    /// foot of the contact on it, its ends included, as the base holds a disk
    /// (`docs/reference/model.md`, "Polygonal obstacles"). Beyond an end the disk rolls
    /// over the end, away from the face.
    #[inline]
    pub fn holds_alone(&self, k: u32, p: Point) -> bool {
        let w = &self.walls[k as usize];
        if w.a.y != w.b.y || p.y <= w.a.y {
            return false;
        }
        let u = w.along_of(p);
        (0.0..=w.length).contains(&u)
    }

    /// The circular obstacles, in the order of their support codes.
    #[inline]
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The wall segments, in the order of their support codes.
    #[inline]
    pub fn walls(&self) -> &[Wall] {
        &self.walls
    }

    /// The contact primitives every move queries: obstacle `k` is part `k`; wall `k`'s
    /// face, end `a` and end `b` follow all obstacles, as parts [`FixedBodies::wall_part`]
    /// `(k)`, `+ 1` and `+ 2`. A part's index breaks exact ties between parts of one
    /// owner ([`crate::geometry::Hit`]).
    #[inline]
    pub fn parts(&self) -> &[Primitive] {
        &self.parts
    }

    /// The part of obstacle `k`: its circle.
    #[inline]
    pub fn obstacle_part(&self, k: u32) -> u32 {
        k
    }

    /// The first part of wall `k`: its face (its ends are the next two).
    #[inline]
    pub fn wall_part(&self, k: u32) -> u32 {
        self.obstacles.len() as u32 + 3 * k
    }

    /// The parts a disk of radius `radius` whose centre stays in `[x0, x1] x [y0, y1]`
    /// can touch, with their index: a superset ([`Primitive::near`]).
    #[inline]
    pub fn parts_near(
        &self,
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
        radius: f64,
    ) -> impl Iterator<Item = (u32, &Primitive)> {
        self.parts
            .iter()
            .enumerate()
            .filter_map(move |(k, part)| part.near(x0, x1, y0, y1, radius).then_some((k as u32, part)))
    }

    /// The first part a disk of radius `radius` centred at `p` overlaps by more than
    /// `tolerance`, with its owner and the overlap.
    pub fn overlap(&self, p: Point, radius: f64, tolerance: f64) -> Option<(Support, f64)> {
        self.parts_near(p.x, p.x, p.y, p.y, radius).find_map(|(_, part)| {
            let by = -part.gap(p, radius);
            (by > tolerance).then_some((part.owner, by))
        })
    }

    /// True when the straight path of a centre from `p` to `q` crosses a face (a Monte
    /// Carlo move must not jump through a wall: a wall is thin).
    pub fn path_crosses_a_face(&self, p: Point, q: Point) -> bool {
        let (x0, x1, y0, y1) = (p.x.min(q.x), p.x.max(q.x), p.y.min(q.y), p.y.max(q.y));
        self.parts_near(x0, x1, y0, y1, 0.5).any(|(_, part)| part.crossed_by(p, q))
    }

    /// Checks `openings` against the walls that stand on the base: an opening may end at
    /// a wall's foot (a hopper's opening is the gap between its walls' feet), never pass
    /// under it; and no opening may lie, even in part, on the base a wall closes off (a
    /// wall from the base to a wall of the box: a hopper's side). There no disk stands: an
    /// opening reaching there would be labelled wider than the gap any disk can leave by
    /// (a hopper of opening 2.5 discharged "through 4" is the same discharge through 2.5),
    /// and one under the wall entirely would give s = 0 for every packing.
    pub fn check_openings(&self, openings: &[Opening], width: f64) -> Result<()> {
        for (k, w) in self.walls.iter().enumerate() {
            for (foot, top) in [(w.a, w.b), (w.b, w.a)] {
                if foot.y != 0.0 {
                    continue;
                }
                // The base the wall closes off with the box's wall it reaches, if it does.
                let closed = (top.x == 0.0 || top.x == width).then(|| (foot.x.min(top.x), foot.x.max(top.x)));
                let bad = openings.iter().find(|o| {
                    let (lo, hi) = o.interval();
                    (lo < foot.x && foot.x < hi) || closed.is_some_and(|(a, b)| lo < b && hi > a)
                });
                if let Some(o) = bad {
                    let (lo, hi) = o.interval();
                    return Err(Error::InvalidParameter(format!(
                        "the opening [{lo}, {hi}] passes under {}, whose foot stands on the base at x = {}: \
                         an opening may end at a wall's foot, not reach under it (a hopper's opening is the gap \
                         between its walls' feet)",
                        self.segment_name(k),
                        foot.x
                    )));
                }
            }
        }
        // A polygon lying on the base closes the base under it.
        for (m, polygon) in self.polygons.iter().enumerate() {
            let on_base: Vec<f64> = polygon.vertices.iter().filter(|p| p.y == 0.0).map(|p| p.x).collect();
            if on_base.len() < 2 {
                continue;
            }
            let (a, b) = on_base.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
            if let Some(o) = openings.iter().find(|o| {
                let (lo, hi) = o.interval();
                lo < b && hi > a
            }) {
                let (lo, hi) = o.interval();
                return Err(Error::InvalidParameter(format!(
                    "the opening [{lo}, {hi}] lies under polygon {m}, which stands on the base from x = {a} to {b}"
                )));
            }
        }
        Ok(())
    }

    /// Wall `k`.
    #[inline]
    pub fn wall(&self, k: u32) -> &Wall {
        &self.walls[k as usize]
    }

    /// True when there is no fixed body.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty() && self.walls.is_empty()
    }

    /// Obstacle `k`.
    #[inline]
    pub fn obstacle(&self, k: u32) -> &Obstacle {
        &self.obstacles[k as usize]
    }

    /// Checks every body against a box `width` wide ([`Obstacle::check`]) and that no
    /// two obstacles overlap (they may touch: centres at least `R1 + R2` apart, to
    /// [`CONTACT_TOL`]); first that there are at most [`MAX_WALLS`] walls and
    /// [`MAX_OBSTACLES`] obstacles ([`check_counts`]), which bounds the pairs compared.
    pub fn check(&self, width: f64) -> Result<()> {
        check_counts(self.obstacles.len() + self.polygons.len(), self.walls.len())?;
        for o in &self.obstacles {
            o.check(width)?;
        }
        for (a, oa) in self.obstacles.iter().enumerate() {
            for ob in &self.obstacles[a + 1..] {
                let d = (oa.center - ob.center).norm();
                if d < oa.radius + ob.radius - CONTACT_TOL {
                    return Err(Error::InvalidParameter(format!(
                        "obstacles at ({}, {}) and ({}, {}) overlap (centres {d} apart, radii {} and {}); they may touch, not overlap",
                        oa.center.x, oa.center.y, ob.center.x, ob.center.y, oa.radius, ob.radius
                    )));
                }
            }
        }
        for w in self.scene_walls() {
            w.check(width)?;
        }
        for (m, polygon) in self.polygons.iter().enumerate() {
            polygon.check(width).map_err(|e| Error::InvalidParameter(format!("polygon {m}: {e}")))?;
        }
        let own = |a: usize, b: usize| {
            (0..self.polygons.len()).any(|m| {
                let faces = self.polygon_faces(m);
                faces.contains(&a) && faces.contains(&b)
            })
        };
        for (a, wa) in self.walls.iter().enumerate() {
            for (b, wb) in self.walls.iter().enumerate().skip(a + 1) {
                // A polygon's own faces are checked by `Polygon::check` (they meet at
                // their shared vertices, which is no crossing).
                if !own(a, b) && wa.crosses(wb) {
                    return Err(Error::InvalidParameter(format!(
                        "{} and {} cross (from ({}, {}) to ({}, {}) and from ({}, {}) to ({}, {})); walls and polygons may meet at their ends only",
                        self.segment_name(a),
                        self.segment_name(b),
                        wa.a.x,
                        wa.a.y,
                        wa.b.x,
                        wa.b.y,
                        wb.a.x,
                        wb.a.y,
                        wb.b.x,
                        wb.b.y
                    )));
                }
            }
            for o in &self.obstacles {
                if wa.distance(o.center) < o.radius - CONTACT_TOL {
                    return Err(Error::InvalidParameter(format!(
                        "{} cuts the obstacle at ({}, {}) of radius {}; it may touch it, not overlap it",
                        self.segment_name(a),
                        o.center.x,
                        o.center.y,
                        o.radius
                    )));
                }
            }
        }
        // Nothing inside a polygon: an obstacle, a wall, another polygon (none crosses
        // its faces, so one point of each tells).
        for (m, polygon) in self.polygons.iter().enumerate() {
            let inside = |p: Point| polygon.contains(p) && polygon.distance(p) > 0.0;
            let held =
                self.obstacles.iter().map(|o| o.center).chain(self.scene_walls().iter().map(|w| w.a)).chain(
                    self.polygons.iter().enumerate().filter(|&(n, _)| n != m).map(|(_, other)| other.vertices[0]),
                );
            if let Some(p) = held.into_iter().find(|&p| inside(p)) {
                return Err(Error::InvalidParameter(format!(
                    "polygon {m} encloses a body at ({}, {}): no obstacle, wall or polygon may stand inside a polygon",
                    p.x, p.y
                )));
            }
        }
        Ok(())
    }

    /// How the checks name segment `k`: "wall k" for the scene's own, "polygon m's face
    /// j" for a polygon's.
    fn segment_name(&self, k: usize) -> String {
        if k < self.scene_walls {
            return format!("wall {k}");
        }
        let m = (0..self.polygons.len()).find(|&m| self.polygon_faces(m).contains(&k)).expect("a polygon's face");
        format!("polygon {m}'s face {}", k - self.polygon_faces(m).start)
    }

    /// The regions of the box its walls close off from the container (the parts no disk
    /// can reach from above; [`crate::closed_regions`]), each a polygon: a wall or a chain
    /// of walls meeting end to end, both of whose free ends lie on the base or the box's
    /// sides, closes the region between it and the boundary below it (a hopper's wall,
    /// the triangle under it; a wedge, its two triangles; a shelf, everything below), a
    /// loop of walls its inside; of nested regions only the outermost are kept
    /// (`docs/reference/model.md`, "Packing fraction among walls"). An error for `what`
    /// when three walls share an end or an obstacle stands in a closed region (its area
    /// would be taken off twice).
    pub fn cut_off_regions(&self, width: f64, what: &str) -> Result<Vec<Vec<Point>>> {
        let refuse = |why: String| {
            Err(Error::InvalidParameter(format!(
                "{what} is not defined in this scene with walls: {why} (docs/reference/model.md, \"Packing fraction among walls\")"
            )))
        };
        let kept = match crate::closed_regions::closed_regions(&self.walls, width) {
            Ok(kept) => kept,
            Err(why) => return refuse(why),
        };
        for region in &kept {
            for o in &self.obstacles {
                let inside = match region.as_slice() {
                    [a, b, c] => in_triangle(o.center, &[*a, *b, *c]),
                    _ => crate::closed_regions::contains(region, o.center),
                };
                if inside {
                    return refuse(format!(
                        "the obstacle at ({}, {}) stands in the region a wall closes off",
                        o.center.x, o.center.y
                    ));
                }
            }
        }
        Ok(kept)
    }

    /// Checks the walls' ends against the largest disk's radius `rmax`
    /// ([`Wall::check_reach`]).
    pub fn check_reach(&self, width: f64, rmax: f64) -> Result<()> {
        self.walls.iter().try_for_each(|w| w.check_reach(width, rmax))
    }
}

/// True when `p` is inside the triangle `t` or on its edges.
fn in_triangle(p: Point, t: &[Point; 3]) -> bool {
    let cross = |a: Point, b: Point| (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    let (d0, d1, d2) = (cross(t[0], t[1]), cross(t[1], t[2]), cross(t[2], t[0]));
    (d0 >= 0.0 && d1 >= 0.0 && d2 >= 0.0) || (d0 <= 0.0 && d1 <= 0.0 && d2 <= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn more_walls_or_obstacles_than_the_bounds_are_refused_by_count() {
        // Short vertical walls side by side, none crossing: valid at the bound, one more
        // is refused by its count (before the pairs are compared).
        let wall = |k: usize| {
            let x = 1.0 + k as f64 * 1e-3;
            Wall::new(x, 1.0, x, 2.0)
        };
        let at_bound = FixedBodies::of(Vec::new(), (0..MAX_WALLS).map(wall).collect());
        at_bound.check(10.0).unwrap();
        let over = FixedBodies::of(Vec::new(), (0..=MAX_WALLS).map(wall).collect());
        let message = over.check(10.0).unwrap_err().to_string();
        assert!(message.contains(&format!("at most {MAX_WALLS} walls, got {}", MAX_WALLS + 1)), "{message}");
        let obstacles = (0..=MAX_OBSTACLES).map(|k| Obstacle::new(1.0 + k as f64, 2.0, 0.4)).collect();
        let message = FixedBodies::of_obstacles(obstacles).check(8192.0).unwrap_err().to_string();
        assert!(message.contains(&format!("at most {MAX_OBSTACLES} obstacles")), "{message}");
    }

    #[test]
    fn obstacles_are_checked_against_the_box_and_each_other() {
        let ok = FixedBodies::of_obstacles(vec![Obstacle::new(5.0, 3.0, 1.0), Obstacle::new(7.0, 3.0, 1.0)]);
        ok.check(10.0).unwrap();
        // Touching the walls and the base is allowed.
        FixedBodies::of_obstacles(vec![Obstacle::new(2.0, 2.0, 2.0), Obstacle::new(9.5, 0.5, 0.5)])
            .check(10.0)
            .unwrap();
        for (o, why) in [
            (Obstacle::new(5.0, 3.0, 0.0), "radius"),
            (Obstacle::new(5.0, 3.0, f64::NAN), "radius"),
            (Obstacle::new(5.0, 3.0, 65.0), "radius"),
            (Obstacle::new(0.5, 3.0, 1.0), "inside the box"),
            (Obstacle::new(9.6, 3.0, 0.5), "inside the box"),
            (Obstacle::new(5.0, 0.9, 1.0), "below the base"),
            (Obstacle::new(5.0, 0.3, 0.2), "y >= 0.5"),
            (Obstacle::new(f64::INFINITY, 3.0, 1.0), "finite"),
        ] {
            let message = FixedBodies::of_obstacles(vec![o]).check(10.0).unwrap_err().to_string();
            assert!(message.contains(why), "{message}");
        }
        let overlapping = FixedBodies::of_obstacles(vec![Obstacle::new(5.0, 3.0, 1.0), Obstacle::new(6.9, 3.0, 1.0)]);
        assert!(overlapping.check(10.0).unwrap_err().to_string().contains("overlap"));
    }

    #[test]
    fn overlap_and_nearness() {
        let bodies = FixedBodies::of_obstacles(vec![Obstacle::new(5.0, 3.0, 1.0)]);
        assert_eq!(bodies.overlap(Point::new(5.0, 4.5), 0.5, CONTACT_TOL), None);
        assert_eq!(bodies.overlap(Point::new(5.0, 4.4), 0.5, CONTACT_TOL).map(|(k, _)| k), Some(Support::Obstacle(0)));
        assert_eq!(bodies.parts_near(6.6, 7.0, 0.0, 9.0, 0.5).count(), 0);
        assert_eq!(bodies.parts_near(6.5, 7.0, 0.0, 9.0, 0.5).count(), 1);
    }

    #[test]
    fn an_obstacle_is_one_circle_and_a_wall_its_face_and_two_points() {
        let w = Wall::new(1.0, 5.0, 4.0, 2.0);
        let bodies = FixedBodies::of(vec![Obstacle::new(7.0, 3.0, 1.0), Obstacle::new(9.0, 6.0, 0.5)], vec![w]);
        let parts = bodies.parts();
        assert_eq!(parts.len(), 2 + 3);
        assert_eq!(parts[bodies.obstacle_part(1) as usize].owner, Support::Obstacle(1));
        let face = bodies.wall_part(0) as usize;
        assert_eq!(face, 2);
        assert!(matches!(parts[face].shape, Shape::Face(f) if f == w));
        for (k, end) in [(face + 1, w.a), (face + 2, w.b)] {
            assert_eq!(parts[k].owner, Support::Wall(0));
            assert_eq!(parts[k].shape, Shape::Circle(Circle { center: end, radius: 0.0 }));
        }
        // The overlap names the owner, a wall's end as the wall.
        let (owner, by) = bodies.overlap(Point::new(0.8, 5.2), 0.5, CONTACT_TOL).unwrap();
        assert_eq!(owner, Support::Wall(0));
        assert!((by - (0.5 - 0.08f64.sqrt())).abs() < 1e-15);
        // A Monte Carlo path through the face is refused, one beside it is not.
        assert!(bodies.path_crosses_a_face(Point::new(2.0, 2.0), Point::new(3.0, 5.0)));
        assert!(!bodies.path_crosses_a_face(Point::new(5.0, 5.0), Point::new(6.0, 6.0)));
    }
}
