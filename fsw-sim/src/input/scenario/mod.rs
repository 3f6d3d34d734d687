//! Scenario files: the TOML description of one closed-loop run -> validated
//! [`Scenario`].
//!
//! ```toml
//! config = "../config/vip-reference.toml"   # relative to the scenario file
//! duration = 120.0            # s, > 0
//! step = 0.0005               # s, plant integration step
//! strut_model = "massless"    # or "two-piece"
//! controller = "baseline"     # or "fault-aware"
//! seed = 1                    # u64
//! output_rate = 100.0         # optional, Hz, default 100
//! [initial]
//! attitude_error_deg = [0.5, 0.5, 0.5]
//! rate_deg_s = [0.0, 0.0, 0.0]
//! [disturbances]
//! imbalance = true
//! sensor_noise = true
//! [slew]                      # optional
//! target_deg = [0.0, 0.0, 5.0]
//! at = 10.0
//! [fault_aware]               # optional, fault-aware controller only
//! dither = 0.25               # N, strut monitor's actuator dither (default 0.25; 0: off)
//! [[failures]]                # zero or more
//! strut = 1
//! kind = "fractured"          # fractured (eq. 2), fractured-captive, stuck, actuator-lost,
//! at = 20.0                   #   stiffness-loss, damping-loss
//! # fraction = 0.5            # the share lost: stiffness-loss and damping-loss only (required)
//! # ramp_s = 10.0             # optional linear ramp of the loss from `at`, s (degradations only)
//! [environment]               # optional; every key optional
//! orbit_altitude_km = 500.0   # circular orbit, km above a spherical Earth; or
//! # orbit_rate_rad_s = 1.1e-3 # the orbit rate (exactly one of the two)
//! orbit_phase_deg = 0.0       # argument of latitude at t = 0 (default 0)
//! external_torque_nm = [0.0, 0.0, 1e-5]     # constant, bus frame
//! periodic_torque_nm = [1e-5, 1e-5, 0.0]    # amplitude, bus frame ...
//! periodic_torque_period_s = 5677.0         # ... its period (needed with it)
//! periodic_torque_phase_deg = 0.0           # A sin(2 pi t / P + phase), default 0
//! [[sensor_faults]]           # zero or more (see `sensor_faults.rs`)
//! sensor = "load-cell-3"
//! kind = "bias"               # dead, frozen, bias, drift, noisy, dropout, spikes
//! at = 30.0
//! value = 0.05                # the kind's value; a dropout takes duration_s instead
//! [[cmg_failures]]            # zero or more (see `cmg_failures.rs`)
//! cmg = 2                     # CMG id, 1 to 4
//! kind = "gimbal-stuck"       # gimbal-stuck, gimbal-rate-bias (value rad/s), rotor-stop
//! at = 30.0                   #   (value: spin-down time constant, s, default 30)
//! [[commands]]                # zero or more, fault-aware only (see `commands.rs`)
//! at = 40.0
//! command = "fdi-reset"       # fdi-reset, fdi-inhibit, sensor-reset, sensor-inhibit, mode,
//! strut = 3                   #   dither, target, table-load; each with its own keys
//! ```
//!
//! - `initial.attitude_error_deg` is a rotation vector about the bus axes (deg): the
//!   bus starts at `q = exp(theta / 2)` relative to the target attitude;
//!   `initial.rate_deg_s` is the bus body rate, and the up platform starts with the
//!   same rigid-body motion.
//! - `slew.target_deg` is a rotation vector about the bus axes (deg) from the initial
//!   target: at `slew.at` the target attitude becomes that rotation.
//!
//! Every key is required except `output_rate`, `[slew]`, `[fault_aware]`, `[[failures]]`,
//! `[environment]`, `[[sensor_faults]]`, `[[cmg_failures]]` and `[[commands]]`; unknown
//! keys are refused. Checks, each refused with a message naming the file, the key,
//! the value (as written) and the reason, with the line and column when the key is in
//! the file:
//! - every number finite; `duration > 0`, `step > 0`, `output_rate > 0`;
//! - `strut_model` one of `massless`, `two-piece`; `controller` `baseline` or
//!   `fault-aware`; `[fault_aware]` only with the fault-aware controller, its `dither`
//!   finite, `>= 0` and within every strut's actuator force limit;
//! - `slew.at` in `[0, duration)`;
//! - each failure: a strut of the configuration (1 to n), a kind of
//!   [`vip_model::FailureKind::NAMES`], time in `[0, duration]`, at most one failure
//!   per strut; `fraction` in `(0, 1]` required for `stiffness-loss` and
//!   `damping-loss` and refused for the other kinds, `ramp_s` finite and `>= 0`, for
//!   those two kinds only (the checks of [`FailureSchedule::add`]);
//! - `step` a whole division of the flight software's base tick `1 / fdi_rate_hz`
//!   (the flight software runs every k plant steps);
//! - `output_rate` a whole division of the step rate `1 / step`;
//! - `[environment]`: every number finite; exactly one of `orbit_altitude_km` (> 0) and
//!   `orbit_rate_rad_s` (> 0) if there is an orbit, `orbit_phase_deg` only with one;
//!   `periodic_torque_nm` and `periodic_torque_period_s` (> 0) together,
//!   `periodic_torque_phase_deg` only with them. The model is `vip_model::environment`
//!   (orbit in the inertial x-y plane, gravity gradient on both bodies).
//!
//! The configuration file is read with [`load_config`](crate::input::config::load_config);
//! its error is wrapped (`config = "...": <the configuration reader's message>`). The
//! syntax and schema errors are [`TomlProblem`](crate::input::diagnostics::TomlProblem)s,
//! located by [`crate::input::diagnostics`] as the configuration reader's are. On any
//! error nothing but the error is returned.
//!
//! One check needs the linear analysis and so is not the reader's: `step` no larger
//! than the fastest dynamics allow (`analysis::step_limits`). It runs before a run
//! starts (`run::prepare`), and reports its error at the key `step` as the reader
//! would, from the places of the values the scenario keeps ([`Scenario::invalid`]).
//!
//! Files: this one holds the validated types; `read.rs` the file schema and the
//! checks; `error.rs` the errors.

mod cmg_failures;
mod commands;
mod error;
mod read;
mod sensor_faults;

use std::fmt;
use std::path::PathBuf;

use vip_model::environment::Environment;
use vip_model::failure::{Failure, FailureSchedule};
use vip_model::{StrutModel, VipConfig};

pub use self::commands::{COMMAND_NAMES, ScenarioCommand, ScheduledCommand, TableValues};
pub use self::error::{InvalidScenario, ScenarioConfigError, ScenarioError};
pub use self::read::{load_scenario, parse_scenario, parse_scenario_with_config};
use crate::input::diagnostics::Places;

/// Output rate when `output_rate` is absent, Hz.
pub const DEFAULT_OUTPUT_RATE_HZ: f64 = 100.0;

/// Relative tolerance of the "whole number of times" checks and of the step limit
/// (decimal steps such as 0.0005 s are not exact in binary).
pub const RATIO_TOLERANCE: f64 = 1e-9;

// ---------------------------------------------------------------------------
// The scenario
// ---------------------------------------------------------------------------

/// The attitude controller of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ControllerKind {
    /// The baseline attitude controller of `vip-fsw` (no fault handling).
    #[default]
    Baseline,
    /// The fault-aware controller of `vip-fsw`: strut monitor, reconfiguration.
    FaultAware,
}

impl ControllerKind {
    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Baseline => "baseline",
            ControllerKind::FaultAware => "fault-aware",
        }
    }

    /// Parses a controller name: `Ok` for an available controller, `Err` with the
    /// reason otherwise (a known but unavailable name, or an unknown one).
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "baseline" => Ok(ControllerKind::Baseline),
            "fault-aware" => Ok(ControllerKind::FaultAware),
            _ => Err("unknown controller (expected \"baseline\" or \"fault-aware\")".to_owned()),
        }
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Dither amplitude of the fault-aware controller when `[fault_aware]` is absent, N: the
/// strut monitor needs it to see a failure on a quiet platform (`docs/fdi.md`).
pub const DEFAULT_DITHER_N: f64 = 0.25;

/// Settings of the fault-aware controller (`[fault_aware]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultAwareSettings {
    /// Amplitude of the strut monitor's actuator dither, N (0: off).
    pub dither_n: f64,
    /// The sensors are noisy (`[disturbances] sensor_noise`): the monitor's flatline test
    /// is on only then (noise-free readings repeat by nature).
    pub sensor_noise: bool,
}

impl Default for FaultAwareSettings {
    fn default() -> Self {
        Self { dither_n: DEFAULT_DITHER_N, sensor_noise: true }
    }
}

/// The initial condition, relative to the target attitude.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Initial {
    /// Attitude error of the bus, rotation vector about the bus axes, deg: the bus
    /// starts at `q = exp(theta / 2)` relative to the target.
    pub attitude_error_deg: [f64; 3],
    /// Bus body rate, deg/s; the up platform starts with the same rigid-body motion.
    pub rate_deg_s: [f64; 3],
}

/// The disturbances switched on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Disturbances {
    /// Rotor static and dynamic imbalance loads.
    pub imbalance: bool,
    /// Sensor noise (star tracker, gyro, strut sensors).
    pub sensor_noise: bool,
}

/// A change of the target attitude during the run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Slew {
    /// The new target, rotation vector about the bus axes from the initial target, deg.
    pub target_deg: [f64; 3],
    /// When the target changes, s (in `[0, duration)`).
    pub at_s: f64,
}

/// `[environment]` as read: the plant's [`Environment`] and the orbit's altitude if
/// the file gives it (else the orbit is given by its rate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnvironmentSettings {
    /// `orbit_altitude_km`, as written.
    pub orbit_altitude_km: Option<f64>,
    /// The environment the plant steps with.
    pub model: Environment,
}

/// A validated scenario: everything one closed-loop run needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The scenario's name: the file stem.
    pub name: String,
    /// The scenario file.
    pub path: PathBuf,
    /// The configuration file, resolved against the scenario file's directory.
    pub config_path: PathBuf,
    /// The configuration (validated, sorted by id).
    pub config: VipConfig,
    /// Run length, s.
    pub duration_s: f64,
    /// Plant integration step, s.
    pub step_s: f64,
    /// Strut fidelity.
    pub strut_model: StrutModel,
    /// Attitude controller.
    pub controller: ControllerKind,
    /// Seed of the run's random numbers.
    pub seed: u64,
    /// Rate of the recorded output, Hz (a whole division of `1 / step_s`).
    pub output_rate_hz: f64,
    /// Initial condition.
    pub initial: Initial,
    /// Disturbances.
    pub disturbances: Disturbances,
    /// Target change, if any.
    pub slew: Option<Slew>,
    /// Strut failures, in file order (at most one per strut).
    pub failures: Vec<Failure>,
    /// Settings of the fault-aware controller.
    pub fault_aware: FaultAwareSettings,
    /// The surroundings (`[environment]`), if any: orbit, external torque on the bus.
    pub environment: Option<EnvironmentSettings>,
    /// Sensor faults (`[[sensor_faults]]`), in file order.
    pub sensor_faults: Vec<vip_model::sensors::SensorFault>,
    /// CMG failures (`[[cmg_failures]]`), in file order (at most one per CMG).
    pub cmg_failures: Vec<vip_model::cmg_failure::CmgFailure>,
    /// Ground commands (`[[commands]]`), in file order.
    pub commands: Vec<ScheduledCommand>,
    /// Where each value was written in the file, for checks after reading.
    places: Places,
}

impl Scenario {
    /// A refused value at key path `key` (`step`, `failures[0].strut`), for a check
    /// after reading: the message names the file and, if the file has the key, the
    /// line, column and value as written there (the value in the file, not one set
    /// in code since).
    pub fn invalid(&self, key: &str, reason: impl Into<String>) -> ScenarioError {
        let place = self.places.get(key);
        ScenarioError::Invalid(Box::new(InvalidScenario {
            origin: self.places.origin.clone(),
            key: key.to_owned(),
            value: place.map(|p| p.text.clone()).unwrap_or_default(),
            line: place.map(|p| p.line),
            column: place.map(|p| p.column),
            reason: reason.into(),
        }))
    }

    /// The failures as the plant's schedule (already checked, so nothing is dropped).
    pub fn failure_schedule(&self) -> FailureSchedule {
        let mut s = FailureSchedule::new();
        for f in &self.failures {
            // Checked by the reader: cannot fail.
            let _ = s.add(*f, self.config.n_struts());
        }
        s
    }

    /// Plant steps per flight-software base tick (`1 / fdi_rate_hz`), at least 1.
    pub fn steps_per_fsw_tick(&self) -> u64 {
        whole_ratio(1.0 / (self.config.controller.fdi_rate_hz * self.step_s)).unwrap_or(1)
    }

    /// Plant steps per output sample, at least 1.
    pub fn steps_per_output(&self) -> u64 {
        whole_ratio(1.0 / (self.output_rate_hz * self.step_s)).unwrap_or(1)
    }

    /// Number of plant steps of the run: `duration / step`, rounded up.
    pub fn n_steps(&self) -> u64 {
        let r = self.duration_s / self.step_s;
        let n = r.round();
        let n = if (r - n).abs() <= RATIO_TOLERANCE * r { n } else { r.ceil() };
        // Finite and positive after validation.
        n as u64
    }
}

/// `r` as a whole number >= 1, if it is one to [`RATIO_TOLERANCE`].
fn whole_ratio(r: f64) -> Option<u64> {
    if !r.is_finite() {
        return None;
    }
    let n = r.round();
    (n >= 1.0 && (r - n).abs() <= RATIO_TOLERANCE * r).then_some(n as u64)
}
