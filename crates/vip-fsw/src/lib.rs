//! # vip-fsw
//!
//! Flight software of the satellite whose four single-gimbal CMGs sit on a Stewart
//! vibration isolation platform: `no_std`, heap-free, panic-free, generic over the float
//! (`f32` on the Cortex-M4F, `f64` on the host; see the `*F32`/`*F64` aliases).
//!
//! ```text
//!   fault_aware   FaultAwareController::step(&SensorFrame) -> ActuatorCommand, at the base rate:
//!    |   |   \       the strut monitor every tick; on a confirmed failure the law is reshaped;
//!    |   |    \      the FDI dither on the healthy struts; submit(Command, tick) queues commands
//!    |   |   modes, commands   the mode manager (one transition table, safe mode); ground
//!    |   |                     commands, their counters, the CRC-checked parameter table
//!    |   |   reconfig      gains table per fractured strut (from the ground), mechanism hold,
//!    |   |                 the degraded torque law
//!    |  fdi ----> events   strut FDI: sensor checks, force-law residual, windowed tests,
//!    |                     isolation (fractured | stuck), dither; events into the fixed-
//!    |                     capacity log (EVENT_LOG_CAPACITY) that the caller drains
//!   controller    BaselineController: schedule by tick division; PD on the quaternion
//!    |     \       error every N ticks (its strut force commands are zero)
//!   estimator  steering    gyro propagation + star-tracker complementary filter, gated,
//!    |          |          with plausibility and staleness limits |
//!    |          |          CmgSteering: CMG geometry, singularity-robust inverse, rate limit
//!   frame, params (validated), consts (capacities, rates, tolerances)
//! ```
//!
//! A module uses only those below it. The baseline controller alone is fault-unaware;
//! the fault-aware controller wraps it with the strut FDI, the event log and the
//! reconfiguration, and is what the firmware and the host's closed loop run.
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

pub mod cmg_fdi;
pub mod commands;
pub mod consts;
pub mod controller;
pub mod estimator;
pub mod events;
pub mod fault_aware;
pub mod fdi;
pub mod frame;
pub mod gyro_fdi;
pub mod modes;
pub mod params;
pub mod reconfig;
pub mod sensor_ref;
pub mod steering;
#[cfg(test)]
mod test_support;
mod trig;

pub use cmg_fdi::{CmgFdi, CmgFdiParamError, CmgFdiParams, CmgFdiTelemetry};
pub use commands::{Command, CommandCounters, Opcode, ParamTable, Reject};
pub use controller::{AttitudeContext, BaselineController, ControllerTelemetry, PdGains};
pub use estimator::{AttitudeEstimator, EstimateStatus, EstimatorNotice, EstimatorTelemetry};
pub use events::{Event, EventCode, EventLog, Severity};
pub use fault_aware::{FaultAwareController, FaultAwareError, FaultAwareParams, FaultAwareTelemetry};
pub use fdi::{FaultKind, FdiParamError, FdiParams, SensorFaultKind, StrutDecision, StrutFdi, StrutFdiParams, StrutReport};
pub use frame::{ActuatorCommand, Mode, SensorFrame};
pub use gyro_fdi::{GyroFdi, GyroFdiParamError, GyroFdiParams, GyroFdiTelemetry};
pub use modes::{ModeManager, ModeParams, SafeCause};
pub use params::{CmgParams, EstimatorLimits, FswParams, ParamError};
pub use reconfig::{FractureGains, ReconfigError, ReconfigTable};
pub use sensor_ref::{CmgFinding, SensorFinding, SensorRef};
pub use steering::{CmgSteering, CmgUsage, SteeringError, SteeringOutput};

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
