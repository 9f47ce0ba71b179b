//! The core's error type. It has no Python in it: `python/errors.rs` maps each
//! variant to a Python exception.

use thiserror::Error;

/// Everything that can go wrong in the core.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A parameter has a value the model cannot use (the message names it).
    #[error("{0}")]
    InvalidParameter(String),
    /// A configuration handed to the core breaks an invariant of a packing
    /// (overlap, centre outside the box, a support that does not touch, ...).
    #[error("invalid packing: disk {disk}: {reason}")]
    InvalidPacking {
        /// The offending disk.
        disk: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// A disk exceeded the move cap: the dynamics did not settle. Normal inputs
    /// never reach it (the tests check this); reaching it is a bug worth reporting.
    #[error(
        "deposition did not settle: disk {disk} made {moves} moves (cap {cap}) and is still unstable at ({x}, {y})"
    )]
    Stuck {
        /// The disk that hit the cap.
        disk: usize,
        /// How many moves it made.
        moves: u64,
        /// The cap it hit.
        cap: u64,
        /// Its position when stopped.
        x: f64,
        /// Its position when stopped.
        y: f64,
    },
    /// The caller asked the computation to stop (Ctrl-C from Python).
    #[error("interrupted")]
    Interrupted,
}

/// Result with the core's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
