//! A way for a long computation to be stopped from outside (Ctrl-C in Python)
//! without the core knowing about Python.

/// Polled every few thousand moves by long computations.
pub trait Interrupt: Sync {
    /// True when the computation should stop with [`crate::Error::Interrupted`].
    fn interrupted(&self) -> bool;
}

/// An [`Interrupt`] that never fires.
#[derive(Clone, Copy, Debug, Default)]
pub struct NeverInterrupt;

impl Interrupt for NeverInterrupt {
    fn interrupted(&self) -> bool {
        false
    }
}

impl<F: Fn() -> bool + Sync> Interrupt for F {
    fn interrupted(&self) -> bool {
        self()
    }
}
