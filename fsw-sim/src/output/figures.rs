//! The figures made from time series: those of one run (attitude, rate, disturbance,
//! struts; [`RunFigure`]) and the comparison overlays (one series per run; [`Overlay`]).
//! Each names the [`Column`]s it draws, so a column's name lives only in `timeseries`.

use anyhow::{Context, Result, bail};

use crate::output::plot::{LinePlot, Series};
use crate::output::timeseries::{Column, Timeseries};

/// A figure of one run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunFigure {
    /// Attitude error about the three body axes, deg.
    Attitude,
    /// Bus body rates, rad/s.
    Rate,
    /// Disturbance torque on the bus, N m, log y.
    Disturbance,
    /// Axial force of every strut, N.
    Struts,
}

impl RunFigure {
    /// Every figure, in the order the report shows them.
    pub const ALL: [RunFigure; 4] = [RunFigure::Attitude, RunFigure::Rate, RunFigure::Disturbance, RunFigure::Struts];

    /// File stem (`attitude`, ...).
    pub const fn stem(self) -> &'static str {
        match self {
            RunFigure::Attitude => "attitude",
            RunFigure::Rate => "rate",
            RunFigure::Disturbance => "disturbance",
            RunFigure::Struts => "struts",
        }
    }

    /// Caption in the report.
    pub const fn caption(self) -> &'static str {
        match self {
            RunFigure::Attitude => "Attitude error",
            RunFigure::Rate => "Bus body rate",
            RunFigure::Disturbance => "Disturbance torque on the bus",
            RunFigure::Struts => "Strut forces",
        }
    }

    /// The figure of the run `run_label`.
    pub fn plot(self, ts: &Timeseries, run_label: &str) -> Result<LinePlot> {
        match self {
            RunFigure::Attitude => attitude_plot(ts, run_label),
            RunFigure::Rate => rate_plot(ts, run_label),
            RunFigure::Disturbance => disturbance_plot(ts, run_label),
            RunFigure::Struts => struts_plot(ts, run_label),
        }
    }
}

fn xyz_plot(ts: &Timeseries, title: String, y_label: &str, of: fn(usize) -> Column, axis_names: [&str; 3]) -> Result<LinePlot> {
    let t = ts.time()?;
    let mut plot = LinePlot::new(title, "time [s]", y_label);
    for (column, name) in Column::xyz(of).into_iter().zip(axis_names) {
        plot.series.push(Series::new(name, t, ts.get(column)?));
    }
    Ok(plot)
}

/// Attitude error about the three body axes (deg) against time.
pub fn attitude_plot(ts: &Timeseries, run_label: &str) -> Result<LinePlot> {
    xyz_plot(ts, format!("Attitude error: {run_label}"), "attitude error [deg]", Column::AttitudeError, ["x", "y", "z"])
}

/// Bus body rates about the three body axes (rad/s) against time.
pub fn rate_plot(ts: &Timeseries, run_label: &str) -> Result<LinePlot> {
    xyz_plot(ts, format!("Bus body rate: {run_label}"), "body rate [rad/s]", Column::Rate, ["ωx", "ωy", "ωz"])
}

/// Disturbance torque on the bus (log y): the norm of the strut wrench's torque and the
/// RMS of its 80-120 Hz (rotor) band.
pub fn disturbance_plot(ts: &Timeseries, run_label: &str) -> Result<LinePlot> {
    let t = ts.time()?;
    let torque = ts.norm(&Column::xyz(Column::BusTorque))?;
    Ok(LinePlot::new(format!("Disturbance torque on the bus: {run_label}"), "time [s]", "torque [N·m]")
        .with_log_y(true)
        .with_series(Series::new("|bus torque| from the struts", t, &torque))
        .with_series(Series::new("80-120 Hz band RMS", t, ts.get(Column::RotorBandTorqueRms)?)))
}

/// Axial force of every strut (N) against time.
pub fn struts_plot(ts: &Timeseries, run_label: &str) -> Result<LinePlot> {
    let t = ts.time()?;
    let n = ts.strut_count();
    if n == 0 {
        bail!("the time series has no strut force columns (`{}`, ...)", Column::StrutForce(1).name());
    }
    let mut plot = LinePlot::new(format!("Strut forces: {run_label}"), "time [s]", "axial force [N]");
    for i in 1..=n {
        plot.series.push(Series::new(format!("strut {i}"), t, ts.get(Column::StrutForce(i))?));
    }
    Ok(plot)
}

/// A quantity overlaid across runs in the comparison figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Overlay {
    /// Norm of the attitude error rotation vector (deg), log y.
    ErrorNorm,
    /// Norm of the bus body rate (rad/s), log y.
    RateNorm,
    /// Norm of the >1 Hz high-passed bus rate (rad/s), log y.
    RateJitter,
    /// RMS of the 80-120 Hz band of the bus torque norm (N·m), log y.
    RotorBandTorque,
}

impl Overlay {
    /// Every overlay, in the order the comparison shows them.
    pub const ALL: [Overlay; 4] = [Overlay::ErrorNorm, Overlay::RateNorm, Overlay::RateJitter, Overlay::RotorBandTorque];

    /// File stem of the figure (`compare_error_norm`, ...).
    pub const fn stem(self) -> &'static str {
        match self {
            Overlay::ErrorNorm => "compare_error_norm",
            Overlay::RateNorm => "compare_rate_norm",
            Overlay::RateJitter => "compare_rate_jitter",
            Overlay::RotorBandTorque => "compare_rotor_band",
        }
    }

    /// Figure title.
    pub fn title(self) -> &'static str {
        match self {
            Overlay::ErrorNorm => "Attitude error norm",
            Overlay::RateNorm => "Bus body rate norm",
            Overlay::RateJitter => "Bus rate jitter (> 1 Hz)",
            Overlay::RotorBandTorque => "Rotor-band (80-120 Hz) bus torque RMS",
        }
    }

    /// Y-axis label with its unit.
    pub fn y_label(self) -> &'static str {
        match self {
            Overlay::ErrorNorm => "|attitude error| [deg]",
            Overlay::RateNorm => "|body rate| [rad/s]",
            Overlay::RateJitter => "rate jitter [rad/s]",
            Overlay::RotorBandTorque => "torque RMS [N·m]",
        }
    }

    /// The quantity of one run, row by row.
    pub fn values(self, ts: &Timeseries) -> Result<Vec<f64>> {
        match self {
            Overlay::ErrorNorm => ts.norm(&Column::xyz(Column::AttitudeError)),
            Overlay::RateNorm => ts.norm(&Column::xyz(Column::Rate)),
            Overlay::RateJitter => Ok(ts.get(Column::RateJitter)?.to_vec()),
            Overlay::RotorBandTorque => Ok(ts.get(Column::RotorBandTorqueRms)?.to_vec()),
        }
    }

    /// The overlay figure: one series per `(label, run)`.
    pub fn plot(self, runs: &[(&str, &Timeseries)]) -> Result<LinePlot> {
        let mut plot = LinePlot::new(self.title(), "time [s]", self.y_label()).with_log_y(true);
        for (label, ts) in runs {
            let values = self.values(ts).with_context(|| format!("run {label:?}"))?;
            plot.series.push(Series::new(*label, ts.time().with_context(|| format!("run {label:?}"))?, &values));
        }
        Ok(plot)
    }
}
