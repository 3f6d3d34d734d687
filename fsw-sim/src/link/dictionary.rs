//! The ground dictionary: what a ground tool needs to command the flight software and
//! decode its link without reading its source, generated from the code itself (in the
//! spirit of F Prime's JSON dictionary): the commands with their stable opcodes, their
//! fields and what each means, the reject reasons and the parameter table's words; the
//! wire messages with every field's type, offset and meaning (from
//! [`crate::link::layout`]); the events with their stable ids and what their two numbers
//! and their unit byte mean; and every enumeration a field or an event value carries
//! (mode, strut health, fault kinds, sensor and CMG findings, sensor codes, estimator
//! status, safe causes, opcodes, reject reasons), each listed by asking the code for the
//! name of every possible wire value.
//!
//! `fsw-sim dictionary` prints it; `docs/dictionary.json` is its committed rendering,
//! kept fresh by `tests/dictionary.rs`.

use std::mem::{offset_of, size_of};

use serde::Serialize;
use vip_fsw::commands::{Command, Opcode, PARAM_TABLE_WORDS, Reject};
use vip_fsw::estimator::EstimateStatus;
use vip_fsw::events::{EventCode, Severity};
use vip_fsw::fdi::{FaultKind, SensorFaultKind};
use vip_fsw::frame::Mode;
use vip_fsw::modes::SafeCause;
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
    /// The ground commands.
    pub commands: Commands,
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

/// The ground commands: the command's byte layout, each opcode, the parameter table.
#[derive(Debug, Clone, Serialize)]
pub struct Commands {
    /// `vip_fsw::commands::Command`: its size and fields (little-endian, `repr(C)`).
    pub format: MessageDef,
    /// Each opcode.
    pub opcodes: Vec<OpcodeDef>,
    /// The parameter table's words, in order (`table-write` loads them).
    pub table_words: Vec<&'static str>,
    /// How the table's CRC is computed.
    pub table_crc: &'static str,
}

/// One opcode.
#[derive(Debug, Clone, Serialize)]
pub struct OpcodeDef {
    /// Its stable number (`Command.opcode`).
    pub opcode: u8,
    /// Its name.
    pub name: &'static str,
    /// What it does.
    pub does: &'static str,
    /// What `arg` holds.
    pub arg: &'static str,
    /// What `count` holds.
    pub count: &'static str,
    /// What `offset` and `words` hold.
    pub words: &'static str,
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

/// The enumeration `name` of every code in `0..=255` that `name_of` names.
fn named(name: &'static str, used_in: &'static str, name_of: impl Fn(u8) -> Option<&'static str>) -> EnumDef {
    EnumDef { name, used_in, values: codes(|c| name_of(c).map(str::to_string)) }
}

/// Every code in `0..=255` a decoder knows, with its name.
fn codes(name: impl Fn(u8) -> Option<String>) -> Vec<EnumValue> {
    (0..=u8::MAX).filter_map(|code| name(code).map(|name| EnumValue { code, name })).collect()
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
        EventCode::SafeEntry => ("none (0)", ["cause (enum SafeCause)", "what tripped it: ticks, rad, or the CMGs left; 0 when commanded"]),
        EventCode::CommandRejected => ("none (0)", ["opcode (enum Opcode)", "reason (enum Reject)"]),
        EventCode::CommandExecuted => ("none (0)", ["opcode (enum Opcode)", "the command's arg: strut, sensor code, mode, flag"]),
        EventCode::TableActivated => ("none (0)", ["table id", "its CRC-32, low 16 bits"]),
    }
}

/// What an opcode does and what its fields hold (`vip_fsw::commands`' table):
/// `(does, arg, count, words)`.
fn opcode_meaning(o: Opcode) -> (&'static str, &'static str, &'static str, &'static str) {
    const NONE: &str = "0";
    match o {
        Opcode::FdiReset => {
            ("clear a strut's latched decision (the failure set, the law and the lost axis follow)", "strut, 1-based", NONE, NONE)
        }
        Opcode::FdiInhibit => ("a strut's monitor off or on", "strut, 1-based", "1 inhibit, 0 allow", NONE),
        Opcode::SensorReset => ("clear a sensor's isolation", "sensor code (enum SensorRef)", NONE, NONE),
        Opcode::SensorInhibit => {
            ("a sensor never isolated, or again", "sensor code: bus gyro, up gyro, star tracker", "1 inhibit, 0 allow", NONE)
        }
        Opcode::ModeSafe => ("enter safe mode", NONE, NONE, NONE),
        Opcode::ExitSafe => ("leave safe mode", "mode to enter: 2 nominal, 3 degraded (enum Mode)", NONE, NONE),
        Opcode::Dither => ("the strut monitor's dither on or off", NONE, "1 on, 0 off", NONE),
        Opcode::Target => ("a new target attitude q_inertial_from_target", NONE, NONE, "words[0..4]: w, x, y, z as f32 bit patterns"),
        Opcode::TableBegin => ("open the staging parameter table", NONE, NONE, "words[0]: the table id"),
        Opcode::TableWrite => {
            ("write words of the staging table", NONE, "words to write, 1 to 4", "offset: first table word; words[0..count]: the values")
        }
        Opcode::TableCommit => {
            ("check the staging table and activate it at the next tick boundary", NONE, NONE, "words[0]: the CRC-32 of the table")
        }
    }
}

/// The parameter table's words (`vip_fsw::commands`' table).
const TABLE_WORDS: [&str; PARAM_TABLE_WORDS] = [
    "table id (u32)",
    "PD kp, bus x, N m (f32)",
    "PD kp, bus y, N m (f32)",
    "PD kp, bus z, N m (f32)",
    "PD kd, bus x, N m s/rad (f32)",
    "PD kd, bus y, N m s/rad (f32)",
    "PD kd, bus z, N m s/rad (f32)",
    "FDI energy threshold (f32)",
    "FDI matched-filter threshold, sigmas (f32)",
    "FDI debounce, ticks (u32)",
    "safe condition: suspect limit, ticks (u32)",
    "safe condition: estimator stale limit, ticks (u32)",
    "safe condition: lost-axis limit, rad (f32)",
    "safe mode's momentum limit, N m s (f32)",
    "safe condition: fewest usable CMGs (u32)",
];

fn command_format() -> MessageDef {
    let f = |name, ty: &str, count, offset, size, doc| FieldDef { name, ty: ty.to_string(), count, offset, size, doc };
    MessageDef {
        name: "Command",
        type_name: "vip_fsw::commands::Command".to_string(),
        size: size_of::<Command>(),
        align: std::mem::align_of::<Command>(),
        fields: vec![
            f("at_tick", "u64", None, offset_of!(Command, at_tick), 8, "tick to run at; 0: the next step"),
            f("opcode", "u8", None, offset_of!(Command, opcode), 1, "enum Opcode"),
            f("arg", "u8", None, offset_of!(Command, arg), 1, "strut (1-based), sensor code or mode code (per opcode)"),
            f("count", "u8", None, offset_of!(Command, count), 1, "flag (0 or 1) or word count (per opcode)"),
            f("pad", "u8", None, offset_of!(Command, pad), 1, "zero"),
            f("offset", "u32", None, offset_of!(Command, offset), 4, "first word of a table write"),
            f("words", "u32", Some(4), offset_of!(Command, words), 16, "payload (per opcode)"),
        ],
    }
}

/// The dictionary of this build.
pub fn dictionary() -> Dictionary {
    let enums = vec![
        named("Mode", "CommandMsg.mode, TelemetryMsg.mode, mode-change values", |c| Mode::from_code(c).map(Mode::name)),
        named("StrutHealth", "TelemetryMsg.strut_health", health_name),
        named("Severity", "EventEntry.severity", severity_name),
        named("FaultKind", "fault-isolated values[0]", |c| FaultKind::from_code(c).map(FaultKind::name)),
        named("SensorFaultKind", "sensor-fault values[0]", |c| SensorFaultKind::from_code(c).map(SensorFaultKind::name)),
        named("SensorFinding", "sensor-isolated values[0]", |c| SensorFinding::from_code(c).map(SensorFinding::name)),
        named("CmgFinding", "cmg-fault values[0]", |c| CmgFinding::from_code(c).map(CmgFinding::name)),
        EnumDef {
            name: "SensorRef",
            used_in: "sensor-isolated unit (EventEntry.strut)",
            values: codes(|c| SensorRef::from_code(c).map(sensor_name)),
        },
        named("SafeCause", "safe-entry values[0]", |c| SafeCause::from_code(c).map(SafeCause::name)),
        named("Opcode", "Command.opcode, command events values[0]", |c| Opcode::from_code(c).map(Opcode::name)),
        named("Reject", "command-rejected values[1], the command counters' last reject", |c| Reject::from_code(c).map(Reject::name)),
        named("EstimateStatus", "estimator-status values", |c| EstimateStatus::from_code(c).map(EstimateStatus::name)),
    ];
    let commands = Commands {
        format: command_format(),
        opcodes: Opcode::ALL
            .iter()
            .map(|&o| {
                let (does, arg, count, words) = opcode_meaning(o);
                OpcodeDef { opcode: o as u8, name: o.name(), does, arg, count, words }
            })
            .collect(),
        table_words: TABLE_WORDS.to_vec(),
        table_crc: "CRC-32 (IEEE 802.3: reflected, polynomial 0xEDB88320, initial and final XOR 0xFFFFFFFF) of the words' little-endian bytes",
    };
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
        commands,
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
        assert_eq!(modes.iter().map(|v| v.name.as_str()).collect::<Vec<_>>(), ["standby", "baseline", "nominal", "degraded", "safe"]);
        assert_eq!(d.commands.opcodes.len(), Opcode::ALL.len());
        // The command's fields tile it, as a wire message's do.
        let mut at = 0;
        for f in &d.commands.format.fields {
            assert_eq!(f.offset, at, "Command.{}", f.name);
            at += f.size;
        }
        assert_eq!(at, d.commands.format.size);
        // Every reject reason has a name.
        assert_eq!(d.enums.iter().find(|e| e.name == "Reject").unwrap().values.len(), 14);
        // Every strut and CMG sensor of the largest platform has a code.
        let sensors = &d.enums.iter().find(|e| e.name == "SensorRef").unwrap().values;
        assert_eq!(sensors.len(), 3 + 2 * vip_msgs::MAX_STRUTS + 2 * vip_msgs::NUM_CMGS);
    }
}
