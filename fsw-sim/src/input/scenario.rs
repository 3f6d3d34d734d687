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
//! kind = "fractured"          # or "stuck"
//! at = 20.0
//! ```
//!
//! - `initial.attitude_error_deg` is a rotation vector about the bus axes (deg): the
//!   bus starts at `q = exp(theta / 2)` relative to the target attitude;
//!   `initial.rate_deg_s` is the bus body rate, and the up platform starts with the
//!   same rigid-body motion.
//! - `slew.target_deg` is a rotation vector about the bus axes (deg) from the initial
//!   target: at `slew.at` the target attitude becomes that rotation.
//!
//! Every key is required except `output_rate`, `[slew]`, `[fault_aware]` and `[[failures]]`; unknown
//! keys are refused. Checks, each refused with a message naming the file, the key,
//! the value (as written) and the reason, with the line and column when the key is in
//! the file:
//! - every number finite; `duration > 0`, `step > 0`, `output_rate > 0`;
//! - `strut_model` one of `massless`, `two-piece`; `controller` `baseline` or
//!   `fault-aware`; `[fault_aware]` only with the fault-aware controller, its `dither`
//!   finite, `>= 0` and within every strut's actuator force limit;
//! - `slew.at` in `[0, duration)`;
//! - each failure: a strut of the configuration (1 to n), kind `fractured` or
//!   `stuck`, time in `[0, duration]`, at most one failure per strut (the checks of
//!   [`FailureSchedule::add`]);
//! - `step` no larger than the fastest dynamics allow ([`StepLimits`]);
//! - `step` a whole division of the flight software's base tick `1 / fdi_rate_hz`
//!   (the flight software runs every k plant steps);
//! - `output_rate` a whole division of the step rate `1 / step`.
//!
//! The configuration file is read with [`load_config`]; its error is wrapped
//! (`config = "...": <the configuration reader's message>`). The syntax and schema
//! errors are [`TomlProblem`]s, located by [`crate::input::diagnostics`] as the
//! configuration reader's are.
//! On any error nothing but the error is returned.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use vip_model::failure::{Failure, FailureError, FailureKind, FailureSchedule};
use vip_model::{StrutModel, VipConfig};

use crate::analysis::modes::modes;
use crate::analysis::options::BusMode;
use crate::input::config::{ConfigFileError, load_config};
use crate::input::diagnostics::{Document, Seg, TomlProblem, format_path, key};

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
}

impl Default for FaultAwareSettings {
    fn default() -> Self {
        Self { dither_n: DEFAULT_DITHER_N }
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
}

impl Scenario {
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

// ---------------------------------------------------------------------------
// Step limits
// ---------------------------------------------------------------------------

/// Which dynamics bound the plant step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepLimit {
    /// The highest flexible mode of the nominal, bus-free linear model: `0.5 / w_mode_max`.
    FlexibleModes,
    /// The end-stop contact: `0.5 / w_stop`, `w_stop = sqrt(k_stop_max n_struts / m_up)`.
    EndStop,
    /// The gimbal-rate servo: `gimbal_time_constant / 5`.
    GimbalServo,
    /// The rotor band: `1 / (10 f_rotor_max)`, `f_rotor_max = max rotor_speed_rpm / 60`.
    RotorBand,
}

impl StepLimit {
    /// Its name in messages: `flexible modes`, `end-stop contact`, `gimbal servo`,
    /// `rotor band`.
    pub fn name(self) -> &'static str {
        match self {
            StepLimit::FlexibleModes => "flexible modes",
            StepLimit::EndStop => "end-stop contact",
            StepLimit::GimbalServo => "gimbal servo",
            StepLimit::RotorBand => "rotor band",
        }
    }

    /// The limit's formula.
    pub fn formula(self) -> &'static str {
        match self {
            StepLimit::FlexibleModes => "0.5 / w_mode_max, the highest flexible mode of the nominal, bus-free linear model",
            StepLimit::EndStop => "0.5 / w_stop, w_stop = sqrt(end_stop_stiffness_max * n_struts / m_up)",
            StepLimit::GimbalServo => "gimbal_time_constant / 5",
            StepLimit::RotorBand => "1 / (10 * f_rotor_max), f_rotor_max = max rotor_speed_rpm / 60",
        }
    }
}

/// The largest plant steps the dynamics of a configuration allow, one per limit, s
/// (infinite when the dynamics are absent, e.g. no end stops).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimits {
    /// Highest flexible mode of the nominal, bus-free linear model, rad/s.
    pub w_mode_max_rad_s: f64,
    /// End-stop contact frequency `sqrt(k_stop_max n / m_up)`, rad/s.
    pub w_stop_rad_s: f64,
    /// Gimbal servo time constant, s.
    pub gimbal_time_constant_s: f64,
    /// Highest rotor frequency, Hz.
    pub f_rotor_max_hz: f64,
}

impl StepLimits {
    /// The limits of `cfg` with struts of `strut_model` (healthy struts, free bus).
    pub fn of(cfg: &VipConfig, strut_model: StrutModel) -> anyhow::Result<Self> {
        let modal = modes(cfg, strut_model, &[], BusMode::Free)?;
        let f_mode_max = modal.modes.iter().map(|m| m.frequency_hz).fold(0.0, f64::max);
        let k_stop = cfg.struts.iter().map(|s| s.params.end_stop_stiffness_n_m).fold(0.0, f64::max);
        let n = cfg.n_struts() as f64;
        let w_stop = (k_stop * n / cfg.up.body.mass_kg).sqrt();
        let f_rotor = cfg.cmg.cmgs.iter().map(|g| g.rotor_speed_rpm / 60.0).fold(0.0, f64::max);
        Ok(Self {
            w_mode_max_rad_s: f_mode_max * std::f64::consts::TAU,
            w_stop_rad_s: w_stop,
            gimbal_time_constant_s: cfg.cmg.gimbal_time_constant_s,
            f_rotor_max_hz: f_rotor,
        })
    }

    /// The step each limit allows, s, in the order of [`StepLimit`].
    pub fn steps(&self) -> [(StepLimit, f64); 4] {
        let inv = |x: f64, k: f64| if x > 0.0 { k / x } else { f64::INFINITY };
        [
            (StepLimit::FlexibleModes, inv(self.w_mode_max_rad_s, 0.5)),
            (StepLimit::EndStop, inv(self.w_stop_rad_s, 0.5)),
            (StepLimit::GimbalServo, self.gimbal_time_constant_s / 5.0),
            (StepLimit::RotorBand, inv(10.0 * self.f_rotor_max_hz, 1.0)),
        ]
    }

    /// The binding limit and its step `h_max`, s.
    pub fn max_step(&self) -> (StepLimit, f64) {
        let steps = self.steps();
        let mut best = steps[0];
        for s in steps {
            if s.1 < best.1 {
                best = s;
            }
        }
        best
    }
}

// ---------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------

/// A value of the scenario file that parsed but is refused.
#[derive(Debug, Clone)]
pub struct InvalidScenario {
    /// The scenario file.
    pub origin: String,
    /// Key path, e.g. `duration`, `failures[1].strut`, `initial.rate_deg_s[2]`.
    pub key: String,
    /// The value as written in the file (or the default taken, when absent).
    pub value: String,
    /// 1-based line of the value, if the key is in the file.
    pub line: Option<usize>,
    /// 1-based column (in characters) of the value, if the key is in the file.
    pub column: Option<usize>,
    /// Why it is refused.
    pub reason: String,
}

impl fmt::Display for InvalidScenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:", self.origin)?;
        if let (Some(l), Some(c)) = (self.line, self.column) {
            write!(f, " line {l}, column {c}:")?;
        }
        write!(f, " {} = {}: {}", self.key, self.value, self.reason)
    }
}

/// The configuration a scenario names was refused.
#[derive(Debug)]
pub struct ScenarioConfigError {
    /// The scenario file.
    pub origin: String,
    /// The `config` value as written in the scenario file.
    pub value: String,
    /// 1-based line of the `config` value.
    pub line: Option<usize>,
    /// 1-based column of the `config` value.
    pub column: Option<usize>,
    /// The resolved configuration path.
    pub config_path: PathBuf,
    /// The configuration reader's error (its message names the configuration file).
    pub error: ConfigFileError,
}

impl fmt::Display for ScenarioConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:", self.origin)?;
        if let (Some(l), Some(c)) = (self.line, self.column) {
            write!(f, " line {l}, column {c}:")?;
        }
        write!(f, " config = {}: {}", self.value, self.error)
    }
}

/// Why a scenario file was refused. Every message names the file, the key, the
/// value and the reason.
#[derive(Debug)]
pub enum ScenarioError {
    /// The scenario file cannot be read.
    Io {
        /// The file.
        path: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The text is not valid TOML.
    Syntax(Box<TomlProblem>),
    /// Valid TOML that does not fit the schema: unknown key, missing key, wrong type.
    Schema(Box<TomlProblem>),
    /// A value is refused (range, name, failure, step).
    Invalid(Box<InvalidScenario>),
    /// The configuration file named by `config` was refused.
    Config(Box<ScenarioConfigError>),
}

impl ScenarioError {
    /// The scenario file the error is about.
    pub fn origin(&self) -> &str {
        match self {
            ScenarioError::Io { path, .. } => path,
            ScenarioError::Syntax(p) | ScenarioError::Schema(p) => &p.origin,
            ScenarioError::Invalid(i) => &i.origin,
            ScenarioError::Config(c) => &c.origin,
        }
    }

    /// The key path of the scenario file to fix, if known.
    pub fn key(&self) -> Option<String> {
        match self {
            ScenarioError::Io { .. } => None,
            ScenarioError::Syntax(p) | ScenarioError::Schema(p) => p.key.clone(),
            ScenarioError::Invalid(i) => Some(i.key.clone()),
            ScenarioError::Config(_) => Some("config".to_owned()),
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioError::Io { path, source } => write!(f, "{path}: cannot read the scenario file: {source}"),
            ScenarioError::Syntax(p) | ScenarioError::Schema(p) => write!(f, "{p}"),
            ScenarioError::Invalid(i) => write!(f, "{i}"),
            ScenarioError::Config(c) => write!(f, "{c}"),
        }
    }
}

/// Every message already carries its cause, so no source is chained (a chain
/// printer would repeat it); the causes stay reachable through the fields.
impl std::error::Error for ScenarioError {}

// ---------------------------------------------------------------------------
// File schema
// ---------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileScenario {
    config: String,
    duration: f64,
    step: f64,
    strut_model: String,
    controller: String,
    seed: u64,
    output_rate: Option<f64>,
    initial: FileInitial,
    disturbances: FileDisturbances,
    slew: Option<FileSlew>,
    fault_aware: Option<FileFaultAware>,
    #[serde(default)]
    failures: Vec<FileFailure>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileFaultAware {
    dither: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileInitial {
    attitude_error_deg: [f64; 3],
    rate_deg_s: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDisturbances {
    imbalance: bool,
    sensor_noise: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSlew {
    target_deg: [f64; 3],
    at: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileFailure {
    strut: i64,
    kind: String,
    at: f64,
}

/// The parsed file, for placing the values it refuses.
struct Doc<'t>(Document<'t>);

impl Doc<'_> {
    /// A refused value at `path`; `absent` is the value text when the key is not in
    /// the file (a default).
    fn invalid(&self, path: &[Seg], absent: &str, reason: impl Into<String>) -> ScenarioError {
        let (line, column, value) = match self.0.locate(path) {
            Some(p) => (Some(p.line), Some(p.column), p.text),
            None => (None, None, absent.to_owned()),
        };
        ScenarioError::Invalid(Box::new(InvalidScenario {
            origin: self.0.origin().to_owned(),
            key: format_path(path),
            value,
            line,
            column,
            reason: reason.into(),
        }))
    }

    /// Refuses a NaN or infinite number.
    fn finite(&self, path: &[Seg], x: f64) -> Result<(), ScenarioError> {
        if x.is_finite() { Ok(()) } else { Err(self.invalid(path, &x.to_string(), "must be a finite number (not nan or inf)")) }
    }

    /// Refuses a non-finite element of a 3-vector.
    fn finite3(&self, path: &[Seg], v: &[f64; 3]) -> Result<(), ScenarioError> {
        for (i, x) in v.iter().enumerate() {
            let mut p = path.to_vec();
            p.push(Seg::Index(i));
            self.finite(&p, *x)?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// Reading
// ---------------------------------------------------------------------------

/// Reads and validates the scenario file at `path` (its `config` resolved against
/// the file's directory). The messages name the file as `path` displays.
pub fn load_scenario(path: &Path) -> Result<Scenario, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io { path: path.display().to_string(), source })?;
    parse_scenario(&text, path)
}

/// Parses and validates a scenario from TOML `text`; `path` is the file it stands
/// for: it names the scenario (file stem) and the messages, and `config` is resolved
/// against its directory.
pub fn parse_scenario(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
    let origin = path.display().to_string();
    // No array of the scenario file has entries with an `id`.
    let doc = Doc(Document::parse(&origin, text, &[]).map_err(ScenarioError::Syntax)?);
    let file: FileScenario = doc.0.deserialize().map_err(ScenarioError::Schema)?;
    build(&doc, &file, path)
}

fn build(doc: &Doc<'_>, file: &FileScenario, path: &Path) -> Result<Scenario, ScenarioError> {
    // Numbers: finite, and the scalar ranges.
    doc.finite(&[key("duration")], file.duration)?;
    doc.finite(&[key("step")], file.step)?;
    if let Some(r) = file.output_rate {
        doc.finite(&[key("output_rate")], r)?;
    }
    doc.finite3(&[key("initial"), key("attitude_error_deg")], &file.initial.attitude_error_deg)?;
    doc.finite3(&[key("initial"), key("rate_deg_s")], &file.initial.rate_deg_s)?;
    if let Some(s) = &file.slew {
        doc.finite3(&[key("slew"), key("target_deg")], &s.target_deg)?;
        doc.finite(&[key("slew"), key("at")], s.at)?;
    }
    for (i, f) in file.failures.iter().enumerate() {
        doc.finite(&[key("failures"), Seg::Index(i), key("at")], f.at)?;
    }
    if file.duration <= 0.0 {
        return Err(doc.invalid(&[key("duration")], "", "the run length must be positive (s)"));
    }
    if file.step <= 0.0 {
        return Err(doc.invalid(&[key("step")], "", "the integration step must be positive (s)"));
    }
    let output_rate_hz = file.output_rate.unwrap_or(DEFAULT_OUTPUT_RATE_HZ);
    if output_rate_hz <= 0.0 {
        return Err(doc.invalid(&[key("output_rate")], "", "the output rate must be positive (Hz)"));
    }

    // Names.
    let strut_model = StrutModel::parse(&file.strut_model)
        .ok_or_else(|| doc.invalid(&[key("strut_model")], "", "unknown strut model (expected \"massless\" or \"two-piece\")"))?;
    let controller = ControllerKind::parse(&file.controller).map_err(|reason| doc.invalid(&[key("controller")], "", reason))?;
    let mut fault_aware = FaultAwareSettings::default();
    if let Some(fa) = &file.fault_aware {
        let k = [key("fault_aware"), key("dither")];
        doc.finite(&k, fa.dither)?;
        if controller != ControllerKind::FaultAware {
            return Err(doc.invalid(&k, "", "[fault_aware] applies to controller = \"fault-aware\" only"));
        }
        if fa.dither < 0.0 {
            return Err(doc.invalid(&k, "", "the dither amplitude must not be negative (N)"));
        }
        fault_aware.dither_n = fa.dither;
    }

    // The slew.
    let slew = match &file.slew {
        Some(s) => {
            if !(0.0..file.duration).contains(&s.at) {
                return Err(doc.invalid(
                    &[key("slew"), key("at")],
                    "",
                    format!("the slew must start within the run: 0 <= at < duration = {} s", file.duration),
                ));
            }
            Some(Slew { target_deg: s.target_deg, at_s: s.at })
        }
        None => None,
    };

    // Failure names and times (the strut ids need the configuration).
    let mut kinds = Vec::with_capacity(file.failures.len());
    for (i, f) in file.failures.iter().enumerate() {
        let kind = FailureKind::parse(&f.kind).ok_or_else(|| {
            doc.invalid(&[key("failures"), Seg::Index(i), key("kind")], "", "unknown failure kind (expected \"fractured\" or \"stuck\")")
        })?;
        if f.at > file.duration {
            return Err(doc.invalid(
                &[key("failures"), Seg::Index(i), key("at")],
                "",
                format!("the failure time is beyond the end of the run (duration = {} s)", file.duration),
            ));
        }
        kinds.push(kind);
    }

    // The configuration.
    if file.config.trim().is_empty() {
        return Err(doc.invalid(&[key("config")], "\"\"", "must name a configuration file"));
    }
    let dir = path.parent().unwrap_or_else(|| Path::new(""));
    let config_path = dir.join(&file.config);
    let config = load_config(&config_path).map_err(|error| {
        let (line, column, value) = match doc.0.locate(&[key("config")]) {
            Some(p) => (Some(p.line), Some(p.column), p.text),
            None => (None, None, format!("{:?}", file.config)),
        };
        ScenarioError::Config(Box::new(ScenarioConfigError {
            origin: doc.0.origin().to_owned(),
            value,
            line,
            column,
            config_path: config_path.clone(),
            error,
        }))
    })?;
    let n_struts = config.n_struts();

    // The failures against the platform: FailureSchedule's checks.
    let mut schedule = FailureSchedule::new();
    let mut failures = Vec::with_capacity(file.failures.len());
    for (i, (f, kind)) in file.failures.iter().zip(kinds).enumerate() {
        let strut_key = [key("failures"), Seg::Index(i), key("strut")];
        let Ok(strut) = u8::try_from(f.strut) else {
            return Err(doc.invalid(&strut_key, "", format!("strut {} does not exist: the platform has struts 1 to {n_struts}", f.strut)));
        };
        let failure = Failure { strut, kind, at_s: f.at };
        schedule.add(failure, n_struts).map_err(|e| match e {
            FailureError::UnknownStrut { .. } => doc.invalid(&strut_key, "", e.to_string()),
            FailureError::AlreadyScheduled { .. } => {
                let first = file.failures.iter().position(|p| p.strut == f.strut).unwrap_or(0);
                doc.invalid(&strut_key, "", format!("{e} (failures[{first}])"))
            }
            FailureError::BadOnset { .. } => {
                doc.invalid(&[key("failures"), Seg::Index(i), key("at")], "", format!("{e} (s from the start of the run)"))
            }
        })?;
        failures.push(failure);
    }

    // The step against the dynamics and the flight software's tick.
    let limits = StepLimits::of(&config, strut_model).map_err(|e| {
        doc.invalid(
            &[key("strut_model")],
            "",
            format!("cannot compute the flexible modes of the nominal linear model of {}: {e}", config_path.display()),
        )
    })?;
    let (binding, h_max) = limits.max_step();
    if file.step > h_max * (1.0 + RATIO_TOLERANCE) {
        let others = limits
            .steps()
            .iter()
            .filter(|(l, _)| *l != binding)
            .map(|(l, h)| format!("{} {h:.6} s", l.name()))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(doc.invalid(
            &[key("step")],
            "",
            format!(
                "step larger than the fastest dynamics allow: the {} limit binds, h_max = {h_max:.6} s ({}; {}); the other limits: {others}",
                binding.name(),
                binding.formula(),
                limit_detail(&limits, binding),
            ),
        ));
    }
    let tick_s = 1.0 / config.controller.fdi_rate_hz;
    if whole_ratio(tick_s / file.step).is_none() {
        return Err(doc.invalid(
            &[key("step")],
            "",
            format!(
                "the step must divide the flight software's base tick 1 / controller.fdi_rate_hz = {tick_s} s a whole number of times (the flight software runs every k plant steps); {tick_s} / {} = {}",
                file.step,
                tick_s / file.step
            ),
        ));
    }
    let step_rate_hz = 1.0 / file.step;
    if whole_ratio(step_rate_hz / output_rate_hz).is_none() {
        return Err(doc.invalid(
            &[key("output_rate")],
            &format!("{DEFAULT_OUTPUT_RATE_HZ} (the default)"),
            format!(
                "the output rate must divide the step rate 1 / step = {step_rate_hz} Hz a whole number of times; {step_rate_hz} / {output_rate_hz} = {}",
                step_rate_hz / output_rate_hz
            ),
        ));
    }

    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    if let Some(fa) = &file.fault_aware
        && let Some(s) = config.struts.iter().find(|s| fa.dither > s.params.actuator_force_limit_n)
    {
        return Err(doc.invalid(
            &[key("fault_aware"), key("dither")],
            "",
            format!("the dither exceeds strut {}'s actuator force limit of {} N", s.id, s.params.actuator_force_limit_n),
        ));
    }
    Ok(Scenario {
        name,
        path: path.to_path_buf(),
        config_path,
        config,
        duration_s: file.duration,
        step_s: file.step,
        strut_model,
        controller,
        seed: file.seed,
        output_rate_hz,
        initial: Initial { attitude_error_deg: file.initial.attitude_error_deg, rate_deg_s: file.initial.rate_deg_s },
        disturbances: Disturbances { imbalance: file.disturbances.imbalance, sensor_noise: file.disturbances.sensor_noise },
        slew,
        failures,
        fault_aware,
    })
}

fn limit_detail(l: &StepLimits, which: StepLimit) -> String {
    match which {
        StepLimit::FlexibleModes => format!("w_mode_max = {:.3} rad/s", l.w_mode_max_rad_s),
        StepLimit::EndStop => format!("w_stop = {:.3} rad/s", l.w_stop_rad_s),
        StepLimit::GimbalServo => format!("gimbal_time_constant = {} s", l.gimbal_time_constant_s),
        StepLimit::RotorBand => format!("f_rotor_max = {:.3} Hz", l.f_rotor_max_hz),
    }
}
