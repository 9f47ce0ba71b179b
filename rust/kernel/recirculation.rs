//! Continuous recirculation (issue 32; `docs/reference/model.md`, "Avalanche
//! sequences"): every disk that leaves through an opening is put back at once above the
//! free surface and falls in under the model's own rules while the silo flows, so the
//! silo holds its N disks at every moment, as in the DEM studies of clogging.
//!
//! Disk `i`, leaving, comes back at `x = r_i + (W − 2 r_i) u` (`u` the next uniform of
//! the recirculation's own stream, one per disk out, so the dynamics' stream is the
//! same as without) and at the entry height `h + 0.5 + r_i`, `h` the highest point of
//! the contents when the flow started (of a disk, an obstacle, a wall or a polygon);
//! should a disk still falling from an earlier return be in the way, it is raised to
//! half a diameter above its contact with the highest such disk. It has no support and
//! falls at once.

use super::{Deposition, Sizes};
use crate::math::Point;
use crate::rng::Rng;
use crate::support::Support;

/// How a flow puts its disks out back in while it runs
/// ([`crate::kernel::FlowOptions::recirculation`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Recirculation {
    /// The seed of the stream that draws where each disk comes back.
    pub seed: u64,
    /// After this many disks out the openings close: the disks in flight come to rest
    /// on the base and the flow ends at rest without a jam (a flow that would never
    /// jam, at a wide opening, ends so). `None`: only a jam ends it.
    pub stop_after: Option<u64>,
}

/// The working state of a recirculation during one flow.
pub(super) struct Reinsertion {
    rng: Rng,
    /// The entry level `h + 0.5` (the module's doc); a disk's centre enters `r_i` above.
    entry: f64,
    stop_after: u64,
    /// The openings have closed (after `stop_after` disks out).
    pub(super) closed: bool,
}

impl Reinsertion {
    /// The recirculation of a flow whose contents reach `highest` at its start, not yet
    /// counting the disks out towards its stop ([`Reinsertion::arm`]).
    pub(super) fn new(recirculation: &Recirculation, highest: f64) -> Reinsertion {
        Reinsertion { rng: Rng::new(recirculation.seed), entry: highest + 0.5, stop_after: u64::MAX, closed: false }
    }

    /// From now on (the flow starts, the disks removed first are back), the openings
    /// close after `stop_after` disks out.
    pub(super) fn arm(&mut self, recirculation: &Recirculation) {
        self.stop_after = recirculation.stop_after.unwrap_or(u64::MAX);
    }
}

impl<S: Sizes> Deposition<'_, S> {
    /// Disk `i` has just left and lost its dependents (it is in `exited`): it comes
    /// back above the free surface with no support, and joins the next sweep; after
    /// the last disk out allowed, the openings close.
    pub(super) fn reinsert(&mut self, i: usize) {
        let Some(r) = self.reinsertion.as_mut() else { return };
        let ri = super::radius_in::<S>(&self.packing.radii, i);
        let width = self.packing.width;
        let x = ri + (width - 2.0 * ri) * r.rng.uniform();
        let (mut y, stop_after) = (r.entry + ri, r.stop_after);
        // The disks near the entry are those still falling from earlier returns: every
        // centre at its true height (the fast kernel's lazy disks are stored higher),
        // and the new centre above its contact with each one it would touch.
        let free_fall = &self.free_fall;
        let mut raised = f64::NEG_INFINITY;
        for (k, q) in self.packing.positions.iter().enumerate() {
            if k == i {
                continue;
            }
            let qy = free_fall.as_ref().map_or(q.y, |ff| ff.height_now(k, q.y));
            let d = ri + super::radius_in::<S>(&self.packing.radii, k);
            let dx = (q.x - x).abs();
            if dx < d && qy + d > y {
                raised = raised.max(qy + (d * d - dx * dx).sqrt());
            }
        }
        if raised > f64::NEG_INFINITY {
            // Strictly above the contact: half a diameter of air.
            y = y.max(raised + 0.5);
        }
        let to = Point::new(x, y);
        self.packing.positions[i] = to;
        self.grid.update(i as u32, &to);
        self.replace_supports(i, Support::None, Support::None);
        // A new journey: the cap on moves counts from here.
        self.moves_of[i] = 0;
        self.woken.push(i as u32);
        if self.exited.len() as u64 >= stop_after {
            if let Some(r) = self.reinsertion.as_mut() {
                r.closed = true;
            }
            self.openings.clear();
        }
    }
}
