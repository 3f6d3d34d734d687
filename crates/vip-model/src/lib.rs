//! # vip-model
//!
//! A `no_std`, heap-free plant model of a satellite whose control moment gyros sit on
//! a Stewart vibration isolation platform (VIP), with fractured and stuck struts.
//!
//! ```text
//!   plant        Plant: state + time + failure schedule; step() (RK4, sub-steps at onsets)
//!     |
//!   dynamics     Newton-Euler of bus and up platform, M v' + J^T lambda = Q
//!     |          (contact: joint angular limits, up-platform-to-bus clearance)
//!     |      \
//!   strut     constraint     force law, end stops, joint friction, two-piece inertia |
//!     |                      stuck-strut constraint, Baumgarte, sticking impact
//!   kinematics   strut vectors, lengths, rates, directions, Jacobian rows
//!     |
//!   state, mass, integrator, failure, config (validated, fixed-size), consts
//! ```
//!
//! SI units; frames `e` (inertial), `d` (bus), `u` (up platform system). The
//! equations, with signs and the choices made, are in `docs/model.md`.
//!
//! Nothing here allocates or reads a clock. Errors are small `Copy` enums.
#![no_std]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic))]

pub mod cmg;
pub mod cmg_failure;
pub mod config;
pub mod constraint;
pub mod consts;
pub mod contact;
pub mod dynamics;
pub mod environment;
pub mod failure;
pub mod integrator;
pub mod kinematics;
mod lanes;
pub mod linearise;
pub mod mass;
pub mod plant;
pub mod rng;
pub mod sensors;
pub mod state;
pub mod strut;
mod ziggurat;

pub use config::VipConfig;
pub use dynamics::{Evaluation, Inputs, PlantModel, StrutOutput};
pub use environment::Environment;
pub use failure::{Failure, FailureKind, StrutStatus};
pub use plant::{Plant, StepError};
pub use state::PlantState;
pub use strut::StrutModel;
