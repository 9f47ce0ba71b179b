//! granjam: the Manna–Khakhar pseudo-dynamics of massless, perfectly inelastic,
//! non-slipping hard disks in a flat-bottomed box (Uñac, Vidales & Pugnaloni).
//!
//! Units: the disk diameter is 1 (among disks of several sizes, each has its radius,
//! [`Packing::radii`]; a mixture's small disks have diameter 1). The box has a flat base at `y = 0` and walls at
//! `x = 0` and `x = width`; a centre is inside the box when `0.5 <= x <= width - 0.5`
//! and `y >= 0.5`. A scene may hold fixed bodies in the box ([`FixedBodies`]): circular
//! obstacles and wall segments at any angle (a hopper's inclined walls), and several
//! openings in its base ([`Scene`]).
//!
//! The core is free of Python: the PyO3 bindings live in [`python`] behind the
//! `python` cargo feature, so `cargo test` and `cargo bench` need no interpreter.
//! Every rule the model implements is stated in `docs/reference/model.md`.
#![warn(missing_docs)]

pub mod arches;
pub mod bodies;
pub(crate) mod closed_regions;
pub mod contact;
pub mod discharge;
pub mod ensemble;
pub mod error;
pub mod geometry;
pub mod grid;
pub mod initial;
pub mod interrupt;
pub mod kernel;
pub mod limits;
pub mod math;
pub mod model;
pub mod obstacle;
pub mod opening;
pub mod packing;
pub mod packing_fraction;
pub mod polygon;
pub mod protocol;
pub mod rng;
pub mod rules;
pub mod scene;
pub mod streams;
pub mod support;
pub mod tap;
pub mod threads;
pub mod wall;

#[cfg(feature = "python")]
pub mod python;

pub use arches::{Arch, find_arches};
pub use bodies::{FixedBodies, MAX_OBSTACLES, MAX_WALLS};
pub use discharge::{Blocking, DischargeOptions, DischargeResult, discharge, discharge_all, discharge_groups};
pub use error::{Error, Result};
pub use initial::random_initial;
pub use interrupt::{Interrupt, NeverInterrupt, Poller};
pub use kernel::{DepositParams, DepositStats, Recirculation, Rules, deposit};
pub use limits::{MAX_DISKS, MAX_WIDTH};
pub use math::{Point, Real, Vector};
pub use model::Model;
pub use obstacle::{MAX_OBSTACLE_RADIUS, Obstacle};
pub use opening::Opening;
pub use packing::{MAX_SIZE_RATIO, MIN_DIAMETER, Packing, UNIT_RADIUS};
pub use polygon::{MAX_POLYGON_VERTICES, Polygon};
pub use protocol::Protocol;
pub use rng::Rng;
pub use rules::{ExitRule, Kernel, McOrder, McStep, MoveOrder, RollArc, SupportLoss};
pub use scene::Scene;
pub use streams::{BatchStreams, DischargeStreams, discharge_stream};
pub use support::Support;
pub use tap::{TapParams, TapStats, tap};
pub use wall::Wall;
