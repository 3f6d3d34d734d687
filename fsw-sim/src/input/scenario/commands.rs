//! `[[commands]]`: ground commands to the fault-aware flight software during the run
//! (`vip_fsw::commands`), each sent at its time.
//!
//! ```toml
//! [[commands]]
//! at = 30.0                  # s, in [0, duration]; sent at the first base tick at or after it
//! command = "fdi-reset"      # fdi-reset, fdi-inhibit, sensor-reset, sensor-inhibit, mode,
//! strut = 3                  #   dither, target, table-load
//! ```
//!
//! | `command` | its keys |
//! |---|---|
//! | `fdi-reset` | `strut` (1 to n): clears the strut's latched decision |
//! | `fdi-inhibit` | `strut`, `inhibit` (true: the strut's monitor off; false: on) |
//! | `sensor-reset` | `sensor` (`bus-gyro`, `up-gyro`, `star-tracker`, `load-cell-N`, `length-N`) |
//! | `sensor-inhibit` | `sensor` (`bus-gyro`, `up-gyro`, `star-tracker`), `inhibit` |
//! | `mode` | `mode`: `safe` (enter safe mode), `nominal` or `degraded` (leave it for that mode) |
//! | `dither` | `on` (true or false) |
//! | `target` | `target_deg`: rotation vector about the bus axes from the initial target, deg |
//! | `table-load` | `id` (table id, 1 to 2^32 - 1) and any of `kp`, `kd` (N m, N m s/rad, three each), `energy_threshold`, `matched_threshold`, `debounce_ticks`, `suspect_limit_ticks`, `estimator_stale_ticks`, `lost_axis_limit_deg`, `momentum_limit_nms`, `min_cmgs`; the rest keep the boot table's values; `crc` (optional): the CRC-32 to send instead of the table's own (a wrong one tests the refusal) |
//!
//! A command takes only its keys (any other is refused, naming it), and every command
//! needs the fault-aware controller. A `table-load` is sent as the flight software's
//! sequence (begin, writes of four words, commit). What the flight software then
//! refuses (a wrong CRC, a mode change that does not apply) is counted in its command
//! counters and in `summary.json`, not an error of the scenario.

use serde::Deserialize;
use vip_model::sensors::SensorId;

use super::ScenarioError;
use crate::input::diagnostics::{Seg, key};

/// One `[[commands]]` entry as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileCommand {
    at: f64,
    command: String,
    strut: Option<i64>,
    sensor: Option<String>,
    inhibit: Option<bool>,
    mode: Option<String>,
    on: Option<bool>,
    target_deg: Option<[f64; 3]>,
    id: Option<i64>,
    kp: Option<[f64; 3]>,
    kd: Option<[f64; 3]>,
    energy_threshold: Option<f64>,
    matched_threshold: Option<f64>,
    debounce_ticks: Option<i64>,
    suspect_limit_ticks: Option<i64>,
    estimator_stale_ticks: Option<i64>,
    lost_axis_limit_deg: Option<f64>,
    momentum_limit_nms: Option<f64>,
    min_cmgs: Option<i64>,
    crc: Option<i64>,
}

/// The values of a `table-load` the scenario sets (the rest: the boot table's).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TableValues {
    /// Table id.
    pub id: u32,
    /// PD gains, N m, bus axes.
    pub kp_nm: Option<[f64; 3]>,
    /// PD rate gains, N m s/rad.
    pub kd_nms: Option<[f64; 3]>,
    /// FDI energy threshold.
    pub energy_threshold: Option<f64>,
    /// FDI matched-filter threshold, sigmas.
    pub matched_threshold: Option<f64>,
    /// FDI debounce, ticks.
    pub debounce_ticks: Option<u32>,
    /// Safe condition: a strut suspect this long, ticks.
    pub suspect_limit_ticks: Option<u32>,
    /// Safe condition: the estimate stale this long, ticks.
    pub estimator_stale_ticks: Option<u32>,
    /// Safe condition: error about a lost axis, deg.
    pub lost_axis_limit_deg: Option<f64>,
    /// Safe mode's momentum limit, N m s.
    pub momentum_limit_nms: Option<f64>,
    /// Safe condition: fewest usable CMGs.
    pub min_cmgs: Option<u8>,
    /// The CRC to send instead of the table's own.
    pub crc: Option<u32>,
}

/// A command of the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScenarioCommand {
    /// Clear strut `strut`'s (1-based) latched decision.
    FdiReset {
        /// Strut id.
        strut: u8,
    },
    /// A strut's monitor off or on.
    FdiInhibit {
        /// Strut id.
        strut: u8,
        /// Off (true) or on.
        inhibit: bool,
    },
    /// Clear a sensor's isolation.
    SensorReset {
        /// The sensor.
        sensor: SensorId,
    },
    /// A sensor's isolation inhibited or allowed.
    SensorInhibit {
        /// The sensor.
        sensor: SensorId,
        /// Inhibited (true) or allowed.
        inhibit: bool,
    },
    /// Enter safe mode.
    Safe,
    /// Leave safe mode, for Degraded (true) or Nominal.
    ExitSafe {
        /// For Degraded (true) or Nominal.
        to_degraded: bool,
    },
    /// The dither on or off.
    Dither {
        /// On.
        on: bool,
    },
    /// A new target, rotation vector from the initial target, deg.
    Target {
        /// Rotation vector about the bus axes, deg.
        target_deg: [f64; 3],
    },
    /// A parameter-table load.
    TableLoad(TableValues),
}

impl ScenarioCommand {
    /// The `command` name.
    pub fn name(&self) -> &'static str {
        match self {
            ScenarioCommand::FdiReset { .. } => "fdi-reset",
            ScenarioCommand::FdiInhibit { .. } => "fdi-inhibit",
            ScenarioCommand::SensorReset { .. } => "sensor-reset",
            ScenarioCommand::SensorInhibit { .. } => "sensor-inhibit",
            ScenarioCommand::Safe | ScenarioCommand::ExitSafe { .. } => "mode",
            ScenarioCommand::Dither { .. } => "dither",
            ScenarioCommand::Target { .. } => "target",
            ScenarioCommand::TableLoad(_) => "table-load",
        }
    }
}

/// A command and when it is sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScheduledCommand {
    /// When, s.
    pub at_s: f64,
    /// What.
    pub command: ScenarioCommand,
}

/// The names of `command`.
pub const COMMAND_NAMES: &str = "fdi-reset, fdi-inhibit, sensor-reset, sensor-inhibit, mode, dither, target, table-load";

const TABLE_KEYS: [&str; 12] = [
    "id",
    "kp",
    "kd",
    "energy_threshold",
    "matched_threshold",
    "debounce_ticks",
    "suspect_limit_ticks",
    "estimator_stale_ticks",
    "lost_axis_limit_deg",
    "momentum_limit_nms",
    "min_cmgs",
    "crc",
];

/// The entries, checked: the command's name and keys, its values against a platform of
/// `n_struts`, the time within the run. `invalid(path, reason)` makes the located error.
pub(super) fn commands(
    entries: &[FileCommand],
    duration_s: f64,
    n_struts: usize,
    invalid: &dyn Fn(&[Seg], String) -> ScenarioError,
) -> Result<Vec<ScheduledCommand>, ScenarioError> {
    let mut out = Vec::with_capacity(entries.len());
    for (i, e) in entries.iter().enumerate() {
        let at = |k: &str| [key("commands"), Seg::Index(i), key(k)];
        let bad = |k: &str, why: String| invalid(&at(k), why);
        if !e.at.is_finite() || !(0.0..=duration_s).contains(&e.at) {
            return Err(bad("at", format!("the command's time must lie in the run: 0 <= at <= duration = {duration_s} s")));
        }
        let present: [(&str, bool); 20] = [
            ("strut", e.strut.is_some()),
            ("sensor", e.sensor.is_some()),
            ("inhibit", e.inhibit.is_some()),
            ("mode", e.mode.is_some()),
            ("on", e.on.is_some()),
            ("target_deg", e.target_deg.is_some()),
            ("id", e.id.is_some()),
            ("kp", e.kp.is_some()),
            ("kd", e.kd.is_some()),
            ("energy_threshold", e.energy_threshold.is_some()),
            ("matched_threshold", e.matched_threshold.is_some()),
            ("debounce_ticks", e.debounce_ticks.is_some()),
            ("suspect_limit_ticks", e.suspect_limit_ticks.is_some()),
            ("estimator_stale_ticks", e.estimator_stale_ticks.is_some()),
            ("lost_axis_limit_deg", e.lost_axis_limit_deg.is_some()),
            ("momentum_limit_nms", e.momentum_limit_nms.is_some()),
            ("min_cmgs", e.min_cmgs.is_some()),
            ("crc", e.crc.is_some()),
            ("command", true),
            ("at", true),
        ];
        let takes: &[&str] = match e.command.as_str() {
            "fdi-reset" => &["strut"],
            "fdi-inhibit" => &["strut", "inhibit"],
            "sensor-reset" => &["sensor"],
            "sensor-inhibit" => &["sensor", "inhibit"],
            "mode" => &["mode"],
            "dither" => &["on"],
            "target" => &["target_deg"],
            "table-load" => &TABLE_KEYS,
            _ => return Err(bad("command", format!("unknown command (expected one of {COMMAND_NAMES})"))),
        };
        if let Some((k, _)) = present.iter().find(|(k, p)| *p && !takes.contains(k) && *k != "command" && *k != "at") {
            return Err(bad(k, format!("a {} command takes no `{k}` (it takes: {})", e.command, takes.join(", "))));
        }
        let need = |k: &str| bad("command", format!("a {} command needs `{k}`", e.command));
        let strut = || -> Result<u8, ScenarioError> {
            let s = e.strut.ok_or_else(|| need("strut"))?;
            u8::try_from(s)
                .ok()
                .filter(|s| (1..=n_struts).contains(&usize::from(*s)))
                .ok_or_else(|| bad("strut", format!("no such strut: the platform has struts 1 to {n_struts}")))
        };
        let sensor = |attitude_only: bool| -> Result<SensorId, ScenarioError> {
            let name = e.sensor.as_deref().ok_or_else(|| need("sensor"))?;
            let expected =
                if attitude_only { "bus-gyro, up-gyro, star-tracker" } else { "bus-gyro, up-gyro, star-tracker, load-cell-N, length-N" };
            let s = SensorId::parse(name).ok_or_else(|| bad("sensor", format!("unknown sensor (expected {expected})")))?;
            let ok = match s {
                SensorId::BusGyro | SensorId::UpGyro | SensorId::StarTracker => true,
                SensorId::LoadCell(_) | SensorId::Length(_) => !attitude_only && s.exists_on(n_struts),
                SensorId::GimbalAngle(_) | SensorId::GimbalRate(_) => false,
            };
            if !ok {
                return Err(bad(
                    "sensor",
                    format!("the flight software resets or inhibits no such sensor (expected {expected}, struts 1 to {n_struts})"),
                ));
            }
            Ok(s)
        };
        let inhibit = || e.inhibit.ok_or_else(|| need("inhibit"));
        let command = match e.command.as_str() {
            "fdi-reset" => ScenarioCommand::FdiReset { strut: strut()? },
            "fdi-inhibit" => ScenarioCommand::FdiInhibit { strut: strut()?, inhibit: inhibit()? },
            "sensor-reset" => ScenarioCommand::SensorReset { sensor: sensor(false)? },
            "sensor-inhibit" => ScenarioCommand::SensorInhibit { sensor: sensor(true)?, inhibit: inhibit()? },
            "mode" => match e.mode.as_deref().ok_or_else(|| need("mode"))? {
                "safe" => ScenarioCommand::Safe,
                "nominal" => ScenarioCommand::ExitSafe { to_degraded: false },
                "degraded" => ScenarioCommand::ExitSafe { to_degraded: true },
                _ => return Err(bad("mode", "unknown mode (expected safe, nominal or degraded)".into())),
            },
            "dither" => ScenarioCommand::Dither { on: e.on.ok_or_else(|| need("on"))? },
            "target" => {
                let t = e.target_deg.ok_or_else(|| need("target_deg"))?;
                if !t.iter().all(|x| x.is_finite()) {
                    return Err(bad("target_deg", "every component must be a finite number (not nan or inf)".into()));
                }
                ScenarioCommand::Target { target_deg: t }
            }
            _ => ScenarioCommand::TableLoad(table(e, &bad, &need)?),
        };
        out.push(ScheduledCommand { at_s: e.at, command });
    }
    Ok(out)
}

/// The values of a `table-load`, checked: positive and finite, whole ticks, a 32-bit id
/// and CRC.
fn table(
    e: &FileCommand,
    bad: &dyn Fn(&str, String) -> ScenarioError,
    need: &dyn Fn(&str) -> ScenarioError,
) -> Result<TableValues, ScenarioError> {
    let positive = |k: &str, x: Option<f64>| -> Result<Option<f64>, ScenarioError> {
        match x {
            Some(v) if !(v.is_finite() && v > 0.0) => Err(bad(k, "must be a finite number greater than zero".into())),
            v => Ok(v),
        }
    };
    let gains = |k: &str, x: Option<[f64; 3]>| -> Result<Option<[f64; 3]>, ScenarioError> {
        match x {
            Some(v) if !v.iter().all(|g| g.is_finite() && *g > 0.0) => {
                Err(bad(k, "every gain must be a finite number greater than zero".into()))
            }
            v => Ok(v),
        }
    };
    let ticks = |k: &str, x: Option<i64>| -> Result<Option<u32>, ScenarioError> {
        x.map(|v| u32::try_from(v).ok().filter(|t| *t >= 1).ok_or_else(|| bad(k, "must be a whole number of ticks, 1 to 2^32 - 1".into())))
            .transpose()
    };
    let id = e.id.ok_or_else(|| need("id"))?;
    let id = u32::try_from(id)
        .ok()
        .filter(|i| *i >= 1)
        .ok_or_else(|| bad("id", "the table id must be 1 to 2^32 - 1 (0 is the boot table)".into()))?;
    let crc = e.crc.map(|c| u32::try_from(c).map_err(|_| bad("crc", "a CRC-32 is 0 to 2^32 - 1".into()))).transpose()?;
    let min_cmgs = e
        .min_cmgs
        .map(|c| u8::try_from(c).ok().filter(|c| (1..=4).contains(c)).ok_or_else(|| bad("min_cmgs", "must be 1 to 4".into())))
        .transpose()?;
    Ok(TableValues {
        id,
        kp_nm: gains("kp", e.kp)?,
        kd_nms: gains("kd", e.kd)?,
        energy_threshold: positive("energy_threshold", e.energy_threshold)?,
        matched_threshold: positive("matched_threshold", e.matched_threshold)?,
        debounce_ticks: ticks("debounce_ticks", e.debounce_ticks)?,
        suspect_limit_ticks: ticks("suspect_limit_ticks", e.suspect_limit_ticks)?,
        estimator_stale_ticks: ticks("estimator_stale_ticks", e.estimator_stale_ticks)?,
        lost_axis_limit_deg: positive("lost_axis_limit_deg", e.lost_axis_limit_deg)?,
        momentum_limit_nms: positive("momentum_limit_nms", e.momentum_limit_nms)?,
        min_cmgs,
        crc,
    })
}
