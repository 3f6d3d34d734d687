//! # vip-fsw
//!
//! Flight software of the satellite whose four single-gimbal CMGs sit on a Stewart
//! vibration isolation platform: `no_std`, heap-free, panic-free, generic over the float
//! (`f32` on the Cortex-M4F, `f64` on the host; see the `*F32`/`*F64` aliases).
//!
//! ```text
//!   controller   BaselineController::step(&SensorFrame) -> ActuatorCommand, at the base rate
//!     |     \      schedule by tick division; PD on the quaternion error every N ticks
//!     |      \
//!   estimator  steering     gyro propagation + star-tracker complementary filter |
//!     |          |          CMG geometry, singularity-robust inverse, rate limit
//!   frame, params (validated), consts
//!
//!   fdi          strut FDI at the base rate: force-law residual, windowed tests, dither; events
//! ```
//!
//! The fault-aware controller and the strut FDI build on these layers later; the
//! baseline controller here is fault-unaware (strut force commands are zero).
//!
//! **Contract.** Time and storage come from the caller: the step reads no clock, does no
//! I/O and never allocates (checked by `tests/fsw_alloc.rs`). No code path of this crate
//! panics on any input: `unwrap`, `expect`, `panic!` and slice indexing are denied by
//! lints below (outside unit tests), arithmetic on counters saturates, every division
//! and matrix solve is guarded, and non-finite inputs are refused, counted in telemetry
//! and answered with a finite command. Errors are small `Copy` enums. (nalgebra's own
//! internals may contain assertion paths; the calls used here satisfy them statically.)
#![no_std]
#![deny(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing))]

pub mod consts;
pub mod controller;
pub mod estimator;
pub mod events;
pub mod fault_aware;
pub mod fdi;
pub mod frame;
pub mod params;
pub mod reconfig;
pub mod steering;
#[cfg(test)]
mod test_support;

pub use controller::{AttitudeContext, BaselineController, ControllerTelemetry, PdGains};
pub use estimator::{AttitudeEstimator, EstimatorTelemetry};
pub use events::{Event, EventCode, EventLog, Severity};
pub use fault_aware::{FaultAwareController, FaultAwareError, FaultAwareParams, FaultAwareTelemetry};
pub use fdi::{FaultKind, FdiParamError, FdiParams, SensorFaultKind, StrutDecision, StrutFdi, StrutFdiParams, StrutReport};
pub use frame::{ActuatorCommand, Mode, SensorFrame};
pub use params::{CmgParams, FswParams, ParamError};
pub use reconfig::{FractureGains, ReconfigError, ReconfigTable};
pub use steering::{CmgSteering, SteeringError, SteeringOutput};

/// The baseline controller in single precision (the onboard build).
pub type BaselineControllerF32 = BaselineController<f32>;
/// The baseline controller in double precision (host analysis).
pub type BaselineControllerF64 = BaselineController<f64>;
/// Parameters in single precision.
pub type FswParamsF32 = FswParams<f32>;
/// Parameters in double precision.
pub type FswParamsF64 = FswParams<f64>;
/// A sensor frame in single precision.
pub type SensorFrameF32 = SensorFrame<f32>;
/// A sensor frame in double precision.
pub type SensorFrameF64 = SensorFrame<f64>;
/// A command in single precision.
pub type ActuatorCommandF32 = ActuatorCommand<f32>;
/// A command in double precision.
pub type ActuatorCommandF64 = ActuatorCommand<f64>;
