//! The open rules of the dynamics and the checks of their values.
//!
//! The paper leaves several rules open; each is an enum here, named in one place (the
//! names below are the ones Python and TOML files use), and `docs/reference/model.md` states
//! each choice, its alternatives and the measurement that decided the default. The
//! checks of the numbers the rules take (a step, the tap's expansion origin, the count
//! of Monte Carlo loops) and of the one forbidden combination (the fast kernel with the
//! random move order) live here too, so that [`crate::Model`], the kernel's and the
//! tap's parameters and the Python converter all call the same code.
//!
//! This module is a leaf: it depends on [`crate::error`] and on the constant
//! [`ZERO_MOVE`] only (defined in `geometry/tolerance.rs`, which depends on nothing
//! but `math.rs`), and [`crate::model`], [`crate::kernel`] and [`crate::tap`](mod@crate::tap) import
//! it, never the other way round.

use std::fmt::Display;

use crate::error::{Error, Result};
use crate::geometry::ZERO_MOVE;

/// What every rule enum has, for converters that treat every rule field alike (the
/// Python binding reads and writes a model's rules by name through
/// [`crate::Model::rule_fields_mut`]).
pub trait RuleField {
    /// The model field this rule is.
    fn field(&self) -> &'static str;
    /// The names of the variants, in declaration order.
    fn choices(&self) -> &'static [&'static str];
    /// The name of this value.
    fn name(&self) -> &'static str;
    /// Sets this value to the variant called `name` ([`Error::InvalidParameter`] naming
    /// the field and the allowed names if there is none).
    fn set_name(&mut self, name: &str) -> Result<()>;
}

/// Defines a rule enum with the name of each variant, parsed and printed in one place.
macro_rules! rule_enum {
    (
        $(#[$meta:meta])*
        $name:ident, $field:literal {
            $( $(#[$vmeta:meta])* $variant:ident = $text:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $name {
            $( $(#[$vmeta])* $variant, )+
        }

        impl $name {
            /// The model field this rule is.
            pub const FIELD: &'static str = $field;
            /// The names of the variants, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($text),+];

            /// The variant's name.
            pub fn name(self) -> &'static str {
                match self { $( $name::$variant => $text, )+ }
            }

            /// The variant called `name`; an unknown name is [`Error::InvalidParameter`]
            /// naming the field and the allowed names.
            pub fn parse(name: &str) -> Result<$name> {
                match name {
                    $( $text => Ok($name::$variant), )+
                    other => Err(Error::InvalidParameter(format!(
                        "{} must be one of {:?}, got {other:?}", $field, Self::NAMES
                    ))),
                }
            }
        }

        impl std::str::FromStr for $name {
            type Err = Error;
            fn from_str(s: &str) -> Result<$name> {
                $name::parse(s)
            }
        }

        impl RuleField for $name {
            fn field(&self) -> &'static str {
                $field
            }
            fn choices(&self) -> &'static [&'static str] {
                Self::NAMES
            }
            fn name(&self) -> &'static str {
                $name::name(*self)
            }
            fn set_name(&mut self, name: &str) -> Result<()> {
                *self = $name::parse(name)?;
                Ok(())
            }
        }
    };
}

rule_enum! {
    /// Which kernel runs the deposition dynamics (`docs/reference/model.md`, "Fast kernel").
    Kernel, "kernel" {
        /// Every unstable disk moves δ per sweep: the straightforward reading of the
        /// paper, bit-identical to the Python reference kernel.
        Plain = "plain",
        /// As [`Kernel::Plain`], but disks in free fall far from everything are
        /// advanced to the sweep where they may next meet something in one step
        /// ([`crate::kernel::fast`]). Requires [`MoveOrder::Sweeps`]
        /// ([`check_kernel_order`]).
        Fast = "fast",
    }
}

rule_enum! {
    /// In which order unstable disks move.
    MoveOrder, "move_order" {
        /// Sweeps: every unstable disk moves once per sweep, in a shuffled order; disks
        /// made unstable join the next sweep. All moving disks advance δ per sweep.
        Sweeps = "sweeps",
        /// One disk at a time, drawn uniformly (with replacement) among the unstable disks.
        RandomPick = "random",
    }
}

rule_enum! {
    /// What a disk does when one of its two supports moves away.
    SupportLoss, "support_loss" {
        /// It keeps the other support as its first support (and rolls on it), unless
        /// that support is a wall or not below its centre.
        KeepOther = "keep",
        /// It loses both supports and falls.
        Fall = "fall",
    }
}

rule_enum! {
    /// What the paper's "roll of arc-length δ" measures.
    RollArc, "roll_arc" {
        /// An arc δ of the rolling centre's path (radius one diameter): the centre
        /// turns by δ about the pivot.
        Centre = "centre",
        /// An arc δ on the support's surface (radius half a diameter), the contact
        /// point's path: the centre turns by 2δ.
        Contact = "contact",
    }
}

rule_enum! {
    /// The order of the disks within a Monte Carlo loop of the tap.
    McOrder, "mc_order" {
        /// Increasing index in every loop.
        Index = "index",
        /// A fresh random permutation of the disks in every loop.
        Shuffled = "shuffled",
    }
}

rule_enum! {
    /// The distribution of a Monte Carlo displacement of the tap, `s = A − 1`.
    McStep, "mc_step" {
        /// The paper's words: a length uniform in `(0, s)`, in a uniform direction.
        Length = "length",
        /// Uniform in the disk of radius `s` (length `s √u`).
        Area = "area",
        /// `Δx` and `Δy` each uniform in `(−s, s)`.
        Axes = "axes",
    }
}

rule_enum! {
    /// When a disk falling through the opening leaves the box (`docs/reference/model.md`,
    /// "Discharge").
    ExitRule, "exit_rule" {
        /// As its fall over the opening reaches the base level (centre at y = 0.5): it
        /// is taken out at once, and the disks it held lose it.
        AtBase = "at_base",
        /// It falls on vertically through the opening, δ per move, an obstacle to the
        /// disks around it but a support to none, and leaves once it is wholly below
        /// the base (centre at y <= -0.5).
        FallThrough = "fall_through",
    }
}

/// The most Monte Carlo loops a tap may make: far beyond any reading of the paper's
/// "about 20", and small enough that a tap of a few thousand disks stays seconds long.
pub const MAX_MC_LOOPS: u32 = 100_000;

/// Checks a step length (the field `name`: `delta`, `discharge_delta`): finite and at
/// least [`ZERO_MOVE`]. A shorter step is a zero-length move by the model's own rule (a
/// contact within it is gained without a displacement), so the dynamics would treat
/// every free fall and every contact differently; and a fall of one diameter would take
/// more than 10^12 moves (`docs/reference/limits.md`). The scene's float resolution is checked when
/// a deposition starts ([`crate::kernel::check_resolution`]).
pub fn check_step(name: &str, delta: f64) -> Result<()> {
    if !delta.is_finite() || delta < ZERO_MOVE {
        return Err(Error::InvalidParameter(format!(
            "{name} must be a finite number >= {ZERO_MOVE:e} (ZERO_MOVE: a shorter move is a zero-length move), got {delta:e}"
        )));
    }
    Ok(())
}

/// Checks the height the tap's expansion is measured from: in `[0, 0.5]` (from the base
/// to the centres of the bottom layer).
pub fn check_scale_from(scale_from: f64) -> Result<()> {
    if !(0.0..=0.5).contains(&scale_from) {
        return Err(Error::InvalidParameter(format!("scale_from must be in [0, 0.5], got {scale_from}")));
    }
    Ok(())
}

/// Checks a count of Monte Carlo loops, in `[0, MAX_MC_LOOPS]`, and returns it as the
/// model stores it. It takes any `i128` so that a converter can pass the integer it read
/// (a negative one, or one beyond `u32`) and get this check's error.
pub fn check_mc_loops(loops: i128) -> Result<u32> {
    u32::try_from(loops).ok().filter(|&n| n <= MAX_MC_LOOPS).ok_or_else(|| mc_loops_error(loops))
}

/// The error of a count of Monte Carlo loops out of range, showing `got` as the caller
/// read it ([`check_mc_loops`]; a converter uses it directly for an integer beyond
/// `i128`).
pub fn mc_loops_error(got: impl Display) -> Error {
    Error::InvalidParameter(format!("mc_loops must be in [0, {MAX_MC_LOOPS}], got {got}"))
}

/// Checks the one forbidden combination of rules: the fast kernel's lazy falls rely on
/// every falling disk moving δ per sweep, so it needs [`MoveOrder::Sweeps`].
pub fn check_kernel_order(kernel: Kernel, move_order: MoveOrder) -> Result<()> {
    if kernel == Kernel::Fast && move_order == MoveOrder::RandomPick {
        return Err(Error::InvalidParameter(
            "kernel='fast' needs move_order='sweeps' (its lazy falls rely on every falling disk moving delta per \
             sweep); use kernel='plain' with move_order='random'"
                .into(),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for name in Kernel::NAMES {
            assert_eq!(Kernel::parse(name).unwrap().name(), *name);
        }
        for name in McStep::NAMES {
            assert_eq!(name.parse::<McStep>().unwrap().name(), *name);
        }
        let err = RollArc::parse("edge").unwrap_err().to_string();
        assert!(err.contains("roll_arc") && err.contains("centre") && err.contains("contact"), "{err}");
        let mut rule = RollArc::Centre;
        rule.set_name("contact").unwrap();
        assert_eq!((rule, RuleField::name(&rule), rule.field()), (RollArc::Contact, "contact", "roll_arc"));
        assert!(rule.set_name("edge").is_err() && rule == RollArc::Contact);
    }

    #[test]
    fn checks_name_the_field_and_refuse_what_they_should() {
        for bad in [0.0, -1.0, 1e-13, f64::NAN, f64::INFINITY] {
            let err = check_step("discharge_delta", bad).unwrap_err().to_string();
            assert!(err.starts_with("discharge_delta must be") && err.contains("ZERO_MOVE"), "{err}");
        }
        check_step("delta", ZERO_MOVE).unwrap();
        for bad in [-0.1, 0.6, f64::NAN] {
            assert!(check_scale_from(bad).unwrap_err().to_string().contains("scale_from"));
        }
        check_scale_from(0.5).unwrap();
        assert_eq!(check_mc_loops(i128::from(MAX_MC_LOOPS)), Ok(MAX_MC_LOOPS));
        assert_eq!(check_mc_loops(0), Ok(0));
        for bad in [-1, i128::from(MAX_MC_LOOPS) + 1, 1 << 32, i128::MAX] {
            let err = check_mc_loops(bad).unwrap_err().to_string();
            assert!(err.contains("mc_loops") && err.ends_with(&format!("got {bad}")), "{err}");
        }
        assert!(
            check_kernel_order(Kernel::Fast, MoveOrder::RandomPick).unwrap_err().to_string().contains("move_order")
        );
        check_kernel_order(Kernel::Plain, MoveOrder::RandomPick).unwrap();
        check_kernel_order(Kernel::Fast, MoveOrder::Sweeps).unwrap();
    }
}
