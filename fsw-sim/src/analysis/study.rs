//! The numbers of `fsw-sim analyse`: the whole frequency-domain study of one
//! configuration. For nominal and every single-strut failure (fractured, then stuck, by
//! strut id): the modes with the bus held and free, and the margins of the attitude
//! loop; for nominal, the first strut fractured and the first strut stuck: the Bode
//! diagrams of seven transmissibility paths (torque and force on the up platform to the
//! wrench on the bus, bus free or held) from 0.01 Hz to 1 kHz, and the loop transfer
//! function of each axis (loop at a time, free bus with the centre of mass held) from
//! 1 mHz to the attitude loop's Nyquist frequency.
//!
//! `output::study` renders the result (plots, `report.md`, the JSON files).

use std::time::Instant;

use anyhow::Result;
use nalgebra::Complex;
use vip_fsw::FswParams;
use vip_model::{FailureKind, StrutModel, VipConfig};

use crate::analysis::linear::{self, BodePoint, Input, Output, StateSpace};
use crate::analysis::margins::{self, MarginOptions, MarginResult};
use crate::analysis::modes::{self, ModalResult};
use crate::analysis::options::{BusMode, LinearOptions};
use crate::input::failures::FailureSpec;

/// The transmissibility paths of the study: (file stem, input, output, bus).
pub const PATHS: [(&str, Input, Output, BusMode); 7] = [
    ("torque-x-to-bus-torque-x", Input::Torque(0), Output::BusTorque(0), BusMode::Free),
    ("torque-y-to-bus-torque-y", Input::Torque(1), Output::BusTorque(1), BusMode::Free),
    ("torque-z-to-bus-torque-z", Input::Torque(2), Output::BusTorque(2), BusMode::Free),
    ("force-x-to-bus-force-x", Input::Force(0), Output::BusForce(0), BusMode::Free),
    ("force-z-to-bus-force-z", Input::Force(2), Output::BusForce(2), BusMode::Free),
    ("held-bus-torque-x-to-bus-torque-x", Input::Torque(0), Output::BusTorque(0), BusMode::Fixed),
    ("held-bus-force-z-to-bus-force-z", Input::Force(2), Output::BusForce(2), BusMode::Fixed),
];

/// Frequencies of the transmissibility diagrams, Hz...
const BODE_FROM_HZ: f64 = 0.01;
const BODE_TO_HZ: f64 = 1000.0;
/// ... and the number of log-spaced points of every diagram of the study.
const BODE_POINTS: usize = 400;
/// Lowest frequency of the loop diagrams, Hz (the highest is the attitude loop's Nyquist).
const LOOP_FROM_HZ: f64 = 1e-3;

/// One failure set's curve of a Bode diagram.
#[derive(Debug, Clone)]
pub struct Curve {
    /// The failure set.
    pub failures: Vec<FailureSpec>,
    /// The points, ascending in frequency.
    pub points: Vec<BodePoint>,
}

/// One transmissibility path for the representative failure sets.
#[derive(Debug, Clone)]
pub struct PathFigure {
    /// File stem of its plots (`torque-x-to-bus-torque-x`).
    pub stem: &'static str,
    /// The input channel.
    pub input: Input,
    /// The output channel.
    pub output: Output,
    /// Bus free or held.
    pub bus: BusMode,
    /// Nominal, first strut fractured, first strut stuck.
    pub curves: Vec<Curve>,
}

/// One axis's attitude loop `L_i` (loop at a time) for the representative failure sets.
#[derive(Debug, Clone)]
pub struct LoopFigure {
    /// `x`, `y` or `z`.
    pub axis: &'static str,
    /// Nominal, first strut fractured, first strut stuck.
    pub curves: Vec<Curve>,
}

/// What `analyse` computes.
#[derive(Debug, Clone)]
pub struct Study {
    /// Strut fidelity of every linear model.
    pub strut_model: StrutModel,
    /// Modes with the bus held, nominal then every single failure.
    pub modes_held: Vec<ModalResult>,
    /// Modes with the bus free, in the same order.
    pub modes_free: Vec<ModalResult>,
    /// Margins, in the same order.
    pub margins: Vec<MarginResult>,
    /// The transmissibility diagrams, in the order of [`PATHS`].
    pub paths: Vec<PathFigure>,
    /// The loop diagrams, axes x, y, z.
    pub loops: Vec<LoopFigure>,
    /// Wall time of the computation, s.
    pub wall_time_s: f64,
}

/// Nominal, the first strut fractured, the first strut stuck: the failure sets of the
/// diagrams.
fn representative(cfg: &VipConfig) -> Vec<Vec<FailureSpec>> {
    let first = cfg.struts.first().map_or(1, |s| s.id);
    vec![Vec::new(), vec![FailureSpec::new(first, FailureKind::Fractured)], vec![FailureSpec::new(first, FailureKind::Stuck)]]
}

/// Loop magnitude and phase of axis `axis` of the free-bus, centre-of-mass-held model.
fn loop_curve(ss: &StateSpace, cfg: &VipConfig, params: &FswParams<f64>, axis: usize, freqs: &[f64]) -> Result<Vec<BodePoint>> {
    let at = |f: f64| -> Result<Complex<f64>> {
        let l = margins::loop_response(ss, cfg, params, &[f])?;
        l.first().map(|l| l[axis]).ok_or_else(|| anyhow::anyhow!("no loop response at {f} Hz"))
    };
    linear::bode_of(freqs, at)
}

/// The study of `cfg` with struts of `strut_model`, for the baseline controller with the
/// flight-software parameters `params` (as [`margins::margins`] takes them).
pub fn study(cfg: &VipConfig, params: &FswParams<f64>, strut_model: StrutModel) -> Result<Study> {
    let started = Instant::now();
    let sets = margins::single_failure_sets(cfg);
    let mut modes_held = Vec::with_capacity(sets.len());
    let mut modes_free = Vec::with_capacity(sets.len());
    let mut margin_results = Vec::with_capacity(sets.len());
    let opts = MarginOptions { strut_model, ..MarginOptions::default() };
    for set in &sets {
        modes_held.push(modes::modes(cfg, strut_model, set, BusMode::Fixed)?);
        modes_free.push(modes::modes(cfg, strut_model, set, BusMode::Free)?);
        margin_results.push(margins::margins(cfg, params, set, &opts)?);
    }

    let reps = representative(cfg);
    let freqs = linear::log_space(BODE_FROM_HZ, BODE_TO_HZ, BODE_POINTS);
    let mut paths = Vec::with_capacity(PATHS.len());
    for (stem, input, output, bus) in PATHS {
        let mut curves = Vec::with_capacity(reps.len());
        for set in &reps {
            let ss = linear::state_space(cfg, set, &LinearOptions::new(strut_model, bus))?;
            curves.push(Curve { failures: set.clone(), points: linear::bode(&ss, input, output, &freqs)? });
        }
        paths.push(PathFigure { stem, input, output, bus, curves });
    }

    let loop_freqs = linear::log_space(LOOP_FROM_HZ, 0.5 * cfg.controller.rate_hz, BODE_POINTS);
    let mut loops = Vec::with_capacity(3);
    for (i, axis) in ["x", "y", "z"].into_iter().enumerate() {
        let mut curves = Vec::with_capacity(reps.len());
        for set in &reps {
            let mut o = LinearOptions::new(strut_model, BusMode::Free);
            o.fix_centre_of_mass = true;
            let ss = linear::state_space(cfg, set, &o)?;
            curves.push(Curve { failures: set.clone(), points: loop_curve(&ss, cfg, params, i, &loop_freqs)? });
        }
        loops.push(LoopFigure { axis, curves });
    }

    Ok(Study { strut_model, modes_held, modes_free, margins: margin_results, paths, loops, wall_time_s: started.elapsed().as_secs_f64() })
}
