//! The scenario's `[[commands]]` as the flight software's commands (`vip_fsw::commands`),
//! each with the time it is sent: a table load becomes its sequence (begin, writes of
//! four words, commit), its values laid over the boot table of the run's parameters.

use nalgebra::{UnitQuaternion, Vector3};
use vip_fsw::commands::{Command, PARAM_TABLE_WORDS, crc32_words};
use vip_fsw::{Mode, SensorRef};
use vip_model::sensors::SensorId;

use crate::fsw::fault_params::fault_aware_params;
use crate::input::scenario::{Scenario, ScenarioCommand, TableValues};

/// The sensor of the flight software a scenario's sensor names.
pub fn sensor_ref(s: SensorId) -> SensorRef {
    match s {
        SensorId::BusGyro => SensorRef::BusGyro,
        SensorId::UpGyro => SensorRef::UpGyro,
        SensorId::StarTracker => SensorRef::StarTracker,
        SensorId::LoadCell(i) => SensorRef::LoadCell(i),
        SensorId::Length(i) => SensorRef::Length(i),
        SensorId::GimbalAngle(j) => SensorRef::GimbalAngle(j),
        SensorId::GimbalRate(j) => SensorRef::GimbalRate(j),
    }
}

/// The target quaternion of a rotation vector about the bus axes, deg.
pub fn target_of(target_deg: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(Vector3::from(target_deg).map(f64::to_radians))
}

/// The words of a table load: the boot table of `scn`'s parameters with `v` laid over
/// it, and the CRC to send (`v.crc`, or the words' own).
pub fn table_words(scn: &Scenario, v: &TableValues) -> anyhow::Result<([u32; PARAM_TABLE_WORDS], u32)> {
    let mut t = fault_aware_params::<f64>(&scn.config, scn.fault_aware.dither_n)?.boot_table();
    t.id = v.id;
    if let Some(k) = v.kp_nm {
        t.kp_nm = Vector3::from(k);
    }
    if let Some(k) = v.kd_nms {
        t.kd_nms = Vector3::from(k);
    }
    t.energy_threshold = v.energy_threshold.unwrap_or(t.energy_threshold);
    t.matched_threshold = v.matched_threshold.unwrap_or(t.matched_threshold);
    t.debounce_ticks = v.debounce_ticks.unwrap_or(t.debounce_ticks);
    let m = &mut t.modes;
    m.suspect_limit_ticks = v.suspect_limit_ticks.unwrap_or(m.suspect_limit_ticks);
    m.estimator_stale_ticks = v.estimator_stale_ticks.unwrap_or(m.estimator_stale_ticks);
    m.lost_axis_limit_rad = v.lost_axis_limit_deg.map_or(m.lost_axis_limit_rad, f64::to_radians);
    m.momentum_limit_nms = v.momentum_limit_nms.unwrap_or(m.momentum_limit_nms);
    m.min_cmgs = v.min_cmgs.unwrap_or(m.min_cmgs);
    let words = t.to_words();
    Ok((words, v.crc.unwrap_or_else(|| crc32_words(&words))))
}

/// Every command of `scn` with its time, s, in time order (file order at equal times).
pub fn script(scn: &Scenario) -> anyhow::Result<Vec<(f64, Command)>> {
    let mut out = Vec::new();
    let mut entries: Vec<_> = scn.commands.iter().collect();
    entries.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
    for e in entries {
        let t = e.at_s;
        match e.command {
            ScenarioCommand::FdiReset { strut } => out.push((t, Command::fdi_reset(strut))),
            ScenarioCommand::FdiInhibit { strut, inhibit } => out.push((t, Command::fdi_inhibit(strut, inhibit))),
            ScenarioCommand::SensorReset { sensor } => out.push((t, Command::sensor_reset(sensor_ref(sensor)))),
            ScenarioCommand::SensorInhibit { sensor, inhibit } => out.push((t, Command::sensor_inhibit(sensor_ref(sensor), inhibit))),
            ScenarioCommand::Safe => out.push((t, Command::safe())),
            ScenarioCommand::ExitSafe { to_degraded } => {
                out.push((t, Command::exit_safe(if to_degraded { Mode::Degraded } else { Mode::Nominal })));
            }
            ScenarioCommand::Dither { on } => out.push((t, Command::dither(on))),
            ScenarioCommand::Target { target_deg } => {
                let q = target_of(target_deg);
                out.push((t, Command::target([q.w, q.i, q.j, q.k])));
            }
            ScenarioCommand::TableLoad(v) => {
                let (words, crc) = table_words(scn, &v)?;
                out.push((t, Command::table_begin(v.id)));
                for (k, chunk) in words.chunks(4).enumerate() {
                    out.push((t, Command::table_write(u32::try_from(4 * k)?, chunk)));
                }
                out.push((t, Command::table_commit(crc)));
            }
        }
    }
    Ok(out)
}
