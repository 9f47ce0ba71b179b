//! The two tolerances of the model.
//!
//! Contacts are placed exactly by construction (a landing disk is put at distance 1
//! from what it hits), so the only errors are round-off of a few 1e-16. The
//! tolerances are many orders of magnitude above that and many below any physical
//! length (δ = 0.0062).
//!
//! Round-off grows with the coordinates: a few float64 spacings, 9.1e-13 each just
//! below 8192. The caps on the width and on δ (`limits::MAX_WIDTH`,
//! `kernel::check_resolution`) keep it under [`ZERO_MOVE`]; `docs/reference/limits.md` gives
//! the measurements.

use crate::math::Point;

/// Two disks touch when their centres are `1 ± CONTACT_TOL` apart; a disk touches
/// the base or a wall when its centre is within `CONTACT_TOL` of `0.5` from it.
/// Packings are valid when no pair overlaps by more than this.
pub const CONTACT_TOL: f64 = 1e-9;

/// A move shorter than this is a zero-length move: the disk gains the contact but is
/// not displaced, so the disks it supports keep it as their support. Without it a
/// round-off move of 1e-16 would wake every dependent, and two disks could wake each
/// other forever.
pub const ZERO_MOVE: f64 = 1e-12;

/// A wall's face or end holds a disk from below only when its point nearest the disk's
/// centre is more than this below the centre: one level with it to round-off (a few
/// float spacings) does not, as a disk level with a falling one is grazed, not hit.
/// Without it a disk beside a polygon's corner, level with it to one spacing, is handed
/// from the corner's vertical face (which would hold it by that spacing) to the
/// horizontal one meeting it there and back, forever.
pub const LEVEL_TOL: f64 = 1e-12;

/// True when two disk centres are in contact within [`CONTACT_TOL`].
pub fn touching(a: &Point, b: &Point) -> bool {
    ((a - b).norm() - 1.0).abs() <= CONTACT_TOL
}
