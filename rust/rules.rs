//! The rule choices the paper leaves open, as explicit options (`docs/model.md`).
//! The defaults are granjam's reading of the paper.

/// In which order unstable disks move.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MoveOrder {
    /// Sweeps: every unstable disk moves once per sweep, in a shuffled order; disks
    /// made unstable join the next sweep. All moving disks advance δ per sweep.
    #[default]
    Sweeps,
    /// One disk at a time, drawn uniformly (with replacement) among the unstable disks.
    RandomPick,
}

/// What a disk does when one of its two supports moves away.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SupportLoss {
    /// It keeps the other support as its first support (and rolls on it), unless that
    /// support is a wall or not below its centre.
    #[default]
    KeepOther,
    /// It loses both supports and falls.
    Fall,
}

/// The open rule choices of the deposition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Rules {
    /// Move order.
    pub move_order: MoveOrder,
    /// Support loss.
    pub support_loss: SupportLoss,
}
