//! `summary.json`: what a run reports, and its one-sentence verdict.

use serde::Serialize;

use crate::run::metrics::Figures;

/// One failure as the summary lists it.
#[derive(Debug, Clone, Serialize)]
pub struct FailureRecord {
    /// Strut id.
    pub strut: u8,
    /// `fractured` or `stuck`.
    pub kind: &'static str,
    /// Onset, s.
    pub at: f64,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scenario name (file stem).
    pub scenario: String,
    /// Configuration file.
    pub config: String,
    /// Number of struts.
    pub n_struts: usize,
    /// Strut fidelity.
    pub strut_model: &'static str,
    /// Controller.
    pub controller: &'static str,
    /// Noise seed.
    pub seed: u64,
    /// The failures.
    pub failures: Vec<FailureRecord>,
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
    pub faults: crate::run::fault_metrics::FaultFigures,
    /// Real-time software-in-the-loop runs only: latency, deadline misses, jitter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub realtime: Option<crate::link::timing::TimingFigures>,
}

/// What the verdict adds when the flight software reported lost axes.
pub(crate) fn lost_axes_note(f: &crate::run::fault_metrics::FaultFigures) -> String {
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

pub(crate) fn verdict(f: &Figures, error: Option<&str>, failures: &[vip_model::Failure]) -> String {
    let what = if failures.is_empty() {
        "nominal platform".to_string()
    } else {
        failures.iter().map(|f| format!("strut {} {} at {} s", f.strut, f.kind, f.at_s)).collect::<Vec<_>>().join(", ")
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
