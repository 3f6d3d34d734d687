//! The quantities of a run's [`Summary`] that the run report and the comparison show, in
//! their order, each with its label, its unit and the text of its value: numbers to four
//! significant digits ([`format_number`]), booleans as yes/no, counts as integers.

use crate::run::contacts::ContactKind;
use crate::run::summary::{FailureRecord, Summary};

/// One row of a summary table.
#[derive(Clone, Copy)]
pub struct Quantity {
    /// What the row shows.
    pub label: &'static str,
    /// Its unit (empty for a flag, a count or a name).
    pub unit: &'static str,
    /// The value of one run as text; `None` where the run has no such figure (a row that
    /// no run has is left out).
    pub text: fn(&Summary) -> Option<String>,
}

impl Quantity {
    /// The label, with the unit in brackets if it has one.
    pub fn label_with_unit(&self) -> String {
        if self.unit.is_empty() { self.label.to_string() } else { format!("{} [{}]", self.label, self.unit) }
    }

    /// The value of `s`, `n/a` where it has none.
    pub fn cell(&self, s: &Summary) -> String {
        (self.text)(s).unwrap_or_else(|| "n/a".to_string())
    }
}

const fn q(label: &'static str, unit: &'static str, text: fn(&Summary) -> Option<String>) -> Quantity {
    Quantity { label, unit, text }
}

/// What the run was: shown before the failures and the figures.
pub const SETUP: [Quantity; 3] = [
    q("strut model", "", |s| Some(s.strut_model.clone())),
    q("controller", "", |s| Some(s.controller.clone())),
    q("seed", "", |s| Some(s.seed.to_string())),
];

/// The figures of the run, in the order of the tables.
pub const FIGURES: [Quantity; 33] = [
    q("stable", "", |s| Some(yes_no(s.figures.stable))),
    q("settling time", "s", |s| Some(s.figures.settling_time_s.map_or_else(|| "not settled".to_string(), format_number))),
    q("pointing error RMS", "deg", |s| Some(format_number(s.figures.pointing_error_rms_deg))),
    q("pointing error max", "deg", |s| Some(format_number(s.figures.pointing_error_max_deg))),
    q("rate jitter RMS (> 1 Hz)", "rad/s", |s| Some(format_number(s.figures.rate_jitter_rms_rad_s))),
    q("rotor-band torque RMS (80-120 Hz)", "N·m", |s| Some(format_number(s.figures.rotor_band_torque_rms_nm))),
    q("max bus disturbance torque", "N·m", |s| Some(format_number(s.figures.max_bus_disturbance_torque_nm))),
    q("final attitude error", "deg", |s| finite(s.figures.final_attitude_error_deg)),
    q("largest platform rotation relative to the bus", "deg", |s| finite(s.figures.max_platform_rotation_deg)),
    q("simulated time", "s", |s| Some(format_number(s.sim_time_s))),
    q("wall-clock time", "s", |s| Some(format_number(s.wall_time_s))),
    q("wall-clock speed", "x real time", |s| Some(format_number(s.speed_x_real_time))),
    q("complete", "", |s| Some(yes_no(s.complete))),
    q("error", "", |s| Some(s.error.clone().unwrap_or_else(|| "none".to_string()))),
    q("controllable-axes pointing error RMS", "deg", |s| Some(format_number(s.faults.controllable_pointing_error_rms_deg))),
    q("controllable-axes pointing error max", "deg", |s| Some(format_number(s.faults.controllable_pointing_error_max_deg))),
    q("largest error about a lost axis", "deg", |s| Some(format_number(s.faults.lost_axis_error_max_deg))),
    q("detections", "", |s| Some(s.faults.detections.len().to_string())),
    q("false alarms", "", |s| Some(s.faults.false_alarms.len().to_string())),
    q("end-stop contacts", "", |s| Some(s.faults.end_stop_contacts.count.to_string())),
    q("end-stop contacts after the last detection", "", |s| Some(s.faults.end_stop_contacts.after_detection.to_string())),
    q("time in end-stop contact", "s", |s| Some(format_number(s.faults.end_stop_contacts.total_time_s))),
    q("lost axes", "", |s| Some(s.faults.lost_axes.len().to_string())),
    // Configurations with joint limits or a clearance only.
    q("joint-limit contacts", "", |s| joints(s).map(|c| c.count.to_string())),
    q("time in joint-limit contact", "s", |s| joints(s).map(|c| format_number(c.total_time_s))),
    q("peak joint-limit torque", "N·m", |s| joints(s).map(|c| format_number(c.peak))),
    q("clearance contacts", "", |s| clearance(s).map(|c| c.count.to_string())),
    q("time in clearance contact", "s", |s| clearance(s).map(|c| format_number(c.total_time_s))),
    q("peak clearance force", "N", |s| clearance(s).map(|c| format_number(c.peak))),
    q("struts", "", |s| Some(s.n_struts.to_string())),
    q("configuration", "", |s| Some(s.config.clone())),
    // Real-time software-in-the-loop runs only (absent rows show as n/a elsewhere).
    q("real-time round trip p99", "us", |s| s.realtime.as_ref().and_then(|r| r.round_trip_us.p99).map(format_number)),
    q("real-time deadline misses", "", |s| s.realtime.as_ref().and_then(|r| r.paced.as_ref()).map(|p| p.deadline_misses.to_string())),
];

fn joints(s: &Summary) -> Option<ContactKind> {
    s.contacts.and_then(|c| c.joint_limits)
}

fn clearance(s: &Summary) -> Option<ContactKind> {
    s.contacts.and_then(|c| c.clearance)
}

/// A failure in words: `strut 3 fractured at 10 s`, `strut 1 stiffness-loss 0.5 over 10 s at 0 s`.
pub fn failure_text(f: &FailureRecord) -> String {
    let mut what = format!("strut {} {}", f.strut, f.kind);
    if let Some(x) = f.fraction {
        what += &format!(" {}", format_number(x));
    }
    if let Some(r) = f.ramp_s {
        what += &format!(" over {} s", format_number(r));
    }
    format!("{what} at {} s", format_number(f.at))
}

/// A figure that a summary written before it existed reads as NaN: shown as n/a.
fn finite(v: f64) -> Option<String> {
    v.is_finite().then(|| format_number(v))
}

/// The failures of a run in one line ("none" when there are none).
pub fn failures_text(s: &Summary) -> String {
    if s.failures.is_empty() { "none".to_string() } else { s.failures.iter().map(failure_text).collect::<Vec<_>>().join("; ") }
}

fn yes_no(b: bool) -> String {
    if b { "yes" } else { "no" }.to_string()
}

/// 4 significant digits, plain for 1e-3 <= |v| < 1e5 (and integers below 1e9), scientific otherwise.
pub fn format_number(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    if !v.is_finite() {
        return v.to_string();
    }
    if v.fract() == 0.0 && v.abs() < 1e9 {
        return format!("{v:.0}");
    }
    let exp = v.abs().log10().floor() as i32;
    if (-3..5).contains(&exp) {
        let decimals = (3 - exp).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
    } else {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
            None => s,
        }
    }
}

/// Escapes text for a Markdown table cell.
pub fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace(['\n', '\r'], " ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(format_number(0.0123), "0.0123");
        assert_eq!(format_number(12.5), "12.5");
        assert_eq!(format_number(3.0), "3");
        assert_eq!(format_number(1.234e-5), "1.234e-5");
        assert_eq!(format_number(2.0e-6), "2e-6");
        assert_eq!(format_number(f64::NAN), "NaN");
        assert_eq!(cell("a|b\nc"), "a\\|b c");
    }
}
