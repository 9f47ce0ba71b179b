//! Disk state: centres, supports, and the invariants of a deposited packing.

use crate::bodies::FixedBodies;
use crate::error::{Error, Result};
use crate::geometry::{CONTACT_TOL, ZERO_MOVE};
use crate::grid::CellGrid;
use crate::math::Point;
use crate::support::Support;

pub use crate::limits::{MAX_DISKS, MAX_WIDTH};

/// A configuration of disks in a box: each disk's centre, radius and first and second
/// supporting contacts, and the fixed bodies of its scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Packing {
    /// Width of the box (walls at `x = 0` and `x = width`).
    pub width: f64,
    /// The scene's fixed bodies (obstacles), which the disks touch and never overlap;
    /// none in the paper's box.
    pub bodies: FixedBodies,
    /// Disk centres.
    pub positions: Vec<Point>,
    /// First and second supporting contact of each disk.
    pub supports: Vec<[Support; 2]>,
    /// Radius of each disk: all 0.5 (diameter 1) for equal disks, the paper's box
    /// (`docs/reference/model.md`, "Disks of several sizes"). Checked by [`check_radii`].
    pub radii: Vec<f64>,
}

/// The radius of equal disks, diameter 1: the paper's box.
pub const UNIT_RADIUS: f64 = 0.5;

/// Largest ratio of the largest to the smallest diameter in a packing. The cell list is
/// sized to the largest disk, so a move of a small disk visits the 9 cells of the largest
/// diameter about it, about `ratio²` times the disks a move visits among equal disks: at
/// 10 a small disk's move visits some 900 disks, two orders of magnitude more than
/// in the paper's box. Beyond, the cell list cannot serve such a mixture at a useful
/// cost (a scene with a few very large bodies among small disks is a scene of obstacles:
/// [`crate::Obstacle`], which are outside the cell list).
pub const MAX_SIZE_RATIO: f64 = 10.0;

/// Smallest diameter accepted, 1/16 of the length unit. The tolerances are absolute
/// lengths ([`CONTACT_TOL`] = 1e-9, [`ZERO_MOVE`] = 1e-12), set against round-off of
/// coordinates of order 1 to [`MAX_WIDTH`]; a disk of 1/16 still has them 6e-8 of its
/// diameter or less, as equal disks of diameter 1 have them 1e-9.
pub const MIN_DIAMETER: f64 = 1.0 / 16.0;

/// Checks the radii of `n` disks in a box `width` wide: one per disk, finite, each
/// diameter at least [`MIN_DIAMETER`] and at most the width, and the largest diameter
/// at most [`MAX_SIZE_RATIO`] times the smallest.
pub fn check_radii(radii: &[f64], n: usize, width: f64) -> Result<()> {
    if radii.len() != n {
        return Err(Error::InvalidParameter(format!("{n} positions but {} radii", radii.len())));
    }
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for (i, &r) in radii.iter().enumerate() {
        if !r.is_finite() || r <= 0.0 {
            return Err(Error::InvalidParameter(format!("radii[{i}] = {r}: a radius must be finite and > 0")));
        }
        if 2.0 * r < MIN_DIAMETER {
            return Err(Error::InvalidParameter(format!(
                "radii[{i}] = {r}: a diameter must be at least {MIN_DIAMETER} (the contact tolerance {CONTACT_TOL:e} is an absolute length; docs/reference/model.md, \"Disks of several sizes\")"
            )));
        }
        if 2.0 * r > width {
            return Err(Error::InvalidParameter(format!(
                "radii[{i}] = {r}: the disk (diameter {}) is wider than the box ({width})",
                2.0 * r
            )));
        }
        lo = lo.min(r);
        hi = hi.max(r);
    }
    if n > 0 && hi > MAX_SIZE_RATIO * lo {
        return Err(Error::InvalidParameter(format!(
            "size ratio {} (largest diameter {} over smallest {}) is above MAX_SIZE_RATIO = {MAX_SIZE_RATIO}: the cell list is sized to the largest disk, and beyond this ratio a small disk's move visits more than ~{} disks (docs/reference/model.md, \"Disks of several sizes\"); make the largest bodies fixed obstacles, or narrow the size spread",
            hi / lo,
            2.0 * hi,
            2.0 * lo,
            (9.0 * MAX_SIZE_RATIO * MAX_SIZE_RATIO) as u64
        )));
    }
    Ok(())
}

/// The largest radius of `radii` ([`UNIT_RADIUS`] when there are none).
pub fn largest_radius(radii: &[f64]) -> f64 {
    radii.iter().copied().fold(if radii.is_empty() { UNIT_RADIUS } else { 0.0 }, f64::max)
}

fn invalid(disk: usize, reason: impl Into<String>) -> Error {
    Error::InvalidPacking { disk, reason: reason.into() }
}

/// Checks a box width: finite, at least one diameter, at most [`MAX_WIDTH`].
pub fn check_width(width: f64) -> Result<()> {
    if !width.is_finite() || width < 1.0 {
        return Err(Error::InvalidParameter(format!(
            "width must be a finite number >= 1 (one disk diameter), got {width}"
        )));
    }
    if width > MAX_WIDTH {
        return Err(Error::InvalidParameter(format!(
            "width must be at most {MAX_WIDTH} (2^13: beyond it the float64 round-off of x exceeds ZERO_MOVE = {ZERO_MOVE:e} and piles do not settle; see docs/reference/limits.md), got {width:e}"
        )));
    }
    Ok(())
}

/// Checks a number of disks against [`MAX_DISKS`].
pub fn check_disk_count(n: usize) -> Result<()> {
    if n > MAX_DISKS {
        return Err(Error::InvalidParameter(format!(
            "at most {MAX_DISKS} disks (2^24, 4 to 8 GB for a deposit; see docs/reference/limits.md), got {n}"
        )));
    }
    Ok(())
}

/// `positions` with every centre that lies outside the box by at most [`CONTACT_TOL`]
/// moved onto the box's edge: such a centre touches the wall or the base by the model's
/// own definition of a contact, and the dynamics must start from centres inside the box
/// (it clamps every roll there; a centre left outside would stay outside, issue 11, F7).
/// Centres further out are left for [`Packing::check_geometry`] to refuse, and centres
/// inside are not touched (bit for bit).
fn clamp_into_box(width: f64, mut positions: Vec<Point>, radii: &[f64]) -> Vec<Point> {
    for (p, &r) in positions.iter_mut().zip(radii) {
        let (lo, hi) = (r, width - r);
        if p.x < lo && p.x >= lo - CONTACT_TOL {
            p.x = lo;
        } else if p.x > hi && p.x <= hi + CONTACT_TOL {
            p.x = hi;
        }
        if p.y < lo && p.y >= lo - CONTACT_TOL {
            p.y = lo;
        }
    }
    positions
}

impl Packing {
    /// A packing from its parts, checked: the width ([`check_width`]), the fixed `bodies`
    /// ([`FixedBodies::check`]), the centres at `positions` finite, inside the box by
    /// their own radius and free of overlaps (no two disks closer than the sum of their
    /// radii, none closer to an obstacle than its radius plus the obstacle's, less
    /// [`CONTACT_TOL`]), and the `supports`, which must name existing disks other than the
    /// disk itself, and bodies of the scene. `None` for `supports` is a packing with no
    /// supports (the start of a pour); `None` for `radii` is equal disks of radius 1/2
    /// ([`UNIT_RADIUS`], the paper's box), and a radius per disk is checked by
    /// [`check_radii`]. A centre outside the box by at most [`CONTACT_TOL`] is moved onto
    /// the box's edge (it touches the wall or the base); one further out is refused. Among
    /// inclined walls a wall's end off the base and the box's walls must stand at least the
    /// largest radius up ([`FixedBodies::check_reach`]). The packing need not be deposited:
    /// see [`Packing::check_deposited`].
    pub fn new(
        width: f64,
        bodies: FixedBodies,
        positions: Vec<Point>,
        supports: Option<Vec<[Support; 2]>>,
        radii: Option<Vec<f64>>,
    ) -> Result<Packing> {
        let n = positions.len();
        let supports = supports.unwrap_or_else(|| vec![[Support::None; 2]; n]);
        let radii = radii.unwrap_or_else(|| vec![UNIT_RADIUS; n]);
        check_width(width)?;
        bodies.check(width)?;
        if supports.len() != positions.len() {
            return Err(Error::InvalidParameter(format!(
                "{} positions but {} support pairs",
                positions.len(),
                supports.len()
            )));
        }
        check_disk_count(positions.len())?;
        check_radii(&radii, positions.len(), width)?;
        if !bodies.walls().is_empty() {
            bodies.check_reach(width, largest_radius(&radii))?;
        }
        let positions = clamp_into_box(width, positions, &radii);
        let packing = Packing { width, bodies, positions, supports, radii };
        packing.check_geometry()?;
        for (i, s) in packing.supports.iter().enumerate() {
            for support in s {
                if let Support::Disk(j) = support {
                    if *j as usize >= packing.len() || *j as usize == i {
                        return Err(invalid(i, format!("support {j} is not another disk")));
                    }
                }
                if let Support::Wall(k) = support {
                    if *k as usize >= packing.bodies.walls().len() {
                        return Err(invalid(
                            i,
                            format!(
                                "support {} names wall {k}, but the scene has {} walls",
                                support.code(),
                                packing.bodies.walls().len()
                            ),
                        ));
                    }
                }
                if let Support::Obstacle(k) = support {
                    if *k as usize >= packing.bodies.obstacles().len() {
                        return Err(invalid(
                            i,
                            format!(
                                "support {} names obstacle {k}, but the scene has {} obstacles",
                                support.code(),
                                packing.bodies.obstacles().len()
                            ),
                        ));
                    }
                }
            }
            if s[0] == Support::None && s[1] != Support::None {
                return Err(invalid(i, "has a second support but no first support"));
            }
        }
        Ok(packing)
    }

    /// Number of disks.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True when there are no disks.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// True when every disk has the radius 0.5 (diameter 1), as in the paper's box.
    pub fn is_monodisperse(&self) -> bool {
        self.radii.iter().all(|&r| r == UNIT_RADIUS)
    }

    /// The largest radius ([`UNIT_RADIUS`] for no disks).
    pub fn largest_radius(&self) -> f64 {
        largest_radius(&self.radii)
    }

    /// The side of the cell list's cells: the largest diameter (1 for equal disks).
    pub fn cell_size(&self) -> f64 {
        2.0 * self.largest_radius()
    }

    /// True when disk `i` rests: on the base, or on two supporting contacts.
    pub fn is_stable(&self, i: usize) -> bool {
        let [s1, s2] = self.supports[i];
        s1 == Support::Base
            || (s1.is_some() && s2.is_some())
            || (matches!(s1, Support::Wall(_)) && s2 == Support::None && self.rests_on_a_flat_face(s1, i))
    }

    /// True when `s` is a horizontal face (a polygon's) holding disk `i` alone, as the
    /// base does ([`FixedBodies::holds_alone`]). Out of line: the paper's box never asks
    /// (a sole support there is a disk, never a wall).
    #[cold]
    #[inline(never)]
    fn rests_on_a_flat_face(&self, s: Support, i: usize) -> bool {
        match s {
            Support::Wall(k) => self.bodies.holds_alone(k, self.positions[i]),
            _ => false,
        }
    }

    /// Finite centres inside the box (exactly: the constructors move a centre outside by
    /// at most [`CONTACT_TOL`] onto the edge, and the dynamics never puts one outside),
    /// no overlap beyond [`CONTACT_TOL`].
    pub fn check_geometry(&self) -> Result<()> {
        if self.radii.len() != self.positions.len() {
            return Err(Error::InvalidParameter(format!(
                "{} positions but {} radii",
                self.positions.len(),
                self.radii.len()
            )));
        }
        for (i, p) in self.positions.iter().enumerate() {
            let r = self.radii[i];
            let (lo, hi) = (r, self.width - r);
            if !p.x.is_finite() || !p.y.is_finite() {
                return Err(invalid(i, format!("position ({}, {}) is not finite", p.x, p.y)));
            }
            if p.x < lo || p.x > hi || p.y < lo {
                return Err(invalid(
                    i,
                    format!(
                        "centre ({}, {}) is outside the box ({r} <= x <= {} and y >= {r}, its radius {r})",
                        p.x,
                        p.y,
                        self.width - r
                    ),
                ));
            }
        }
        let rmax = self.largest_radius();
        let grid = CellGrid::with_cell(self.width, &self.positions, self.cell_size());
        for (i, p) in self.positions.iter().enumerate() {
            let mut overlap = None;
            let ri = self.radii[i];
            let reach = ri + rmax;
            grid.for_each_in(p.x - reach, p.x + reach, p.y - reach, p.y + reach, |j| {
                let j = j as usize;
                if j > i && overlap.is_none() {
                    let d = (self.positions[j] - p).norm();
                    let contact = ri + self.radii[j];
                    if d < contact - CONTACT_TOL {
                        overlap = Some((j, contact - d));
                    }
                }
            });
            if let Some((j, by)) = overlap {
                return Err(invalid(i, format!("overlaps disk {j} by {by:.3e} diameters")));
            }
            if let Some((owner, by)) = self.bodies.overlap(*p, ri, CONTACT_TOL) {
                let body = match owner {
                    Support::Obstacle(k) => format!("obstacle {k}"),
                    Support::Wall(k) => format!("wall {k}"),
                    other => format!("{other:?}"),
                };
                return Err(invalid(i, format!("overlaps {body} by {by:.3e} diameters")));
            }
        }
        Ok(())
    }

    /// Where a support touches a disk centred at `p`: a round support's centre, or a
    /// wall's point nearest to `p` (`None` for the base, the box's walls and none).
    #[inline]
    pub fn support_point(&self, s: Support, p: Point) -> Option<Point> {
        match s {
            Support::Wall(k) => Some(self.wall_point(k, p)),
            _ => self.centre_of(s),
        }
    }

    /// Wall `k`'s point nearest to `p`, out of line: the paper's box never asks for it,
    /// and the code of its rolls stays as small as before walls.
    #[cold]
    #[inline(never)]
    pub fn wall_point(&self, k: u32, p: Point) -> Point {
        self.bodies.wall(k).nearest(p)
    }

    /// The centre of a round support (a disk or an obstacle).
    pub fn centre_of(&self, s: Support) -> Option<Point> {
        match s {
            Support::Disk(j) => Some(self.positions[j as usize]),
            Support::Obstacle(k) => Some(self.bodies.obstacle(k).center),
            _ => None,
        }
    }

    /// Horizontal side of a support relative to disk `i`'s centre (-1, 0, +1), and its
    /// distance from touching.
    fn support_geometry(&self, i: usize, s: Support) -> (f64, f64) {
        let p = self.positions[i];
        let r = self.radii[i];
        match s {
            Support::Disk(j) => {
                let q = self.positions[j as usize];
                (sign(q.x - p.x), ((q - p).norm() - (r + self.radii[j as usize])).abs())
            }
            Support::Obstacle(k) => {
                let o = self.bodies.obstacle(k);
                (sign(o.center.x - p.x), ((o.center - p).norm() - o.contact_distance(r)).abs())
            }
            Support::Wall(k) => {
                let w = self.bodies.wall(k);
                (sign(w.nearest(p).x - p.x), (w.distance(p) - r).abs())
            }
            Support::Base => (0.0, (p.y - r).abs()),
            Support::LeftWall => (-1.0, (p.x - r).abs()),
            Support::RightWall => (1.0, (self.width - r - p.x).abs()),
            Support::None => (0.0, f64::INFINITY),
        }
    }

    /// The invariants of a deposited packing: [`Packing::check_geometry`], every disk
    /// stable, every recorded support touching its disk within [`CONTACT_TOL`], the base
    /// only as a sole support, the first support a disk or an obstacle, at least one
    /// support a disk or an obstacle whose centre is strictly below the disk's own (no disk hangs from supports that
    /// are all above or level with it), and two supports on opposite sides of the
    /// centre (or a disk exactly above its first support, with any second contact).
    pub fn check_deposited(&self) -> Result<()> {
        self.check_geometry()?;
        for i in 0..self.len() {
            let [s1, s2] = self.supports[i];
            let p = self.positions[i];
            if !self.is_stable(i) {
                return Err(invalid(i, format!("is not stable (supports {s1:?}, {s2:?})")));
            }
            if s2 == Support::Base || (s1 == Support::Base && s2 != Support::None) {
                return Err(invalid(i, "the base can only be a sole support"));
            }
            for s in [s1, s2] {
                if s.is_some() && self.support_geometry(i, s).1 > CONTACT_TOL {
                    return Err(invalid(i, format!("support {s:?} does not touch it")));
                }
            }
            if s1 == Support::Base || (s2 == Support::None && self.rests_on_a_flat_face(s1, i)) {
                continue;
            }
            if !s1.is_round() && s1.segment().is_none() {
                return Err(invalid(i, format!("first support {s1:?} is not a disk, an obstacle or a wall segment")));
            }
            let below = |s: Support| self.support_point(s, p).is_some_and(|c| c.y < p.y);
            if !below(s1) && !below(s2) {
                return Err(invalid(i, format!("rests on supports {s1:?} and {s2:?}, none of them below its centre")));
            }
            if s1 == s2 {
                return Err(invalid(i, "both supports are the same"));
            }
            let (side1, _) = self.support_geometry(i, s1);
            let (side2, _) = self.support_geometry(i, s2);
            // A disk exactly above its first support is held by a second contact on
            // either side (see the deposition's rule for that case).
            let exactly_above_first = side1 == 0.0;
            if side1 * side2 >= 0.0 && !exactly_above_first {
                return Err(invalid(i, format!("supports {s1:?} and {s2:?} are not on opposite sides of its centre")));
            }
        }
        Ok(())
    }
}

fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_overlap_and_outside() {
        let err = Packing::new(5.0, FixedBodies::none(), vec![Point::new(1.0, 1.0), Point::new(1.5, 1.0)], None, None);
        assert!(matches!(err, Err(Error::InvalidPacking { disk: 0, .. })));
        let err = Packing::new(5.0, FixedBodies::none(), vec![Point::new(4.6, 1.0)], None, None);
        assert!(matches!(err, Err(Error::InvalidPacking { disk: 0, .. })));
        let err = Packing::new(0.5, FixedBodies::none(), vec![], None, None);
        assert!(matches!(err, Err(Error::InvalidParameter(_))));
    }

    #[test]
    fn centres_just_outside_are_clamped_onto_the_edge_and_further_out_refused() {
        // Issue 11, F7: within CONTACT_TOL of the box, a centre touches the wall or the
        // base, and is put there exactly.
        let eps = 0.5 * CONTACT_TOL;
        let p = Packing::new(
            10.0,
            FixedBodies::none(),
            vec![Point::new(9.5 + eps, 3.0), Point::new(0.5 - eps, 0.5 - eps), Point::new(5.0, 0.5 - eps)],
            None,
            None,
        )
        .unwrap();
        assert_eq!(p.positions, vec![Point::new(9.5, 3.0), Point::new(0.5, 0.5), Point::new(5.0, 0.5)]);
        // Centres inside are untouched, bit for bit.
        let inside = vec![Point::new(0.5, 0.5), Point::new(9.5, 0.5000000000000001), Point::new(3.1234567890123, 7.0)];
        assert_eq!(Packing::new(10.0, FixedBodies::none(), inside.clone(), None, None).unwrap().positions, inside);
        for outside in [
            Point::new(9.5 + 3.0 * CONTACT_TOL, 3.0),
            Point::new(0.5 - 3.0 * CONTACT_TOL, 3.0),
            Point::new(3.0, 0.5 - 3.0 * CONTACT_TOL),
        ] {
            assert!(matches!(
                Packing::new(10.0, FixedBodies::none(), vec![outside], None, None),
                Err(Error::InvalidPacking { disk: 0, .. })
            ));
        }
        // The check of a packing built by hand is exact: no centre outside passes it.
        let by_hand = Packing {
            width: 10.0,
            bodies: FixedBodies::none(),
            positions: vec![Point::new(9.5 + eps, 3.0)],
            supports: vec![[Support::None; 2]],
            radii: vec![UNIT_RADIUS],
        };
        assert!(by_hand.check_geometry().is_err());
    }

    #[test]
    fn width_and_disk_count_have_documented_caps() {
        assert!(
            Packing::new(
                MAX_WIDTH,
                FixedBodies::none(),
                vec![Point::new(0.5, 0.5), Point::new(MAX_WIDTH - 0.5, 0.5)],
                None,
                None
            )
            .is_ok()
        );
        for w in [MAX_WIDTH * 1.000001, 1e12, f64::INFINITY] {
            let err = Packing::new(w, FixedBodies::none(), vec![], None, None).unwrap_err();
            assert!(matches!(&err, Error::InvalidParameter(m) if m.contains("width")), "{err}");
        }
        assert!(check_disk_count(MAX_DISKS).is_ok());
        assert!(matches!(check_disk_count(MAX_DISKS + 1), Err(Error::InvalidParameter(m)) if m.contains("16777216")));
    }

    #[test]
    fn deposited_checks() {
        // Two disks on the base, one on top between them.
        let pos = vec![Point::new(1.0, 0.5), Point::new(2.2, 0.5), Point::new(1.6, 1.3)];
        let sup =
            vec![[Support::Base, Support::None], [Support::Base, Support::None], [Support::Disk(0), Support::Disk(1)]];
        let p = Packing::new(5.0, FixedBodies::none(), pos.clone(), Some(sup), None).unwrap();
        p.check_deposited().unwrap();
        let same_side =
            vec![[Support::Base, Support::None], [Support::Base, Support::None], [Support::Disk(0), Support::None]];
        let p = Packing::new(5.0, FixedBodies::none(), pos, Some(same_side), None).unwrap();
        assert!(p.check_deposited().is_err());
    }
}
