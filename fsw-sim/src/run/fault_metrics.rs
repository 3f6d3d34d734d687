//! Figures of a run's strut failures, taken on the plant side: what the flight software
//! detected (from its telemetry events, so a software-in-the-loop run counts the same),
//! false alarms, end-stop contacts of the plant, the lost axes and the pointing error
//! about the axes that remain controllable.
//!
//! - a **detection** is the first `FaultIsolated` event of a strut that failed in the
//!   scenario, of the right kind, at or after its onset; `detected_s` is the tick time.
//!   The FDI of vip-fsw names two kinds: its `fractured` matches a scenario failure
//!   `fractured` or `fractured-captive` (the strut transmits no force law in both; the
//!   FDI cannot tell whether stops remain), its `stuck` matches `stuck`;
//! - a **false alarm** is any other `FaultIsolated` event (a healthy strut, the wrong
//!   kind, a repeat, or before the onset). When the strut does have a scenario failure
//!   at or before the event (of another kind, or already detected), the alarm says
//!   which (`failed_as`). That is
//!   the rule for the kinds the FDI has no name for yet (`actuator-lost`,
//!   `stiffness-loss`, `damping-loss`; their isolation is issue 13's): an isolation of
//!   such a strut is not a detection, because what the FDI reports (and what the
//!   fault-aware controller then does, dropping the strut or taking it as frozen) is not
//!   what happened; it is listed as a false alarm *of a failed strut*, not of a healthy
//!   one, so a reader can tell the two apart. Not being isolated is not counted against
//!   these kinds (no missed detections are counted for any kind);
//! - an **end-stop contact** starts at a base tick where some strut's end-stop force is
//!   non-zero and was zero at the tick before; its time is counted in base ticks;
//!   `after_detection` counts the contacts that begin after the last detection;
//! - a **lost axis** comes with each detected fracture that leaves a mechanism: the
//!   mechanism's lost axis, computed before the run (`run::prepare`); the controllable
//!   pointing error is the attitude error without its components along the lost axes,
//!   over the same last 20 % as the pointing error (`metrics`).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use vip_fsw::events::EventCode;
use vip_fsw::{CmgFinding, FaultKind, SensorFinding, SensorRef};
use vip_model::Failure;
use vip_model::dynamics::Evaluation;
use vip_msgs::TelemetryMsg;

use crate::analysis::mechanism::Mechanism;
use crate::fsw::fdi_params::sensor_name;
use crate::run::metrics::{Rms, WINDOW_FRACTION};
use crate::run::summary::nan_if_null;

/// One detection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// Strut id.
    pub strut: u8,
    /// `fractured` or `stuck` (`vip_fsw::FaultKind::name`).
    pub kind: String,
    /// Onset in the scenario, s.
    pub onset_s: f64,
    /// Tick time of the isolation, s.
    pub detected_s: f64,
    /// Latency, ms.
    pub latency_ms: f64,
}

/// One false alarm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FalseAlarm {
    /// Strut id.
    pub strut: u8,
    /// The kind reported (`vip_fsw::FaultKind::name`).
    pub kind: String,
    /// When, s.
    pub at_s: f64,
    /// The scenario's kind of this strut's failure, when it had one at or before the
    /// event (a failed strut isolated under another name); absent for a healthy strut.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed_as: Option<String>,
}

/// One isolated sensor fault of a sensor that has a scenario fault at or before it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorDetection {
    /// The sensor, as named in scenario files (`load-cell-3`, `bus-gyro`, ...).
    pub sensor: String,
    /// What the flight software found (`vip_fsw::SensorFinding::name`).
    pub kind: String,
    /// Onset of the scenario's fault, s.
    pub onset_s: f64,
    /// Tick time of the isolation, s.
    pub detected_s: f64,
}

/// One isolated CMG fault of a CMG that has a scenario failure at or before it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CmgDetection {
    /// CMG id, 1 to 4.
    pub cmg: u8,
    /// What the flight software found (`vip_fsw::CmgFinding::name`).
    pub kind: String,
    /// Onset of the scenario's failure, s.
    pub onset_s: f64,
    /// Tick time of the isolation, s.
    pub detected_s: f64,
}

/// An isolation of a sensor or CMG without a scenario fault at or before it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitFalseAlarm {
    /// The sensor's name or `cmg-N`.
    pub unit: String,
    /// What the flight software found.
    pub kind: String,
    /// When, s.
    pub at_s: f64,
}

/// The FDI's kind `isolated` names the scenario's kind `failed`.
pub fn kinds_match(isolated: FaultKind, failed: vip_model::FailureKind) -> bool {
    use vip_model::FailureKind as F;
    match isolated {
        FaultKind::Fractured => matches!(failed, F::Fractured | F::FracturedCaptive),
        FaultKind::Stuck => failed == F::Stuck,
        FaultKind::ActuatorLost => failed == F::ActuatorLost,
        FaultKind::StiffnessLoss => failed == F::StiffnessLoss,
        FaultKind::DampingLoss => failed == F::DampingLoss,
    }
}

/// End-stop contacts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Contacts {
    /// Contacts (rising edges over all struts).
    pub count: u32,
    /// Total time with some strut in contact, s.
    pub total_time_s: f64,
    /// Contacts that began after the last detection.
    pub after_detection: u32,
}

/// A lost axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LostAxis {
    /// The fractured strut.
    pub strut: u8,
    /// Unit axis, bus frame.
    pub axis: [f64; 3],
}

/// The failure figures of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultFigures {
    /// Detections.
    pub detections: Vec<Detection>,
    /// False alarms.
    pub false_alarms: Vec<FalseAlarm>,
    /// End-stop contacts.
    pub end_stop_contacts: Contacts,
    /// Lost axes.
    pub lost_axes: Vec<LostAxis>,
    /// Sensor faults isolated (the first isolation of each faulty sensor after its onset).
    #[serde(default)]
    pub sensor_detections: Vec<SensorDetection>,
    /// CMG faults isolated (the first isolation of each failed CMG after its onset).
    #[serde(default)]
    pub cmg_detections: Vec<CmgDetection>,
    /// Sensor or CMG isolations without a scenario fault of that unit at or before them
    /// (a repeat of a detected unit is not listed).
    #[serde(default)]
    pub unit_false_alarms: Vec<UnitFalseAlarm>,
    /// RMS of the error without the lost axes, last 20 %, deg.
    #[serde(deserialize_with = "nan_if_null")]
    pub controllable_pointing_error_rms_deg: f64,
    /// Maximum of the same, deg.
    #[serde(deserialize_with = "nan_if_null")]
    pub controllable_pointing_error_max_deg: f64,
    /// Largest error about a lost axis over the run, deg.
    #[serde(deserialize_with = "nan_if_null")]
    pub lost_axis_error_max_deg: f64,
    /// The error about the lost axis at the last tick, signed along the axis listed
    /// (several lost axes: the largest in size), deg: with `lost_axis_error_max_deg`,
    /// the lost axis's drift over the run. 0 without a lost axis.
    #[serde(default, deserialize_with = "nan_if_null")]
    pub lost_axis_error_end_deg: f64,
}

/// The tracker.
pub struct FaultTracker {
    failures: Vec<Failure>,
    /// The axis each fracture of the scenario that leaves a mechanism loses, taken
    /// into `lost` when it is detected.
    lost_if_detected: Vec<LostAxis>,
    duration_s: f64,
    tick_s: f64,
    detections: Vec<Detection>,
    false_alarms: Vec<FalseAlarm>,
    /// The scenario's sensor faults: (sensor name, onset s).
    sensor_onsets: Vec<(String, f64)>,
    /// The scenario's CMG failures: (CMG id, onset s).
    cmg_onsets: Vec<(u8, f64)>,
    sensor_detections: Vec<SensorDetection>,
    cmg_detections: Vec<CmgDetection>,
    unit_false_alarms: Vec<UnitFalseAlarm>,
    contacts: Contacts,
    in_contact: bool,
    last_detection_s: Option<f64>,
    lost: Vec<LostAxis>,
    /// The controllable pointing error over the window, deg.
    controllable: Rms,
    max: f64,
    lost_max: f64,
    lost_end: f64,
}

impl FaultTracker {
    /// A tracker for a run with `failures` of `duration_s` with base tick `tick_s`;
    /// `mechanisms` are those of the fractured struts among the failures.
    pub fn new(failures: &[Failure], mechanisms: &[Mechanism], duration_s: f64, tick_s: f64) -> Self {
        Self {
            failures: failures.to_vec(),
            lost_if_detected: mechanisms.iter().map(|m| LostAxis { strut: m.strut, axis: m.lost_axis }).collect(),
            duration_s,
            tick_s,
            detections: Vec::new(),
            false_alarms: Vec::new(),
            sensor_onsets: Vec::new(),
            cmg_onsets: Vec::new(),
            sensor_detections: Vec::new(),
            cmg_detections: Vec::new(),
            unit_false_alarms: Vec::new(),
            contacts: Contacts::default(),
            in_contact: false,
            last_detection_s: None,
            lost: Vec::new(),
            controllable: Rms::default(),
            max: 0.0,
            lost_max: 0.0,
            lost_end: 0.0,
        }
    }

    /// The scenario's sensor faults: `(sensor name, onset s)`.
    pub fn with_sensor_faults(mut self, onsets: Vec<(String, f64)>) -> Self {
        self.sensor_onsets = onsets;
        self
    }

    /// The scenario's CMG failures: `(CMG id, onset s)`.
    pub fn with_cmg_failures(mut self, onsets: Vec<(u8, f64)>) -> Self {
        self.cmg_onsets = onsets;
        self
    }

    /// A `SensorIsolated` or `CmgFault` event at `t` s.
    fn unit_event(&mut self, t: f64, code: u8, unit: u8, finding: f64) {
        let finding = if (0.0..=255.0).contains(&finding) { finding as u8 } else { 0 };
        if code == EventCode::SensorIsolated.code() {
            let kind = SensorFinding::from_code(finding).map_or("unknown", SensorFinding::name).to_string();
            let sensor = SensorRef::from_code(unit).map_or_else(|| format!("sensor-{unit:#04x}"), sensor_name);
            if self.sensor_detections.iter().any(|d| d.sensor == sensor) {
                return;
            }
            match self.sensor_onsets.iter().filter(|(s, at)| *s == sensor && t + 1e-9 >= *at).map(|(_, at)| *at).reduce(f64::min) {
                Some(onset_s) => self.sensor_detections.push(SensorDetection { sensor, kind, onset_s, detected_s: t }),
                None => self.unit_false_alarms.push(UnitFalseAlarm { unit: sensor, kind, at_s: t }),
            }
        } else if code == EventCode::CmgFault.code() {
            let kind = CmgFinding::from_code(finding).map_or("unknown", CmgFinding::name).to_string();
            if self.cmg_detections.iter().any(|d| d.cmg == unit) {
                return;
            }
            match self.cmg_onsets.iter().filter(|(c, at)| *c == unit && t + 1e-9 >= *at).map(|(_, at)| *at).reduce(f64::min) {
                Some(onset_s) => self.cmg_detections.push(CmgDetection { cmg: unit, kind, onset_s, detected_s: t }),
                None => self.unit_false_alarms.push(UnitFalseAlarm { unit: format!("cmg-{unit}"), kind, at_s: t }),
            }
        }
    }

    /// The telemetry of the tick at `t_s`.
    pub fn telemetry(&mut self, t_s: f64, tm: &TelemetryMsg) {
        for e in tm.events() {
            let code = u8::try_from(e.code).ok();
            if code == Some(EventCode::SensorIsolated.code()) || code == Some(EventCode::CmgFault.code()) {
                self.unit_event(e.tick as f64 * self.tick_s, code.unwrap_or(0), e.strut, e.values[0]);
                continue;
            }
            if code != Some(EventCode::FaultIsolated.code()) {
                continue;
            }
            // The kind's wire code, carried exactly as a small whole number.
            let Some(kind) = FaultKind::from_code(e.values[0] as u8).filter(|k| f64::from(k.code()) == e.values[0]) else { continue };
            let strut = e.strut;
            let t = e.tick as f64 * self.tick_s;
            let failed = self.failures.iter().find(|f| f.strut == strut && t + 1e-9 >= f.at_s);
            let matching = failed.filter(|f| kinds_match(kind, f.kind));
            let already = self.detections.iter().any(|d| d.strut == strut);
            match matching {
                Some(f) if !already => {
                    self.detections.push(Detection {
                        strut,
                        kind: kind.name().to_string(),
                        onset_s: f.at_s,
                        detected_s: t,
                        latency_ms: 1e3 * (t - f.at_s),
                    });
                    self.last_detection_s = Some(t_s);
                    if kind == FaultKind::Fractured
                        && let Some(l) = self.lost_if_detected.iter().find(|l| l.strut == strut)
                    {
                        self.lost.push(l.clone());
                    }
                }
                _ => self.false_alarms.push(FalseAlarm {
                    strut,
                    kind: kind.name().to_string(),
                    at_s: t,
                    failed_as: failed.map(|f| f.kind.name().to_string()),
                }),
            }
        }
    }

    /// The plant at the tick at `t_s`: its struts and the attitude error (deg).
    pub fn plant(&mut self, t_s: f64, eval: &Evaluation, err_deg: &Vector3<f64>) {
        let contact = eval.struts.iter().take(eval.n_struts).any(|s| s.end_stop_force_n != 0.0);
        if contact {
            self.contacts.total_time_s += self.tick_s;
            if !self.in_contact {
                self.contacts.count += 1;
                if self.last_detection_s.is_some() {
                    self.contacts.after_detection += 1;
                }
            }
        }
        self.in_contact = contact;
        let mut e = *err_deg;
        let mut end: f64 = 0.0;
        for l in &self.lost {
            let a = Vector3::from(l.axis);
            let about = a.dot(err_deg);
            self.lost_max = self.lost_max.max(about.abs());
            if about.abs() > end.abs() {
                end = about;
            }
            e -= a * a.dot(&e);
        }
        self.lost_end = end;
        if t_s >= (1.0 - WINDOW_FRACTION) * self.duration_s {
            let n = e.norm();
            self.controllable.push(n);
            self.max = self.max.max(n);
        }
    }

    /// The figures.
    pub fn finish(self) -> FaultFigures {
        FaultFigures {
            detections: self.detections,
            false_alarms: self.false_alarms,
            end_stop_contacts: self.contacts,
            lost_axes: self.lost,
            sensor_detections: self.sensor_detections,
            cmg_detections: self.cmg_detections,
            unit_false_alarms: self.unit_false_alarms,
            controllable_pointing_error_rms_deg: self.controllable.value(),
            controllable_pointing_error_max_deg: self.max,
            lost_axis_error_max_deg: self.lost_max,
            lost_axis_error_end_deg: self.lost_end,
        }
    }
}
