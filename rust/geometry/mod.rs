//! Contact geometry: where a falling or rolling disk first touches something.
//!
//! Everything that decides a contact lives here; deposition, tapping and discharge
//! call these functions and never re-derive contacts themselves. The pure-Python
//! reference kernel (`granjam.reference.geometry`) evaluates the same formulas in the
//! same order, so both kernels take the same decisions bit for bit.

mod fall;
mod lift;
mod roll;

pub use crate::contact::{CONTACT_TOL, LEVEL_TOL, Roll, ZERO_MOVE, touching};
pub(crate) use fall::FallSearch;
pub use fall::fall_to_contact;
pub use lift::lift_to_contact;
pub use roll::roll_to_contact;

use crate::support::Support;

/// The first contact along a move.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance travelled before the contact: a length for falls, an angle (equal to
    /// the arc length of the centre's path, whose radius is 1) for rolls.
    pub travel: f64,
    /// What is touched.
    pub obstacle: Support,
    /// The contact primitive touched, for a fixed body ([`crate::FixedBodies::parts`]);
    /// [`Hit::NO_PART`] for a disk, the base and the box's walls.
    pub part: u32,
}

impl Hit {
    /// The [`Hit::part`] of a contact with no primitive.
    pub const NO_PART: u32 = u32::MAX;

    /// A contact with `obstacle` (a disk, the base or a wall of the box) after `travel`.
    #[inline]
    pub fn new(travel: f64, obstacle: Support) -> Hit {
        Hit { travel, obstacle, part: Hit::NO_PART }
    }

    /// Order of equal-travel ties: base, left wall, right wall, obstacles by index, wall
    /// segments by index, then disks by index; between parts of one body, by part.
    /// Exact ties happen only in hand-built, symmetric scenes; this rule makes both
    /// kernels resolve them the same way.
    fn rank(&self) -> (u64, u32) {
        (self.owner_rank(), self.part)
    }

    fn owner_rank(&self) -> u64 {
        match self.obstacle {
            Support::Base => 0,
            Support::LeftWall => 1,
            Support::RightWall => 2,
            Support::Obstacle(k) => 3 + k as u64,
            Support::Wall(k) => 3 + (1 << 32) + k as u64,
            Support::Disk(j) => 3 + (1 << 33) + j as u64,
            Support::None => u64::MAX,
        }
    }

    /// Keeps the earlier of two hits.
    pub(crate) fn earliest(best: Option<Hit>, candidate: Hit) -> Option<Hit> {
        match best {
            Some(b)
                if b.travel < candidate.travel || (b.travel == candidate.travel && b.rank() <= candidate.rank()) =>
            {
                Some(b)
            }
            _ => Some(candidate),
        }
    }
}
