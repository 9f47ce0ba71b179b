//! The tapping protocol of a steady-state run: how many disks, how many taps, which
//! packings are saved, how many independent chains and from which seed.
//!
//! [`Protocol::default`] is the paper's protocol and the one source of the defaults:
//! the Python `granjam.Protocol` reads them from here, and [`Protocol::check`] is the
//! one place its rules are checked.

use crate::error::{Error, Result};
use crate::initial::MAX_INITIAL_PACKING;
use crate::packing::check_disk_count;

/// Most independent chains in one protocol (2^16): each is a task of its own, listed
/// before any runs.
pub const MAX_REPLICAS: u32 = 1 << 16;

/// Largest seed of a protocol, 2^63 - 1: studies store it in signed 64-bit columns.
pub const MAX_STUDY_SEED: u64 = i64::MAX as u64;

/// A tapping protocol (`granjam.Protocol` in Python).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Protocol {
    /// Number of disks.
    pub n: usize,
    /// Taps before saving starts.
    pub equilibration_taps: u32,
    /// Taps during which every `save_every`-th packing is saved (at least one).
    pub production_taps: u32,
    /// Saving period in production, in `[1, production_taps]`.
    pub save_every: u32,
    /// Independent chains (replica `r` draws from stream `r` of `seed`).
    pub replicas: u32,
    /// Seed of the chains' random streams.
    pub seed: u64,
    /// Area fraction of the random placement each chain starts from, in `(0, 0.5]`.
    pub initial_packing: f64,
    /// Margin of the bulk window of the packing fraction, in diameters (`>= 0`).
    pub margin: f64,
}

impl Default for Protocol {
    /// The paper's protocol: 1500 disks, 1000 taps of equilibration, 5000 of production
    /// with every 10th packing saved (500 packings), one chain.
    fn default() -> Protocol {
        Protocol {
            n: 1500,
            equilibration_taps: 1000,
            production_taps: 5000,
            save_every: 10,
            replicas: 1,
            seed: 0,
            initial_packing: 0.35,
            margin: 2.0,
        }
    }
}

impl Protocol {
    /// The names of the fields, in the order `granjam.Protocol` lists them.
    pub const FIELDS: &'static [&'static str] =
        &["n", "equilibration_taps", "production_taps", "save_every", "replicas", "seed", "initial_packing", "margin"];

    /// Checks the protocol; the error names the field.
    pub fn check(&self) -> Result<()> {
        check_disk_count(self.n)?;
        if self.production_taps == 0 {
            return Err(Error::InvalidParameter("production_taps must be >= 1".into()));
        }
        if self.save_every == 0 || self.save_every > self.production_taps {
            return Err(Error::InvalidParameter(format!(
                "save_every must be in [1, production_taps={}], got {}",
                self.production_taps, self.save_every
            )));
        }
        if self.equilibration_taps.checked_add(self.production_taps).is_none() {
            return Err(Error::InvalidParameter(format!(
                "equilibration_taps + production_taps must be at most {}, got {} + {}",
                u32::MAX,
                self.equilibration_taps,
                self.production_taps
            )));
        }
        if self.replicas == 0 || self.replicas > MAX_REPLICAS {
            return Err(Error::InvalidParameter(format!(
                "replicas must be in [1, {MAX_REPLICAS}], got {}",
                self.replicas
            )));
        }
        if self.seed > MAX_STUDY_SEED {
            return Err(Error::InvalidParameter(format!(
                "seed must be below 2^63 (a study stores it as a signed 64-bit integer), got {}",
                self.seed
            )));
        }
        if !(self.initial_packing > 0.0 && self.initial_packing <= MAX_INITIAL_PACKING) {
            return Err(Error::InvalidParameter(format!(
                "initial_packing must be in (0, {MAX_INITIAL_PACKING}], got {}",
                self.initial_packing
            )));
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(Error::InvalidParameter(format!("margin must be a finite number >= 0, got {}", self.margin)));
        }
        Ok(())
    }

    /// Taps of a chain after its initial deposit.
    pub fn total_taps(&self) -> u32 {
        self.equilibration_taps + self.production_taps
    }

    /// Packings each chain saves.
    pub fn saves_per_replica(&self) -> u32 {
        self.production_taps / self.save_every
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_the_papers_and_checks() {
        let p = Protocol::default();
        p.check().unwrap();
        assert_eq!((p.n, p.total_taps(), p.saves_per_replica()), (1500, 6000, 500));
    }

    #[test]
    fn bad_fields_are_refused_by_name() {
        type Change = fn(&mut Protocol);
        let cases: [(Change, &str); 6] = [
            (|p| p.production_taps = 0, "production_taps"),
            (|p| p.save_every = 5001, "save_every"),
            (|p| p.save_every = 0, "save_every"),
            (|p| p.replicas = 0, "replicas"),
            (|p| p.initial_packing = 0.6, "initial_packing"),
            (|p| p.margin = f64::NAN, "margin"),
        ];
        for (change, field) in cases {
            let mut p = Protocol::default();
            change(&mut p);
            let message = p.check().unwrap_err().to_string();
            assert!(message.contains(field), "{message}");
        }
    }
}
