//! A way for a long computation to be stopped from outside (Ctrl-C in Python)
//! without the core knowing about Python.
//!
//! Every long loop of the core polls through a [`Poller`], which counts units of work
//! (a move, a lazy disk woken, a Monte Carlo displacement, a placement attempt, ...) and
//! asks the [`Interrupt`] every [`POLL_WORK`] units. Counting work, not moves, matters:
//! the fast kernel's lazy falls and the sweeps that only wake and re-start lazy disks
//! make no counted move, so a poll tied to the move count could wait for seconds.

use crate::error::{Error, Result};

/// Polled by long computations, through a [`Poller`], every [`POLL_WORK`] units of work.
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

/// Units of work between two polls. A unit costs from about 10 ns (a rejected placement
/// attempt) to a few hundred (a roll among many neighbours), so a poll comes every few
/// hundred microseconds at most; a poll (a virtual call and a relaxed atomic load in the
/// Python bindings) costs a few nanoseconds, well under 0.1 % of the work between two.
pub const POLL_WORK: u64 = 4096;

/// Counts units of work and polls an [`Interrupt`] every [`POLL_WORK`] of them.
pub struct Poller<'a> {
    interrupt: &'a dyn Interrupt,
    /// Units left before the next poll.
    countdown: u64,
}

impl<'a> Poller<'a> {
    /// A poller of `interrupt`; the first poll comes after [`POLL_WORK`] units.
    pub fn new(interrupt: &'a dyn Interrupt) -> Poller<'a> {
        Poller { interrupt, countdown: POLL_WORK }
    }

    /// Records `units` of work done; every [`POLL_WORK`] units, [`Error::Interrupted`]
    /// if the interrupt has fired.
    #[inline]
    pub fn work(&mut self, units: u64) -> Result<()> {
        if units < self.countdown {
            self.countdown -= units;
            return Ok(());
        }
        self.countdown = POLL_WORK;
        self.poll()
    }

    /// Polls now: [`Error::Interrupted`] if the interrupt has fired.
    pub fn poll(&self) -> Result<()> {
        if self.interrupt.interrupted() { Err(Error::Interrupted) } else { Ok(()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU64, Ordering};

    #[test]
    fn polls_once_per_poll_work_units() {
        let polls = AtomicU64::new(0);
        let counting = || {
            polls.fetch_add(1, Ordering::Relaxed);
            false
        };
        let mut poller = Poller::new(&counting);
        for _ in 0..10 * POLL_WORK {
            poller.work(1).unwrap();
        }
        assert_eq!(polls.load(Ordering::Relaxed), 10);
        // A big batch of work polls at once.
        poller.work(3 * POLL_WORK).unwrap();
        assert_eq!(polls.load(Ordering::Relaxed), 11);
    }

    #[test]
    fn reports_an_interrupt() {
        let fired = || true;
        let mut poller = Poller::new(&fired);
        let outcome: Result<()> = (0..2 * POLL_WORK).try_for_each(|_| poller.work(1));
        assert_eq!(outcome, Err(Error::Interrupted));
    }
}
