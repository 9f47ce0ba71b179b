//! Disk state: centres, supports, and the invariants of a deposited packing.

use crate::error::{Error, Result};
use crate::geometry::CONTACT_TOL;
use crate::grid::CellGrid;
use crate::math::Point;
use crate::support::Support;

/// A configuration of disks in a box: each disk's centre and its first and second
/// supporting contacts.
#[derive(Clone, Debug, PartialEq)]
pub struct Packing {
    /// Width of the box (walls at `x = 0` and `x = width`).
    pub width: f64,
    /// Disk centres.
    pub positions: Vec<Point>,
    /// First and second supporting contact of each disk.
    pub supports: Vec<[Support; 2]>,
}

fn invalid(disk: usize, reason: impl Into<String>) -> Error {
    Error::InvalidPacking { disk, reason: reason.into() }
}

/// Checks a box width.
pub fn check_width(width: f64) -> Result<()> {
    if !width.is_finite() || width < 1.0 {
        return Err(Error::InvalidParameter(format!(
            "width must be a finite number >= 1 (one disk diameter), got {width}"
        )));
    }
    Ok(())
}

impl Packing {
    /// Disks at `positions` with no supports, checked to be finite, inside the box and
    /// free of overlaps (beyond [`CONTACT_TOL`]).
    pub fn unsupported(width: f64, positions: Vec<Point>) -> Result<Packing> {
        let n = positions.len();
        Packing::new(width, positions, vec![[Support::None; 2]; n])
    }

    /// A packing from its parts, with the same checks as [`Packing::unsupported`] and
    /// supports that name existing disks, other than the disk itself. It need not be
    /// deposited: see [`Packing::check_deposited`].
    pub fn new(width: f64, positions: Vec<Point>, supports: Vec<[Support; 2]>) -> Result<Packing> {
        check_width(width)?;
        if supports.len() != positions.len() {
            return Err(Error::InvalidParameter(format!(
                "{} positions but {} support pairs",
                positions.len(),
                supports.len()
            )));
        }
        if positions.len() >= u32::MAX as usize {
            return Err(Error::InvalidParameter("too many disks".into()));
        }
        let packing = Packing { width, positions, supports };
        packing.check_geometry()?;
        for (i, s) in packing.supports.iter().enumerate() {
            for support in s {
                if let Support::Disk(j) = support {
                    if *j as usize >= packing.len() || *j as usize == i {
                        return Err(invalid(i, format!("support {j} is not another disk")));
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

    /// True when disk `i` rests: on the base, or on two supporting contacts.
    pub fn is_stable(&self, i: usize) -> bool {
        let [s1, s2] = self.supports[i];
        s1 == Support::Base || (s1.is_some() && s2.is_some())
    }

    /// Finite centres inside the box, no overlap beyond [`CONTACT_TOL`].
    pub fn check_geometry(&self) -> Result<()> {
        let (lo, hi) = (0.5 - CONTACT_TOL, self.width - 0.5 + CONTACT_TOL);
        for (i, p) in self.positions.iter().enumerate() {
            if !p.x.is_finite() || !p.y.is_finite() {
                return Err(invalid(i, format!("position ({}, {}) is not finite", p.x, p.y)));
            }
            if p.x < lo || p.x > hi || p.y < lo {
                return Err(invalid(
                    i,
                    format!(
                        "centre ({}, {}) is outside the box (0.5 <= x <= {} and y >= 0.5)",
                        p.x,
                        p.y,
                        self.width - 0.5
                    ),
                ));
            }
        }
        let grid = CellGrid::new(self.width, &self.positions);
        for (i, p) in self.positions.iter().enumerate() {
            let mut overlap = None;
            grid.for_each_in(p.x - 1.0, p.x + 1.0, p.y - 1.0, p.y + 1.0, |j| {
                let j = j as usize;
                if j > i && overlap.is_none() {
                    let d = (self.positions[j] - p).norm();
                    if d < 1.0 - CONTACT_TOL {
                        overlap = Some((j, 1.0 - d));
                    }
                }
            });
            if let Some((j, by)) = overlap {
                return Err(invalid(i, format!("overlaps disk {j} by {by:.3e} diameters")));
            }
        }
        Ok(())
    }

    /// Horizontal side of a support relative to disk `i`'s centre (-1, 0, +1), and its
    /// distance from touching.
    fn support_geometry(&self, i: usize, s: Support) -> (f64, f64) {
        let p = self.positions[i];
        match s {
            Support::Disk(j) => {
                let q = self.positions[j as usize];
                (sign(q.x - p.x), ((q - p).norm() - 1.0).abs())
            }
            Support::Base => (0.0, (p.y - 0.5).abs()),
            Support::LeftWall => (-1.0, (p.x - 0.5).abs()),
            Support::RightWall => (1.0, (self.width - 0.5 - p.x).abs()),
            Support::None => (0.0, f64::INFINITY),
        }
    }

    /// The invariants of a deposited packing: [`Packing::check_geometry`], every disk
    /// stable, every recorded support touching its disk within [`CONTACT_TOL`], the base
    /// only as a sole support, the first support a disk, at least one support a disk
    /// whose centre is strictly below the disk's own (no disk hangs from supports that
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
            if s1 == Support::Base {
                continue;
            }
            if s1.disk().is_none() {
                return Err(invalid(i, format!("first support {s1:?} is not a disk")));
            }
            let below = |s: Support| s.disk().is_some_and(|j| self.positions[j as usize].y < p.y);
            if !below(s1) && !below(s2) {
                return Err(invalid(
                    i,
                    format!("rests on supports {s1:?} and {s2:?}, none of them below its centre"),
                ));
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
                return Err(invalid(
                    i,
                    format!("supports {s1:?} and {s2:?} are not on opposite sides of its centre"),
                ));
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
        let err = Packing::unsupported(5.0, vec![Point::new(1.0, 1.0), Point::new(1.5, 1.0)]);
        assert!(matches!(err, Err(Error::InvalidPacking { disk: 0, .. })));
        let err = Packing::unsupported(5.0, vec![Point::new(4.6, 1.0)]);
        assert!(matches!(err, Err(Error::InvalidPacking { disk: 0, .. })));
        let err = Packing::unsupported(0.5, vec![]);
        assert!(matches!(err, Err(Error::InvalidParameter(_))));
    }

    #[test]
    fn deposited_checks() {
        // Two disks on the base, one on top between them.
        let pos = vec![Point::new(1.0, 0.5), Point::new(2.2, 0.5), Point::new(1.6, 1.3)];
        let sup = vec![
            [Support::Base, Support::None],
            [Support::Base, Support::None],
            [Support::Disk(0), Support::Disk(1)],
        ];
        let p = Packing::new(5.0, pos.clone(), sup).unwrap();
        p.check_deposited().unwrap();
        let same_side = vec![
            [Support::Base, Support::None],
            [Support::Base, Support::None],
            [Support::Disk(0), Support::None],
        ];
        let p = Packing::new(5.0, pos, same_side).unwrap();
        assert!(p.check_deposited().is_err());
    }
}
