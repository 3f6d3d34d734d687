//! The ground dictionary: what a ground tool needs to decode the flight software's link
//! without reading its source, generated from the code itself (in the spirit of F Prime's
//! JSON dictionary): the wire messages with every field's type, offset and meaning (from
//! [`crate::link::layout`]), the events with their stable ids and what their two numbers
//! and their unit byte mean, and every enumeration a field or an event value carries
//! (mode, strut health, fault kinds, sensor and CMG findings, sensor codes, estimator
//! status), each listed by asking the code for the name of every possible wire value.
//!
//! `fsw-sim dictionary` prints it; `docs/dictionary.json` is its committed rendering,
//! kept fresh by `tests/dictionary.rs`.

use serde::Serialize;
use vip_fsw::estimator::EstimateStatus;
use vip_fsw::events::{EventCode, Severity};
use vip_fsw::fdi::{FaultKind, SensorFaultKind};
use vip_fsw::frame::Mode;
use vip_fsw::sensor_ref::{CmgFinding, SensorFinding, SensorRef};
use vip_msgs::health;

use crate::fsw::fdi_params::sensor_name;
use crate::link::layout;

/// The whole dictionary.
#[derive(Debug, Clone, Serialize)]
pub struct Dictionary {
    /// What it describes.
    pub metadata: Metadata,
    /// The enumerations, by name.
    pub enums: Vec<EnumDef>,
    /// The events of the log.
    pub events: Vec<EventDef>,
    /// The wire messages (telemetry among them), in the link's order.
    pub messages: Vec<MessageDef>,
}

/// What the dictionary describes.
#[derive(Debug, Clone, Serialize)]
pub struct Metadata {
    /// The flight software's crate version.
    pub fsw_version: &'static str,
    /// `vip_msgs::PROTOCOL_VERSION`.
    pub protocol_version: u32,
    /// Byte order of every number on the wire.
    pub byte_order: &'static str,
}

/// An enumeration: its wire values and their names.
#[derive(Debug, Clone, Serialize)]
pub struct EnumDef {
    /// Its name (the Rust type's, or the field it decodes).
    pub name: &'static str,
    /// Where it appears on the wire.
    pub used_in: &'static str,
    /// Every defined value.
    pub values: Vec<EnumValue>,
}

/// One value of an enumeration.
#[derive(Debug, Clone, Serialize)]
pub struct EnumValue {
    /// The wire code.
    pub code: u8,
    /// Its name.
    pub name: String,
}

/// An event code.
#[derive(Debug, Clone, Serialize)]
pub struct EventDef {
    /// Its stable id (`EventEntry.code`).
    pub id: u8,
    /// Its name.
    pub name: &'static str,
    /// What `EventEntry.strut` holds for this event.
    pub unit: &'static str,
    /// What `EventEntry.values[0]` and `[1]` mean, with units.
    pub values: [&'static str; 2],
}

/// A wire message.
#[derive(Debug, Clone, Serialize)]
pub struct MessageDef {
    /// The Rust type (`vip_msgs`).
    pub name: &'static str,
    /// Its pinned type name (a changed layout changes it).
    pub type_name: String,
    /// Bytes.
    pub size: usize,
    /// Alignment, bytes.
    pub align: usize,
    /// Its fields, in order; they tile the message.
    pub fields: Vec<FieldDef>,
}

/// A field of a wire message.
#[derive(Debug, Clone, Serialize)]
pub struct FieldDef {
    /// Field name.
    pub name: &'static str,
    /// Element type (`u8` .. `u64`, `f64`, or a message).
    #[serde(rename = "type")]
    pub ty: String,
    /// Elements, if an array.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// Byte offset in the message.
    pub offset: usize,
    /// Bytes.
    pub size: usize,
    /// What it is (unit, frame).
    pub doc: &'static str,
}

/// Every code in `0..=255` a decoder knows, with its name.
fn codes(name: impl Fn(u8) -> Option<String>) -> Vec<EnumValue> {
    (0..=u8::MAX).filter_map(|code| name(code).map(|name| EnumValue { code, name })).collect()
}

fn mode_name(m: Mode) -> &'static str {
    match m {
        Mode::Standby => "standby",
        Mode::Baseline => "baseline",
        Mode::Nominal => "nominal",
        Mode::Degraded => "degraded",
    }
}

fn health_name(code: u8) -> Option<&'static str> {
    Some(match code {
        health::HEALTHY => "healthy",
        health::SUSPECT => "suspect",
        health::FRACTURED => "fractured",
        health::STUCK => "stuck",
        health::ACTUATOR_LOST => "actuator-lost",
        health::STIFFNESS_LOSS => "stiffness-loss",
        health::DAMPING_LOSS => "damping-loss",
        health::SENSOR_FAULT => "sensor-fault",
        _ => return None,
    })
}

fn severity_name(code: u8) -> Option<&'static str> {
    [Severity::Info, Severity::Warning, Severity::Critical].into_iter().find(|s| *s as u8 == code).map(Severity::name)
}

/// What an event's unit byte and two values mean (the table of `vip_fsw::events::EventCode`).
fn event_meaning(code: EventCode) -> (&'static str, [&'static str; 2]) {
    match code {
        EventCode::FaultDetected => {
            ("strut", ["residual energy statistic, sum r^2 / sigma_r^2 (dimensionless)", "matched-filter statistic, sigmas"])
        }
        EventCode::FaultIsolated => ("strut", ["fault kind (enum FaultKind)", "load-cell statistic, sum f^2 / sigma_f^2"]),
        EventCode::FaultCleared => ("strut", ["residual energy statistic", "0"]),
        EventCode::SensorFault => ("strut", ["sensor fault kind (enum SensorFaultKind)", "the offending reading: m, N, or ticks stale"]),
        EventCode::SensorRecovered => ("strut", ["0", "0"]),
        EventCode::ModeChange => ("none (0)", ["new mode (enum Mode)", "old mode (enum Mode)"]),
        EventCode::AxisLost => ("strut", ["x of the lost axis (unit vector, bus frame)", "y of the lost axis"]),
        EventCode::Overrun => ("none (0)", ["ticks missed", "0"]),
        EventCode::EstimatorRejected => (
            "none (0)",
            [
                "what: 1 gyro implausible, 2 star-tracker outlier (gated), 3 star-tracker quaternion malformed",
                "gyro: the reading, rad/s; star outlier: its normalised innovation, sigmas; else 0",
            ],
        ),
        EventCode::EstimatorStatus => ("none (0)", ["new status (enum EstimateStatus)", "old status (enum EstimateStatus)"]),
        EventCode::SensorIsolated => {
            ("sensor (enum SensorRef)", ["finding (enum SensorFinding)", "the size of what was found, sensor units, or 0"])
        }
        EventCode::CmgFault => ("CMG, 1-based", ["finding (enum CmgFinding)", "the size of what was found, rad/s, or 0"]),
    }
}

/// The dictionary of this build.
pub fn dictionary() -> Dictionary {
    let enums = vec![
        EnumDef {
            name: "Mode",
            used_in: "CommandMsg.mode, TelemetryMsg.mode, mode-change values",
            values: codes(|c| Mode::from_code(c).map(|m| mode_name(m).to_string())),
        },
        EnumDef { name: "StrutHealth", used_in: "TelemetryMsg.strut_health", values: codes(|c| health_name(c).map(str::to_string)) },
        EnumDef { name: "Severity", used_in: "EventEntry.severity", values: codes(|c| severity_name(c).map(str::to_string)) },
        EnumDef {
            name: "FaultKind",
            used_in: "fault-isolated values[0]",
            values: codes(|c| FaultKind::from_code(c).map(|k| k.name().to_string())),
        },
        EnumDef {
            name: "SensorFaultKind",
            used_in: "sensor-fault values[0]",
            values: codes(|c| SensorFaultKind::from_code(c).map(|k| k.name().to_string())),
        },
        EnumDef {
            name: "SensorFinding",
            used_in: "sensor-isolated values[0]",
            values: codes(|c| SensorFinding::from_code(c).map(|k| k.name().to_string())),
        },
        EnumDef {
            name: "CmgFinding",
            used_in: "cmg-fault values[0]",
            values: codes(|c| CmgFinding::from_code(c).map(|k| k.name().to_string())),
        },
        EnumDef {
            name: "SensorRef",
            used_in: "sensor-isolated unit (EventEntry.strut)",
            values: codes(|c| SensorRef::from_code(c).map(sensor_name)),
        },
        EnumDef {
            name: "EstimateStatus",
            used_in: "estimator-status values",
            values: codes(|c| EstimateStatus::from_code(c).map(|s| s.name().to_string())),
        },
    ];
    let events = EventCode::ALL
        .iter()
        .map(|&c| {
            let (unit, values) = event_meaning(c);
            EventDef { id: c.code(), name: c.name(), unit, values }
        })
        .collect();
    let messages = layout::messages()
        .into_iter()
        .map(|m| MessageDef {
            name: m.rust,
            type_name: m.type_name,
            size: m.size,
            align: m.align,
            fields: m
                .fields
                .into_iter()
                .map(|f| FieldDef { name: f.name, ty: f.elem.rust, count: f.count, offset: f.offset, size: f.size, doc: f.doc })
                .collect(),
        })
        .collect();
    Dictionary {
        metadata: Metadata {
            fsw_version: env!("CARGO_PKG_VERSION"),
            protocol_version: vip_msgs::PROTOCOL_VERSION,
            byte_order: "little-endian",
        },
        enums,
        events,
        messages,
    }
}

/// The dictionary as pretty JSON, with a final newline (the committed file's text).
pub fn json() -> String {
    let mut s = serde_json::to_string_pretty(&dictionary()).unwrap_or_default();
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_event_and_enum_value_is_listed_once() {
        let d = dictionary();
        assert_eq!(d.events.len(), EventCode::ALL.len());
        let mut ids: Vec<u8> = d.events.iter().map(|e| e.id).collect();
        ids.dedup();
        assert_eq!(ids.len(), d.events.len(), "event ids repeat");
        let modes = &d.enums.iter().find(|e| e.name == "Mode").unwrap().values;
        assert_eq!(modes.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(), ["standby", "baseline", "nominal", "degraded"]);
        // Every strut and CMG sensor of the largest platform has a code.
        let sensors = &d.enums.iter().find(|e| e.name == "SensorRef").unwrap().values;
        assert_eq!(sensors.len(), 3 + 2 * vip_msgs::MAX_STRUTS + 2 * vip_msgs::NUM_CMGS);
    }
}
