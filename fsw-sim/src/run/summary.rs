//! `summary.json`: what a run reports, its one-sentence verdict, and the file itself,
//! written and read back through the same [`Summary`] type.
//!
//! The figures that can come out non-finite (a run that diverged) are written by
//! serde_json as `null`; `nan_if_null` reads such a `null` back as NaN, so every
//! summary this program writes is one it can read.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::Context;
use serde::{Deserialize, Deserializer, Serialize};

use crate::run::fault_metrics::FaultFigures;
use crate::run::metrics::Figures;

/// Name of the summary file in a run directory.
pub const SUMMARY_FILE: &str = "summary.json";

/// One failure as the summary lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailureRecord {
    /// Strut id.
    pub strut: u8,
    /// The kind (`vip_model::FailureKind::name`).
    pub kind: String,
    /// Onset, s.
    pub at: f64,
    /// The share lost (stiffness-loss, damping-loss only; absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fraction: Option<f64>,
    /// The ramp of the loss, s (only where the scenario gives one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp_s: Option<f64>,
}

impl FailureRecord {
    /// The record of a scheduled failure.
    pub fn of(f: &vip_model::Failure) -> Self {
        Self { strut: f.strut, kind: f.kind.name().to_string(), at: f.at_s, fraction: f.fraction, ramp_s: f.ramp_s }
    }
}

/// One sensor fault as `summary.json` lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorFaultRecord {
    /// The sensor, as the scenario names it (`bus-gyro`, `load-cell-3`, ...).
    pub sensor: String,
    /// The kind (`dead`, `frozen`, `bias`, `drift`, `noisy`, `dropout`, `spikes`).
    pub kind: String,
    /// Onset, s.
    pub at: f64,
    /// The kind's value (bias, drift per second, noise factor, spike size), if it takes one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    /// The dropout's length, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
}

impl SensorFaultRecord {
    /// The record of a scheduled sensor fault.
    pub fn of(f: &vip_model::sensors::SensorFault) -> Self {
        let (value, duration) = f.kind.takes();
        Self {
            sensor: f.sensor.to_string(),
            kind: f.kind.name().to_string(),
            at: f.at_s,
            value: value.then_some(f.value),
            duration_s: duration.then_some(f.duration_s),
        }
    }
}

/// One CMG failure as `summary.json` lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CmgFailureRecord {
    /// CMG id, 1 to 4.
    pub cmg: usize,
    /// The kind (`gimbal-stuck`, `gimbal-rate-bias`, `rotor-stop`).
    pub kind: String,
    /// Onset, s.
    pub at: f64,
    /// The bias (rad/s) or the spin-down time constant (s), if the kind takes one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
}

impl CmgFailureRecord {
    /// The record of a scheduled CMG failure.
    pub fn of(f: &vip_model::cmg_failure::CmgFailure) -> Self {
        Self { cmg: f.cmg + 1, kind: f.kind.name().to_string(), at: f.at_s, value: f.kind.value() }
    }
}

/// `summary.json`. The field order is the key order of the file.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name (file stem).
    pub scenario: String,
    /// Configuration file, as the scenario names it.
    pub config: String,
    /// Number of struts.
    pub n_struts: usize,
    /// Strut fidelity (`vip_model::StrutModel::name`).
    pub strut_model: String,
    /// Controller (`ControllerKind::name`).
    pub controller: String,
    /// Noise seed.
    pub seed: u64,
    /// The failures.
    pub failures: Vec<FailureRecord>,
    /// The scenario's sensor faults (`[[sensor_faults]]`), in file order.
    #[serde(default)]
    pub sensor_faults: Vec<SensorFaultRecord>,
    /// The scenario's CMG failures (`[[cmg_failures]]`), in file order.
    #[serde(default)]
    pub cmg_failures: Vec<CmgFailureRecord>,
    /// Figures of merit (flattened).
    #[serde(flatten)]
    pub figures: Figures,
    /// Simulated time reached, s.
    pub sim_time_s: f64,
    /// Wall-clock time of the run, s (not part of any determinism check).
    pub wall_time_s: f64,
    /// Simulated seconds per wall second.
    pub speed_x_real_time: f64,
    /// False if the run stopped early (see `error`).
    pub complete: bool,
    /// Why the run stopped early.
    pub error: Option<String>,
    /// One-sentence verdict.
    pub verdict: String,
    /// Detections, false alarms, end-stop contacts, lost axes (flattened).
    #[serde(flatten)]
    pub faults: FaultFigures,
    /// Real-time software-in-the-loop runs only: latency, deadline misses, jitter
    /// (`FswLink::realtime_summary`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub realtime: Option<crate::link::timing::TimingFigures>,
    /// Processor-in-the-loop runs only: the board's instructions per tick, the worst
    /// tick, deadline misses (`FswLink::target_summary`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<crate::link::pil::TargetFigures>,
    /// The scenario's `[environment]`, if it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub environment: Option<EnvironmentRecord>,
    /// Joint-limit and clearance contacts: only for configurations that model them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts: Option<crate::run::contacts::ContactFigures>,
    /// The flight software's mode at the start and at each change: `[{"t_s", "mode"}]`
    /// (`vip_fsw::Mode::name`).
    #[serde(default)]
    pub mode_history: Vec<ModeRecord>,
    /// The flight software's command counters at the end: scenarios with `[[commands]]`
    /// only (the in-process link reports them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub commands: Option<CommandRecord>,
    /// Events the flight software reported (each a line of `events.csv`).
    #[serde(default)]
    pub events_reported: usize,
    /// Events the flight software could not fit into its telemetry (lost to the ground).
    #[serde(default)]
    pub events_lost: u64,
}

/// A mode the flight software entered, and when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeRecord {
    /// Time of the first command in the mode, s.
    pub t_s: f64,
    /// The mode (`vip_fsw::Mode::name`).
    pub mode: String,
}

/// The command counters of the flight software (`vip_fsw::CommandCounters`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CommandRecord {
    /// Commands accepted into the queue.
    pub accepted: u32,
    /// Commands refused, when submitted or when due.
    pub rejected: u32,
    /// Commands executed.
    pub executed: u32,
    /// The reason of the last refusal (`vip_fsw::Reject::name`), if any.
    pub last_reject: Option<String>,
    /// The command refused last (`vip_fsw::Opcode::name`), if any.
    pub last_rejected_command: Option<String>,
}

impl CommandRecord {
    /// The record of `c`.
    pub fn of(c: &vip_fsw::CommandCounters) -> Self {
        Self {
            accepted: c.accepted,
            rejected: c.rejected,
            executed: c.executed,
            last_reject: vip_fsw::Reject::from_code(c.last_reject).map(|r| r.name().to_string()),
            last_rejected_command: vip_fsw::Opcode::from_code(c.last_reject_opcode).map(|o| o.name().to_string()),
        }
    }
}

/// The environment as the summary records it: the orbit (rate and period, and the
/// altitude if the scenario gives it) and the external torques on the bus.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvironmentRecord {
    /// Orbit altitude, km, if the scenario gives the orbit by its altitude.
    pub orbit_altitude_km: Option<f64>,
    /// Orbit rate `n`, rad/s (no orbit: absent).
    pub orbit_rate_rad_s: Option<f64>,
    /// Orbit period `2 pi / n`, s.
    pub orbit_period_s: Option<f64>,
    /// Argument of latitude at t = 0, deg.
    pub orbit_phase_deg: Option<f64>,
    /// Constant external torque on the bus, bus frame, N m.
    pub external_torque_nm: [f64; 3],
    /// Periodic torque on the bus: amplitude (bus frame, N m), period (s), phase (deg).
    pub periodic_torque_nm: Option<[f64; 3]>,
    /// Its period, s.
    pub periodic_torque_period_s: Option<f64>,
    /// Its phase, deg.
    pub periodic_torque_phase_deg: Option<f64>,
}

impl EnvironmentRecord {
    /// The record of `e`.
    pub fn of(e: &crate::input::scenario::EnvironmentSettings) -> Self {
        let (orbit, periodic) = (e.model.orbit, e.model.periodic_torque_bus);
        Self {
            orbit_altitude_km: e.orbit_altitude_km,
            orbit_rate_rad_s: orbit.map(|o| o.rate_rad_s),
            orbit_period_s: orbit.map(|o| o.period_s()),
            orbit_phase_deg: orbit.map(|o| o.phase_rad.to_degrees()),
            external_torque_nm: e.model.torque_bus_nm.into(),
            periodic_torque_nm: periodic.map(|p| p.amplitude_nm.into()),
            periodic_torque_period_s: periodic.map(|p| p.period_s),
            periodic_torque_phase_deg: periodic.map(|p| p.phase_rad.to_degrees()),
        }
    }
}

impl Summary {
    /// Writes `dir/summary.json` (pretty, with a final newline).
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        let path = dir.join(SUMMARY_FILE);
        let mut f = BufWriter::new(File::create(&path).with_context(|| format!("creating {}", path.display()))?);
        serde_json::to_writer_pretty(&mut f, self).with_context(|| format!("writing {}", path.display()))?;
        writeln!(f)?;
        f.flush().with_context(|| format!("writing {}", path.display()))
    }

    /// Reads `dir/summary.json`; errors name the file (and serde's line and column).
    pub fn read(dir: &Path) -> anyhow::Result<Self> {
        let path = dir.join(SUMMARY_FILE);
        let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{}: not a summary of this program", path.display()))
    }
}

/// Reads an `f64` that serde_json wrote as `null` because it was not finite, as NaN.
pub(crate) fn nan_if_null<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// What the verdict adds when the flight software reported lost axes.
pub(crate) fn lost_axes_note(f: &FaultFigures) -> String {
    if f.lost_axes.is_empty() {
        return String::new();
    }
    let axes: Vec<String> =
        f.lost_axes.iter().map(|l| format!("[{:.3}, {:.3}, {:.3}] (strut {})", l.axis[0], l.axis[1], l.axis[2], l.strut)).collect();
    format!(
        " Lost axis {}: its error reached {:.4} deg; the controllable axes hold {:.5} deg RMS over the last 20 %.",
        axes.join(", "),
        f.lost_axis_error_max_deg,
        f.controllable_pointing_error_rms_deg
    )
}

/// `strut 1 fractured at 0 s`, `strut 2 stiffness-loss 0.5 over 10 s at 20 s`.
fn failure_words(f: &vip_model::Failure) -> String {
    let mut what = format!("strut {} {}", f.strut, f.kind);
    if let Some(x) = f.fraction {
        what += &format!(" {x}");
    }
    if let Some(r) = f.ramp_s {
        what += &format!(" over {r} s");
    }
    format!("{what} at {} s", f.at_s)
}

pub(crate) fn verdict(f: &Figures, error: Option<&str>, failures: &[vip_model::Failure]) -> String {
    let what = if failures.is_empty() {
        "nominal platform".to_string()
    } else {
        failures.iter().map(failure_words).collect::<Vec<_>>().join(", ")
    };
    if let Some(e) = error {
        return format!("{what}: the run stopped early ({e}); the attitude is not stabilised.");
    }
    match (f.stable, f.settling_time_s) {
        (true, Some(ts)) => format!(
            "{what}: attitude stabilised, settled to 0.01 deg at {ts:.1} s; residual {:.4} deg RMS, rotor-band torque on the bus {:.3e} N m RMS.",
            f.pointing_error_rms_deg, f.rotor_band_torque_rms_nm
        ),
        (true, None) => format!(
            "{what}: attitude bounded ({:.4} deg max over the last 20 %) but not within 0.01 deg at the end.",
            f.pointing_error_max_deg
        ),
        (false, _) => format!(
            "{what}: attitude NOT stabilised: error {:.3} deg max over the last 20 % of the run, or growing.",
            f.pointing_error_max_deg
        ),
    }
}

/// A summary of a made-up run, for the tests of what reads summaries.
#[cfg(test)]
pub(crate) fn sample(pointing_error_rms_deg: f64) -> Summary {
    use crate::run::fault_metrics::{Contacts, Detection, LostAxis};
    Summary {
        scenario: "s".into(),
        config: "c.toml".into(),
        n_struts: 6,
        strut_model: "massless".into(),
        controller: "baseline".into(),
        seed: 3,
        failures: vec![
            FailureRecord { strut: 2, kind: "fractured".into(), at: 20.0, fraction: None, ramp_s: None },
            FailureRecord { strut: 3, kind: "stiffness-loss".into(), at: 20.0, fraction: Some(0.5), ramp_s: Some(10.0) },
        ],
        sensor_faults: vec![SensorFaultRecord {
            sensor: "load-cell-2".into(),
            kind: "bias".into(),
            at: 5.0,
            value: Some(0.5),
            duration_s: None,
        }],
        cmg_failures: vec![CmgFailureRecord { cmg: 2, kind: "gimbal-rate-bias".into(), at: 6.0, value: Some(0.01) }],
        figures: Figures {
            stable: false,
            settling_time_s: None,
            pointing_error_rms_deg,
            pointing_error_max_deg: f64::INFINITY,
            rate_jitter_rms_rad_s: 1e-6,
            rotor_band_torque_rms_nm: 0.5,
            max_bus_disturbance_torque_nm: 0.25,
            final_attitude_error_deg: 0.75,
            max_platform_rotation_deg: f64::NAN,
        },
        sim_time_s: 12.5,
        wall_time_s: 0.1,
        speed_x_real_time: 125.0,
        complete: false,
        error: Some("diverged".into()),
        verdict: "v".into(),
        faults: FaultFigures {
            detections: vec![Detection { strut: 2, kind: "fractured".into(), onset_s: 20.0, detected_s: 20.011, latency_ms: 11.0 }],
            false_alarms: vec![],
            end_stop_contacts: Contacts { count: 1, total_time_s: 0.002, after_detection: 0 },
            lost_axes: vec![LostAxis { strut: 2, axis: [0.0, 0.6, 0.8] }],
            sensor_detections: Vec::new(),
            cmg_detections: Vec::new(),
            unit_false_alarms: Vec::new(),
            controllable_pointing_error_rms_deg: f64::NAN,
            controllable_pointing_error_max_deg: 0.0,
            lost_axis_error_max_deg: 0.0,
            lost_axis_error_end_deg: 0.0,
        },
        realtime: None,
        target: None,
        environment: None,
        contacts: None,
        mode_history: Vec::new(),
        commands: None,
        events_reported: 0,
        events_lost: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What is written is read back, non-finite figures (written as `null`) as NaN, and
    /// written again to the same text.
    #[test]
    fn round_trip() {
        let s = sample(f64::NAN);
        let text = serde_json::to_string_pretty(&s).unwrap();
        assert!(text.contains("\"pointing_error_rms_deg\": null") && !text.contains("realtime"), "{text}");
        // Absent fraction and ramp are left out: a fracture's record keeps its three keys.
        assert!(text.contains("\"at\": 20.0\n    },") && text.contains("\"ramp_s\": 10.0"), "{text}");
        let back: Summary = serde_json::from_str(&text).unwrap();
        assert!(back.figures.pointing_error_rms_deg.is_nan() && back.figures.pointing_error_max_deg.is_nan());
        assert!(back.faults.controllable_pointing_error_rms_deg.is_nan());
        assert_eq!(back.failures, s.failures);
        assert_eq!(serde_json::to_string_pretty(&back).unwrap(), text);
        let mut rt = sample(0.5);
        rt.realtime = Some(crate::link::timing::TimingFigures {
            paced: None,
            round_trip_us: crate::link::timing::RoundTripUs { max: Some(9.5), median: Some(3.25), p99: Some(7.0) },
            ticks: 10,
            ticks_per_s: 1000.0,
            wall_time_s: 0.01,
        });
        let back: Summary = serde_json::from_str(&serde_json::to_string(&rt).unwrap()).unwrap();
        assert_eq!(back.realtime, rt.realtime);
        assert_eq!(back.figures.pointing_error_rms_deg, 0.5);
    }
}
