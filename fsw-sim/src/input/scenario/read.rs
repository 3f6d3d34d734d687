//! Reading a scenario file: its schema (serde) and the reader's checks, in the order
//! the module doc of [`super`] lists them; the first refused value is the error.

use std::path::Path;

use nalgebra::Vector3;
use serde::Deserialize;
use vip_model::StrutModel;
use vip_model::VipConfig;
use vip_model::environment::{Environment, Orbit, PeriodicTorque};
use vip_model::failure::{Failure, FailureError, FailureKind, FailureSchedule};

use super::cmg_failures::{FileCmgFailure, cmg_failures};
use super::commands::{FileCommand, commands};
use super::sensor_faults::{FileSensorFault, sensor_faults};
use super::{
    ControllerKind, DEFAULT_OUTPUT_RATE_HZ, Disturbances, EnvironmentSettings, FaultAwareSettings, Initial, InvalidScenario, Scenario,
    ScenarioConfigError, ScenarioError, Slew, whole_ratio,
};
use crate::input::config::load_config;
use crate::input::diagnostics::{Document, Seg, format_path, key};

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
    environment: Option<FileEnvironment>,
    #[serde(default)]
    sensor_faults: Vec<FileSensorFault>,
    #[serde(default)]
    cmg_failures: Vec<FileCmgFailure>,
    #[serde(default)]
    commands: Vec<FileCommand>,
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
    fraction: Option<f64>,
    ramp_s: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileEnvironment {
    orbit_altitude_km: Option<f64>,
    orbit_rate_rad_s: Option<f64>,
    orbit_phase_deg: Option<f64>,
    external_torque_nm: Option<[f64; 3]>,
    periodic_torque_nm: Option<[f64; 3]>,
    periodic_torque_period_s: Option<f64>,
    periodic_torque_phase_deg: Option<f64>,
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
    build(&doc, &file, path, None)
}

/// As [`parse_scenario`], with the configuration given rather than read from the file
/// `config` names (`config_path` stands for it in the scenario): a campaign's case runs
/// a configuration with dispersed values that exists only in memory. The key `config`
/// must still be present and non-empty.
pub fn parse_scenario_with_config(text: &str, path: &Path, config_path: &Path, config: VipConfig) -> Result<Scenario, ScenarioError> {
    let origin = path.display().to_string();
    let doc = Doc(Document::parse(&origin, text, &[]).map_err(ScenarioError::Syntax)?);
    let file: FileScenario = doc.0.deserialize().map_err(ScenarioError::Schema)?;
    build(&doc, &file, path, Some((config_path.to_path_buf(), config)))
}

fn build(
    doc: &Doc<'_>,
    file: &FileScenario,
    path: &Path,
    given: Option<(std::path::PathBuf, VipConfig)>,
) -> Result<Scenario, ScenarioError> {
    let output_rate_hz = numbers(doc, file)?;
    let (strut_model, controller, fault_aware) = names(doc, file)?;
    let slew = slew(doc, file)?;
    let kinds = failure_kinds(doc, file)?;
    let (config_path, config) = match given {
        Some(c) if !file.config.trim().is_empty() => c,
        _ => configuration(doc, file, path)?,
    };
    let failures = failures(doc, file, kinds, config.n_struts())?;
    rates(doc, file, &config, output_rate_hz)?;
    let environment = file.environment.as_ref().map(|e| environment(doc, e)).transpose()?;
    let sensor_faults = sensor_faults(&file.sensor_faults, file.duration, config.n_struts(), &|p, r| doc.invalid(p, "", r))?;
    let cmg_failures = cmg_failures(&file.cmg_failures, file.duration, config.cmg.gimbal_rate_limit_rad_s, &|p, r| doc.invalid(p, "", r))?;
    let commands = commands(&file.commands, file.duration, config.n_struts(), &|p, r| doc.invalid(p, "", r))?;
    if !commands.is_empty() && controller != ControllerKind::FaultAware {
        return Err(doc.invalid(
            &[key("commands"), Seg::Index(0), key("command")],
            "",
            "commands go to the fault-aware flight software: set controller = \"fault-aware\"",
        ));
    }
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
        name: path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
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
        environment,
        sensor_faults,
        cmg_failures,
        commands,
        places: doc.0.places(),
    })
}

/// Every number finite, and the scalar ranges; the output rate (default applied), Hz.
fn numbers(doc: &Doc<'_>, file: &FileScenario) -> Result<f64, ScenarioError> {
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
        if let Some(x) = f.fraction {
            doc.finite(&[key("failures"), Seg::Index(i), key("fraction")], x)?;
        }
        if let Some(x) = f.ramp_s {
            doc.finite(&[key("failures"), Seg::Index(i), key("ramp_s")], x)?;
        }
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
    Ok(output_rate_hz)
}

/// The strut model, the controller and its settings.
fn names(doc: &Doc<'_>, file: &FileScenario) -> Result<(StrutModel, ControllerKind, FaultAwareSettings), ScenarioError> {
    let strut_model = StrutModel::parse(&file.strut_model)
        .ok_or_else(|| doc.invalid(&[key("strut_model")], "", "unknown strut model (expected \"massless\" or \"two-piece\")"))?;
    let controller = ControllerKind::parse(&file.controller).map_err(|reason| doc.invalid(&[key("controller")], "", reason))?;
    let mut fault_aware = FaultAwareSettings { sensor_noise: file.disturbances.sensor_noise, ..FaultAwareSettings::default() };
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
    Ok((strut_model, controller, fault_aware))
}

/// The slew, starting within the run.
fn slew(doc: &Doc<'_>, file: &FileScenario) -> Result<Option<Slew>, ScenarioError> {
    let Some(s) = &file.slew else { return Ok(None) };
    if !(0.0..file.duration).contains(&s.at) {
        return Err(doc.invalid(
            &[key("slew"), key("at")],
            "",
            format!("the slew must start within the run: 0 <= at < duration = {} s", file.duration),
        ));
    }
    Ok(Some(Slew { target_deg: s.target_deg, at_s: s.at }))
}

/// Failure names and times (the strut ids need the configuration).
fn failure_kinds(doc: &Doc<'_>, file: &FileScenario) -> Result<Vec<FailureKind>, ScenarioError> {
    let mut kinds = Vec::with_capacity(file.failures.len());
    for (i, f) in file.failures.iter().enumerate() {
        let kind = FailureKind::parse(&f.kind).ok_or_else(|| {
            doc.invalid(
                &[key("failures"), Seg::Index(i), key("kind")],
                "",
                format!("unknown failure kind (expected {})", FailureKind::NAMES),
            )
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
    Ok(kinds)
}

/// The configuration file, resolved against the scenario's directory, and its contents.
fn configuration(doc: &Doc<'_>, file: &FileScenario, path: &Path) -> Result<(std::path::PathBuf, VipConfig), ScenarioError> {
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
    Ok((config_path, config))
}

/// The failures against the platform: [`FailureSchedule::add`]'s checks.
fn failures(doc: &Doc<'_>, file: &FileScenario, kinds: Vec<FailureKind>, n_struts: usize) -> Result<Vec<Failure>, ScenarioError> {
    let mut schedule = FailureSchedule::new();
    let mut failures = Vec::with_capacity(file.failures.len());
    for (i, (f, kind)) in file.failures.iter().zip(kinds).enumerate() {
        let strut_key = [key("failures"), Seg::Index(i), key("strut")];
        let Ok(strut) = u8::try_from(f.strut) else {
            return Err(doc.invalid(&strut_key, "", format!("strut {} does not exist: the platform has struts 1 to {n_struts}", f.strut)));
        };
        let failure = Failure { strut, kind, at_s: f.at, fraction: f.fraction, ramp_s: f.ramp_s };
        let at = |k: &str| [key("failures"), Seg::Index(i), key(k)];
        schedule.add(failure, n_struts).map_err(|e| match e {
            FailureError::UnknownStrut { .. } => doc.invalid(&strut_key, "", e.to_string()),
            FailureError::AlreadyScheduled { .. } => {
                let first = file.failures.iter().position(|p| p.strut == f.strut).unwrap_or(0);
                doc.invalid(&strut_key, "", format!("{e} (failures[{first}])"))
            }
            FailureError::BadOnset { .. } => {
                doc.invalid(&[key("failures"), Seg::Index(i), key("at")], "", format!("{e} (s from the start of the run)"))
            }
            FailureError::MissingFraction { .. } => doc.invalid(&at("fraction"), "(absent)", e.to_string()),
            FailureError::NotTaken { what, .. } => doc.invalid(&at(what), "", e.to_string()),
            FailureError::BadFraction { .. } => doc.invalid(&at("fraction"), "", e.to_string()),
            FailureError::BadRamp { .. } => doc.invalid(&at("ramp_s"), "", e.to_string()),
        })?;
        failures.push(failure);
    }
    Ok(failures)
}

/// The step against the flight software's tick, and the output rate against the step.
fn rates(doc: &Doc<'_>, file: &FileScenario, config: &VipConfig, output_rate_hz: f64) -> Result<(), ScenarioError> {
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
    Ok(())
}

// ---------------------------------------------------------------------------
// The environment
// ---------------------------------------------------------------------------

/// `[environment]`: every number finite; exactly one of the orbit's altitude (> 0 km)
/// and rate (> 0 rad/s), the phase only with one of them; the periodic torque's
/// amplitude and period (> 0 s) together, its phase only with them.
fn environment(doc: &Doc<'_>, e: &FileEnvironment) -> Result<EnvironmentSettings, ScenarioError> {
    let k = |name: &'static str| [key("environment"), key(name)];
    for (name, x) in [
        ("orbit_altitude_km", e.orbit_altitude_km),
        ("orbit_rate_rad_s", e.orbit_rate_rad_s),
        ("orbit_phase_deg", e.orbit_phase_deg),
        ("periodic_torque_period_s", e.periodic_torque_period_s),
        ("periodic_torque_phase_deg", e.periodic_torque_phase_deg),
    ] {
        if let Some(x) = x {
            doc.finite(&k(name), x)?;
        }
    }
    for (name, v) in [("external_torque_nm", e.external_torque_nm), ("periodic_torque_nm", e.periodic_torque_nm)] {
        if let Some(v) = v {
            doc.finite3(&k(name), &v)?;
        }
    }
    let phase_rad = e.orbit_phase_deg.unwrap_or(0.0).to_radians();
    let orbit = match (e.orbit_altitude_km, e.orbit_rate_rad_s) {
        (Some(_), Some(_)) => {
            return Err(doc.invalid(&k("orbit_rate_rad_s"), "", "give the orbit by orbit_altitude_km or by orbit_rate_rad_s, not both"));
        }
        (Some(h), None) if h <= 0.0 => return Err(doc.invalid(&k("orbit_altitude_km"), "", "the orbit altitude must be positive (km)")),
        (Some(h), None) => Some(Orbit::from_altitude_m(h * 1e3, phase_rad)),
        (None, Some(n)) if n <= 0.0 => return Err(doc.invalid(&k("orbit_rate_rad_s"), "", "the orbit rate must be positive (rad/s)")),
        (None, Some(n)) => Some(Orbit { rate_rad_s: n, phase_rad }),
        (None, None) if e.orbit_phase_deg.is_some() => {
            return Err(doc.invalid(&k("orbit_phase_deg"), "", "the orbit phase needs an orbit (orbit_altitude_km or orbit_rate_rad_s)"));
        }
        (None, None) => None,
    };
    let periodic = match (e.periodic_torque_nm, e.periodic_torque_period_s) {
        (Some(_), None) => {
            return Err(doc.invalid(&k("periodic_torque_nm"), "", "a periodic torque needs its period, periodic_torque_period_s (s)"));
        }
        (None, Some(_)) => {
            return Err(doc.invalid(
                &k("periodic_torque_period_s"),
                "",
                "a period needs the periodic torque's amplitude, periodic_torque_nm (N m)",
            ));
        }
        (Some(_), Some(p)) if p <= 0.0 => {
            return Err(doc.invalid(&k("periodic_torque_period_s"), "", "the period must be positive (s)"));
        }
        (Some(a), Some(p)) => Some(PeriodicTorque {
            amplitude_nm: Vector3::from(a),
            period_s: p,
            phase_rad: e.periodic_torque_phase_deg.unwrap_or(0.0).to_radians(),
        }),
        (None, None) if e.periodic_torque_phase_deg.is_some() => {
            return Err(doc.invalid(
                &k("periodic_torque_phase_deg"),
                "",
                "the phase needs a periodic torque (periodic_torque_nm, periodic_torque_period_s)",
            ));
        }
        (None, None) => None,
    };
    let torque_bus_nm = Vector3::from(e.external_torque_nm.unwrap_or([0.0; 3]));
    Ok(EnvironmentSettings {
        orbit_altitude_km: e.orbit_altitude_km,
        model: Environment { orbit, torque_bus_nm, periodic_torque_bus: periodic },
    })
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
