//! The model: every rule and numerical choice of the dynamics, as one value.
//!
//! The rules are enums of [`crate::rules`], which also checks their values;
//! `docs/reference/model.md` states each choice, its alternatives and the measurement that
//! decided the default. [`Model::default`] is the one source of the defaults: the
//! Python `granjam.Model` reads them from here, and the kernel's and the tap's
//! parameters ([`DepositParams`], [`TapParams`]) are made from a model
//! ([`Model::deposit_params`], [`Model::discharge_params`], [`Model::tap_params`]).

use crate::error::Result;
use crate::kernel::{DepositParams, Rules};
use crate::rules::{
    ExitRule, Kernel, McOrder, McStep, MoveOrder, RollArc, RuleField, SupportLoss, check_kernel_order, check_mc_loops,
    check_scale_from, check_step,
};
use crate::tap::TapParams;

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
    /// Checks every field and their combinations (each check is one of
    /// [`crate::rules`]).
    pub fn check(&self) -> Result<()> {
        check_step("delta", self.delta)?;
        if let Some(d) = self.discharge_delta {
            check_step("discharge_delta", d)?;
        }
        check_scale_from(self.scale_from)?;
        check_mc_loops(self.mc_loops.into())?;
        check_kernel_order(self.kernel, self.move_order)
    }

    /// The rule fields, in declaration order, for converters that treat every rule alike
    /// (the Python binding reads, writes and lists them by name). The one list of the
    /// rule fields outside the struct itself.
    pub fn rule_fields_mut(&mut self) -> impl Iterator<Item = &mut dyn RuleField> {
        [
            &mut self.kernel as &mut dyn RuleField,
            &mut self.move_order,
            &mut self.support_loss,
            &mut self.roll_arc,
            &mut self.exit_rule,
            &mut self.mc_order,
            &mut self.mc_step,
        ]
        .into_iter()
    }

    /// The step of discharges.
    pub fn discharge_step(&self) -> f64 {
        self.discharge_delta.unwrap_or(self.delta)
    }

    /// The deposition rules and kernel at step `delta`.
    fn params_at(&self, delta: f64) -> Result<DepositParams> {
        self.check()?;
        let params = DepositParams {
            delta,
            max_moves_per_disk: None,
            rules: Rules {
                move_order: self.move_order,
                support_loss: self.support_loss,
                roll_arc: self.roll_arc,
                exit_rule: self.exit_rule,
            },
            kernel: self.kernel,
        };
        params.check()?;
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

    /// The parameters of a tap of expansion factor `amplitude` (`A = 1 + Γ²`).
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rules::MAX_MC_LOOPS;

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
    fn rule_fields_are_listed_once_each_and_set_the_model() {
        let mut m = Model::default();
        for rule in m.rule_fields_mut() {
            rule.set_name(rule.choices()[1]).unwrap();
        }
        let fields: Vec<&str> = m.rule_fields_mut().map(|rule| rule.field()).collect();
        let mut distinct = fields.clone();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(distinct.len(), fields.len(), "{fields:?}");
        assert_eq!((m.kernel, m.roll_arc, m.mc_step), (Kernel::Fast, RollArc::Contact, McStep::Area));
        assert_eq!((m.move_order, m.exit_rule), (MoveOrder::RandomPick, ExitRule::FallThrough));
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
