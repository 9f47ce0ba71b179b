//! The model: every rule and numerical choice of the dynamics, as one value.
//!
//! The paper leaves several rules open; each is an enum here, named in one place (the
//! names below are the ones Python and TOML files use), and `docs/model.md` states
//! each choice, its alternatives and the measurement that decided the default.
//! [`Model::default`] is the one source of the defaults: the Python `granjam.Model`
//! reads them from here.

use crate::error::{Error, Result};
use crate::geometry::ZERO_MOVE;
use crate::kernel::DepositParams;
use crate::tap::TapParams;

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
    };
}

rule_enum! {
    /// Which kernel runs the deposition dynamics (`docs/model.md`, "Fast kernel").
    Kernel, "kernel" {
        /// Every unstable disk moves δ per sweep: the straightforward reading of the
        /// paper, bit-identical to the Python reference kernel.
        Plain = "plain",
        /// As [`Kernel::Plain`], but disks in free fall far from everything are
        /// advanced to the sweep where they may next meet something in one step
        /// ([`crate::kernel::fast`]). Requires [`MoveOrder::Sweeps`].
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
    /// When a disk falling through the opening leaves the box (`docs/model.md`,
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

/// Every rule and numerical choice of the dynamics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Model {
    /// Length of a fall step and arc length of a roll step, in diameters.
    pub delta: f64,
    /// The step of discharges; `None` uses [`Model::delta`].
    pub discharge_delta: Option<f64>,
    /// The kernel.
    pub kernel: Kernel,
    /// The move order.
    pub move_order: MoveOrder,
    /// What a disk does when it loses a support.
    pub support_loss: SupportLoss,
    /// What an arc δ of a roll measures.
    pub roll_arc: RollArc,
    /// When a disk falling through the opening leaves the box.
    pub exit_rule: ExitRule,
    /// Height the tap's expansion is measured from: `y -> scale_from + A (y - scale_from)`.
    pub scale_from: f64,
    /// Monte Carlo loops of a tap (the paper: "about 20").
    pub mc_loops: u32,
    /// Order of the disks in a Monte Carlo loop.
    pub mc_order: McOrder,
    /// Distribution of a Monte Carlo displacement.
    pub mc_step: McStep,
}

/// The most Monte Carlo loops a tap may make: far beyond any reading of the paper's
/// "about 20", and small enough that a tap of a few thousand disks stays seconds long.
pub const MAX_MC_LOOPS: u32 = 100_000;

impl Default for Model {
    /// granjam's natural reading of the paper (the `"natural"` preset), with the fast kernel.
    fn default() -> Model {
        Model {
            delta: 0.0062,
            discharge_delta: None,
            kernel: Kernel::Fast,
            move_order: MoveOrder::Sweeps,
            support_loss: SupportLoss::KeepOther,
            roll_arc: RollArc::Centre,
            exit_rule: ExitRule::AtBase,
            scale_from: 0.0,
            mc_loops: 20,
            mc_order: McOrder::Index,
            mc_step: McStep::Length,
        }
    }
}

impl Model {
    /// Checks every field and their combinations.
    pub fn check(&self) -> Result<()> {
        check_step("delta", self.delta)?;
        if let Some(d) = self.discharge_delta {
            check_step("discharge_delta", d)?;
        }
        check_tap_rules(self.scale_from, self.mc_loops)?;
        if self.kernel == Kernel::Fast && self.move_order == MoveOrder::RandomPick {
            return Err(Error::InvalidParameter(
                "kernel='fast' needs move_order='sweeps' (its lazy falls rely on every falling disk moving delta per \
                 sweep); use kernel='plain' with move_order='random'"
                    .into(),
            ));
        }
        Ok(())
    }

    /// The step of discharges.
    pub fn discharge_step(&self) -> f64 {
        self.discharge_delta.unwrap_or(self.delta)
    }

    /// The deposition rules and kernel at step `delta`.
    fn params_at(&self, delta: f64) -> Result<DepositParams> {
        self.check()?;
        let mut params = DepositParams::new(delta)?;
        params.kernel = self.kernel;
        params.rules = crate::kernel::Rules {
            move_order: self.move_order,
            support_loss: self.support_loss,
            roll_arc: self.roll_arc,
            exit_rule: self.exit_rule,
        };
        Ok(params)
    }

    /// The parameters of a deposition (and of the deposition after a tap).
    pub fn deposit_params(&self) -> Result<DepositParams> {
        self.params_at(self.delta)
    }

    /// The parameters of a discharge's flow (at [`Model::discharge_step`]).
    pub fn discharge_params(&self) -> Result<DepositParams> {
        self.params_at(self.discharge_step())
    }

    /// The parameters of a tap of expansion factor `amplitude`.
    pub fn tap_params(&self, amplitude: f64) -> Result<TapParams> {
        let params = TapParams {
            amplitude,
            mc_loops: self.mc_loops,
            mc_order: self.mc_order,
            mc_step: self.mc_step,
            scale_from: self.scale_from,
            deposit: self.deposit_params()?,
        };
        params.check()?;
        Ok(params)
    }
}

/// Checks the tap's rules: the expansion origin in `[0, 0.5]` and at most
/// [`MAX_MC_LOOPS`] Monte Carlo loops (shared by [`Model::check`] and
/// [`TapParams::check`]).
pub fn check_tap_rules(scale_from: f64, mc_loops: u32) -> Result<()> {
    if !(0.0..=0.5).contains(&scale_from) {
        return Err(Error::InvalidParameter(format!("scale_from must be in [0, 0.5], got {scale_from}")));
    }
    if mc_loops > MAX_MC_LOOPS {
        return Err(Error::InvalidParameter(format!("mc_loops must be in [0, {MAX_MC_LOOPS}], got {mc_loops}")));
    }
    Ok(())
}

/// A step must be finite and at least [`ZERO_MOVE`] (`docs/limits.md`: a shorter move is
/// a zero-length move by the model's own rule); the scene's float resolution is checked
/// when a deposition starts ([`crate::kernel::check_resolution`]).
fn check_step(name: &str, delta: f64) -> Result<()> {
    if !delta.is_finite() || delta < ZERO_MOVE {
        return Err(Error::InvalidParameter(format!(
            "{name} must be a finite number >= {ZERO_MOVE:e} (ZERO_MOVE: a shorter move is a zero-length move), got {delta:e}"
        )));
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
    }

    #[test]
    fn default_checks_and_bad_values_do_not() {
        Model::default().check().unwrap();
        let bad = [
            Model { delta: 0.0, ..Model::default() },
            Model { discharge_delta: Some(f64::NAN), ..Model::default() },
            Model { scale_from: 0.6, ..Model::default() },
            Model { mc_loops: MAX_MC_LOOPS + 1, ..Model::default() },
            Model { move_order: MoveOrder::RandomPick, ..Model::default() },
        ];
        for m in bad {
            assert!(m.check().is_err(), "{m:?}");
        }
        let m = Model { move_order: MoveOrder::RandomPick, kernel: Kernel::Plain, ..Model::default() };
        assert_eq!(m.deposit_params().unwrap().rules.move_order, MoveOrder::RandomPick);
    }

    #[test]
    fn discharge_step_defaults_to_delta() {
        let m = Model { delta: 0.01, ..Model::default() };
        assert_eq!(m.discharge_params().unwrap().delta, 0.01);
        let m = Model { discharge_delta: Some(0.05), ..m };
        assert_eq!(m.discharge_params().unwrap().delta, 0.05);
        assert_eq!(m.deposit_params().unwrap().delta, 0.01);
    }
}
