//! Coupling of the platform with the attitude loop: loop transfer functions of the
//! baseline controller through the platform dynamics, margins, closed-loop poles, and a
//! verdict that says what the nonlinear plant really does.
//!
//! **The loop.** The plant is the linear model ([`linear`]) with the bus
//! free and the system's centre of mass held (pure torques cannot move it), from the CMG
//! torque on the up platform (`torque-x|y|z`, N m) to the bus attitude `theta` (rad) and
//! rate `w` (rad/s). The baseline law, linearised (`e = sin(theta/2) axis ~ theta/2`):
//!
//! ```text
//!   u = -(K_p / 2) theta - K_d w                         (per bus axis, gains of vip-fsw)
//!   T(s) = G_a(s) u(s),  G_a = G_zoh(s) / (tau_g s + 1),  G_zoh = (1 - e^{-s T_a}) / (s T_a)
//! ```
//!
//! with the gains `K_p`, `K_d` (N m/rad, N m s/rad) that `vip_fsw`'s `PdGains::design`
//! makes of the flight-software parameters the caller passes (for the shipped controller,
//! `fsw::fsw_params::fsw_params(cfg)`, which the caller builds), the gimbal-rate
//! servo's lag `tau_g` and the zero-order hold of the attitude rate
//! `1 / T_a`; the estimator passes true motion without lag (complementary filter) and the
//! 1 kHz sensors add 0.5 ms, neglected. With `G(s) = G_a (K_p/2 P_theta + K_d P_w)` (3 x 3)
//! the loop is `T = -G T`:
//! - per axis, loop at a time (the other two closed):
//!   `L_i = G_ii - G_io (I + G_oo)^-1 G_oi`; gain margin at the phase crossings of
//!   -180 deg, phase margin at the gain crossings, up to the attitude loop's Nyquist
//!   frequency (the continuous model of a sampled loop is not valid beyond);
//! - MIMO: the smallest singular value of the return difference `I + G(jw)` over
//!   frequency (1 is a perfect loop, 0 the edge of instability), and the closed-loop
//!   poles of plant, servo and a first-order Pade of the hold's delay `T_a / 2`.
//!
//! **The verdict.** Linear stability is not the whole story. A fractured strut leaves a
//! mechanism: the closed loop then keeps a pole pair at zero and corrects the bus
//! attitude only by driving the platform along the mechanism, by far more than its
//! stroke. So the verdict also simulates the linear closed loop from the reference
//! initial error (0.5 deg about each axis, the shipped scenarios'), and where a strut's
//! travel passes its stroke limit, a captive fractured strut (`fractured-captive`) is
//! taken as in contact with its end stop (linearised on the contact,
//! [`LinearOptions::stops_engaged`]) and the loop is analysed again in that regime: what
//! the nonlinear plant then does. A fractured strut of the paper's eq. 2 (`fractured`)
//! has no stops: its mechanism is bounded by nothing, and a loop with its zero poles is
//! not stabilised.

use nalgebra::{Complex, DMatrix, DVector};
use serde::Serialize;
use vip_fsw::FswParams;
use vip_fsw::controller::PdGains;
use vip_model::failure::FailureKind;
use vip_model::{StrutModel, VipConfig};

use crate::analysis::linear::{self, Input, Output, StateSpace, log_space, state_space, unwrap};
use crate::analysis::options::{BusMode, LinearOptions};
use crate::input::failures::FailureSpec;

/// A pole this close to zero (rad/s) is a zero pole (rigid-body or mechanism): the
/// finite-difference noise on one is about 1e-6 rad/s, the slowest designed pole of the
/// reference loop is 0.35 rad/s.
pub const ZERO_POLE_RAD_S: f64 = 1e-4;

/// A pole with a real part above this (rad/s) is unstable (growth slower than e-fold in
/// 10^6 s is below what the linearisation resolves).
pub const UNSTABLE_RE_RAD_S: f64 = 1e-6;

/// Strut travel, as a fraction of the strut's natural length, beyond which the
/// small-motion geometry of the linear model no longer holds (10 %: the strut directions
/// have turned by several degrees and the platform by a tenth of a radian). A response
/// that needs more, or an end stop that engages only beyond it, is not a linear case:
/// the verdict is then "not stable" (the nonlinear plant with a 25 cm stop loses the
/// attitude, `tests/val_fractured_mechanism.rs`).
pub const LINEAR_TRAVEL_FRACTION: f64 = 0.1;

/// Frequencies of the margin search: log-spaced from this, Hz...
const GRID_FROM_HZ: f64 = 1e-3;
/// ... with this many points up to the attitude loop's Nyquist frequency.
const GRID_POINTS: usize = 2000;
/// Step of the linear closed-loop response used for the travel check, s.
const RESPONSE_STEP_S: f64 = 0.01;

/// What to analyse.
#[derive(Debug, Clone, PartialEq)]
pub struct MarginOptions {
    /// Strut fidelity.
    pub strut_model: StrutModel,
    /// Initial attitude error about bus x, y, z, deg (the travel check).
    pub initial_error_deg: [f64; 3],
    /// Length of the linear closed-loop response of the travel check, s.
    pub horizon_s: f64,
}

impl Default for MarginOptions {
    fn default() -> Self {
        Self { strut_model: StrutModel::Massless, initial_error_deg: [0.5; 3], horizon_s: 120.0 }
    }
}

/// Margins of one axis, loop at a time.
#[derive(Debug, Clone, Serialize)]
pub struct AxisMargins {
    /// `x`, `y` or `z`.
    pub axis: &'static str,
    /// Smallest gain increase that destabilises, dB (`null`: no phase crossing with
    /// `|L| < 1`, unbounded).
    pub gain_margin_db: Option<f64>,
    /// Where, Hz.
    pub gain_margin_hz: Option<f64>,
    /// Smallest phase margin over the gain crossings, deg: at each, the phase change
    /// (either sign) that would put `L` on -1; the verdict comes from the poles.
    pub phase_margin_deg: Option<f64>,
    /// The lowest gain crossover (the loop's bandwidth), Hz.
    pub crossover_hz: Option<f64>,
    /// Number of gain crossings (more than one: a platform mode lifts the loop gain
    /// through 0 dB again).
    pub gain_crossings: usize,
}

/// The closed loop in one regime (the platform as modelled, or on its end stops).
#[derive(Debug, Clone, Serialize)]
pub struct LoopAnalysis {
    /// Per axis.
    pub axes: Vec<AxisMargins>,
    /// Smallest singular value of `I + G(jw)` over the grid.
    pub mimo_return_difference_min: f64,
    /// Where, Hz.
    pub mimo_return_difference_hz: f64,
    /// Closed-loop poles `[re, im]`, rad/s, by real part, largest first.
    pub closed_loop_poles: Vec<[f64; 2]>,
    /// Poles within [`ZERO_POLE_RAD_S`] of zero.
    pub zero_poles: usize,
    /// Poles with a real part above [`UNSTABLE_RE_RAD_S`] (outside the zero poles).
    pub unstable_poles: usize,
    /// Peak travel `|l - l0|` of each strut in the linear response from the initial
    /// error, m, by strut id order.
    pub peak_travel_m: Vec<f64>,
    /// Bus attitude error (norm) at the end of that response, deg.
    pub final_error_deg: f64,
}

/// `fsw-sim margins` for one failure set.
#[derive(Debug, Clone, Serialize)]
pub struct MarginResult {
    /// The failure set.
    pub failures: Vec<FailureSpec>,
    /// Strut fidelity.
    pub strut_model: &'static str,
    /// The verdict: what the nonlinear plant does.
    pub stable: bool,
    /// `linear` (the platform stays within its stroke), `end-stop` (the response needs
    /// more travel than the stroke: a captive fractured strut reaches its end stops),
    /// `beyond-linear` (the stops lie beyond the linear model's range of travel) or
    /// `unbounded` (a fractured strut of eq. 2 leaves a mechanism nothing bounds).
    pub regime: &'static str,
    /// Margins of the regime of the verdict.
    pub axes: Vec<AxisMargins>,
    /// Closed-loop poles of the regime of the verdict, `[re, im]`, rad/s.
    pub closed_loop_poles: Vec<[f64; 2]>,
    /// The loop as modelled (all struts free of their stops).
    pub linear: LoopAnalysis,
    /// The loop with the fractured struts on their end stops, when that regime applies.
    pub end_stop: Option<LoopAnalysis>,
    /// Stroke limit of each strut, m.
    pub stroke_m: Vec<f64>,
    /// What the numbers mean.
    pub notes: Vec<String>,
}

/// The baseline gains (N m per rad of attitude, N m s/rad) and the actuator constants.
struct LoopConstants {
    kp_half: [f64; 3],
    kd: [f64; 3],
    servo_s: f64,
    hold_s: f64,
}

fn constants(cfg: &VipConfig, params: &FswParams<f64>) -> LoopConstants {
    let g = PdGains::design(params);
    LoopConstants {
        kp_half: [0.5 * g.kp_nm.x, 0.5 * g.kp_nm.y, 0.5 * g.kp_nm.z],
        kd: [g.kd_nms.x, g.kd_nms.y, g.kd_nms.z],
        servo_s: cfg.cmg.gimbal_time_constant_s,
        hold_s: 1.0 / cfg.controller.rate_hz,
    }
}

/// `G(jw)` (3 x 3): torque in, controller output back.
fn loop_matrix(ss: &StateSpace, k: &LoopConstants, f_hz: f64, rows: &[usize], cols: &[usize]) -> anyhow::Result<DMatrix<Complex<f64>>> {
    let h = ss.response(f_hz, rows, cols)?;
    let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f_hz);
    let zoh = (Complex::new(1.0, 0.0) - (-s * k.hold_s).exp()) / (s * k.hold_s);
    let act = zoh / (s * k.servo_s + 1.0);
    Ok(DMatrix::from_fn(3, 3, |i, j| act * (h[(i, j)] * k.kp_half[i] + h[(3 + i, j)] * k.kd[i])))
}

/// Loop at a time: `L_i = G_ii - G_io (I + G_oo)^-1 G_oi`.
fn loop_at_a_time(g: &DMatrix<Complex<f64>>, i: usize) -> Complex<f64> {
    let o: Vec<usize> = (0..3).filter(|&j| j != i).collect();
    let one = Complex::new(1.0, 0.0);
    let (a, b, c, d) = (g[(o[0], o[0])] + one, g[(o[0], o[1])], g[(o[1], o[0])], g[(o[1], o[1])] + one);
    let det = a * d - b * c;
    let inv = [[d / det, -b / det], [-c / det, a / det]];
    let mut l = g[(i, i)];
    for (r, &or) in o.iter().enumerate() {
        for (cc, &oc) in o.iter().enumerate() {
            l -= g[(i, or)] * inv[r][cc] * g[(oc, i)];
        }
    }
    l
}

/// Margins of a SISO loop sampled on `freqs`.
fn siso_margins(axis: &'static str, freqs: &[f64], l: &[Complex<f64>]) -> AxisMargins {
    let mag: Vec<f64> = l.iter().map(|z| z.norm()).collect();
    let mut ph: Vec<f64> = l.iter().map(|z| z.arg()).collect();
    unwrap(&mut ph);
    let ph: Vec<f64> = ph.iter().map(|p| p.to_degrees()).collect();
    let lerp = |i: usize, t: f64| 10f64.powf(freqs[i].log10() + t * (freqs[i + 1].log10() - freqs[i].log10()));
    let (mut gm, mut gm_hz, mut pm, mut crossover, mut crossings) = (None::<f64>, None, None::<f64>, None, 0);
    for i in 0..freqs.len().saturating_sub(1) {
        let (m0, m1) = (mag[i].log10(), mag[i + 1].log10());
        if m0.is_finite() && m1.is_finite() && (m0 >= 0.0) != (m1 >= 0.0) {
            let t = m0 / (m0 - m1);
            let phase = ph[i] + t * (ph[i + 1] - ph[i]);
            // The phase change that would put L on -1 here, either way round.
            let margin = (phase + 180.0).rem_euclid(360.0);
            let margin = if margin > 180.0 { 360.0 - margin } else { margin };
            crossings += 1;
            crossover.get_or_insert(lerp(i, t));
            if pm.is_none_or(|p| margin < p) {
                pm = Some(margin);
            }
        }
        // Phase crossings of -180 + 360 k.
        let (p0, p1) = ((ph[i] + 180.0) / 360.0, (ph[i + 1] + 180.0) / 360.0);
        if p0.floor() != p1.floor() {
            let level = p0.max(p1).floor();
            let t = (level - p0) / (p1 - p0);
            let m = 10f64.powf(m0 + t * (m1 - m0));
            if m < 1.0 {
                let g = -20.0 * m.log10();
                if gm.is_none_or(|x| g < x) {
                    gm = Some(g);
                    gm_hz = Some(lerp(i, t));
                }
            }
        }
    }
    AxisMargins {
        axis,
        gain_margin_db: gm,
        gain_margin_hz: gm_hz,
        phase_margin_deg: pm,
        crossover_hz: crossover,
        gain_crossings: crossings,
    }
}

/// The closed-loop matrix: plant (2n), servo torques (3), Pade states (3).
fn closed_loop(ss: &StateSpace, k: &LoopConstants, rows: &[usize], cols: &[usize]) -> DMatrix<f64> {
    let n2 = ss.a.nrows();
    let dim = n2 + 6;
    let mut a = DMatrix::<f64>::zeros(dim, dim);
    a.view_mut((0, 0), (n2, n2)).copy_from(&ss.a);
    for (j, &c) in cols.iter().enumerate() {
        a.view_mut((0, n2 + j), (n2, 1)).copy_from(&ss.b.column(c));
    }
    // u = -Ky (C z + D T): row i of -Ky C over the plant states, of -Ky D over the torques.
    let mut uz = DMatrix::<f64>::zeros(3, n2);
    let mut ut = DMatrix::<f64>::zeros(3, 3);
    for i in 0..3 {
        let (ra, rr) = (rows[i], rows[3 + i]);
        for c in 0..n2 {
            uz[(i, c)] = -(k.kp_half[i] * ss.c[(ra, c)] + k.kd[i] * ss.c[(rr, c)]);
        }
        for (j, &cc) in cols.iter().enumerate() {
            ut[(i, j)] = -(k.kp_half[i] * ss.d[(ra, cc)] + k.kd[i] * ss.d[(rr, cc)]);
        }
    }
    let td = 0.5 * k.hold_s;
    let (rate, ts) = (2.0 / td, n2 + 3);
    for i in 0..3 {
        // Pade: p' = (2/td)(u - p), delayed command d = 2 p - u; servo: T' = (d - T)/tau_g.
        for c in 0..n2 {
            a[(ts + i, c)] = rate * uz[(i, c)];
            a[(n2 + i, c)] = -uz[(i, c)] / k.servo_s;
        }
        for j in 0..3 {
            a[(ts + i, n2 + j)] += rate * ut[(i, j)];
            a[(n2 + i, n2 + j)] += -ut[(i, j)] / k.servo_s;
        }
        a[(ts + i, ts + i)] -= rate;
        a[(n2 + i, ts + i)] += 2.0 / k.servo_s;
        a[(n2 + i, n2 + i)] -= 1.0 / k.servo_s;
    }
    a
}

/// The plant rows (attitude x, y, z, rate x, y, z) and columns (torque x, y, z) of the loop.
fn channels(ss: &StateSpace) -> anyhow::Result<(Vec<usize>, Vec<usize>)> {
    let idx = |o: Output| ss.output_index(o).ok_or_else(|| anyhow::anyhow!("the linear model lacks the output {o:?}"));
    let rows = (0..3).map(|a| idx(Output::BusAttitude(a))).chain((0..3).map(|a| idx(Output::BusRate(a)))).collect::<Result<_, _>>()?;
    let cols = (0..3)
        .map(|a| ss.input_index(Input::Torque(a)).ok_or_else(|| anyhow::anyhow!("the linear model lacks the input torque")))
        .collect::<Result<_, _>>()?;
    Ok((rows, cols))
}

/// The per-axis loops `L_x, L_y, L_z` (loop at a time) and `G` at one frequency.
type LoopAt = ([Complex<f64>; 3], DMatrix<Complex<f64>>);

/// [`LoopAt`] at each frequency.
fn loops(ss: &StateSpace, k: &LoopConstants, freqs: &[f64]) -> anyhow::Result<Vec<LoopAt>> {
    let (rows, cols) = channels(ss)?;
    freqs
        .iter()
        .map(|&f| {
            let g = loop_matrix(ss, k, f, &rows, &cols)?;
            Ok(([loop_at_a_time(&g, 0), loop_at_a_time(&g, 1), loop_at_a_time(&g, 2)], g))
        })
        .collect()
}

/// The per-axis loop transfer functions (loop at a time) at each frequency, with the
/// baseline gains of `params` (see [`margins`]).
pub fn loop_response(ss: &StateSpace, cfg: &VipConfig, params: &FswParams<f64>, freqs: &[f64]) -> anyhow::Result<Vec<[Complex<f64>; 3]>> {
    Ok(loops(ss, &constants(cfg, params), freqs)?.into_iter().map(|(l, _)| l).collect())
}

fn analyse_loop(ss: &StateSpace, cfg: &VipConfig, k: &LoopConstants, opts: &MarginOptions) -> anyhow::Result<LoopAnalysis> {
    let (rows, cols) = channels(ss)?;
    let idx = |o: Output| ss.output_index(o).ok_or_else(|| anyhow::anyhow!("the linear model lacks the output {o:?}"));
    let freqs = log_space(GRID_FROM_HZ, 0.5 * cfg.controller.rate_hz, GRID_POINTS);
    let mut per_axis: [Vec<Complex<f64>>; 3] = Default::default();
    let (mut rd_min, mut rd_hz) = (f64::INFINITY, f64::NAN);
    for (&f, (l, g)) in freqs.iter().zip(loops(ss, k, &freqs)?) {
        for (acc, li) in per_axis.iter_mut().zip(l) {
            acc.push(li);
        }
        let rd = (DMatrix::<Complex<f64>>::identity(3, 3) + &g).singular_values().min();
        if rd < rd_min {
            (rd_min, rd_hz) = (rd, f);
        }
    }
    let axes = ["x", "y", "z"].iter().zip(&per_axis).map(|(a, l)| siso_margins(a, &freqs, l)).collect();

    let a_cl = closed_loop(ss, k, &rows, &cols);
    let mut poles: Vec<[f64; 2]> = a_cl.complex_eigenvalues().iter().map(|s| [s.re, s.im]).collect();
    poles.sort_by(|p, q| q[0].total_cmp(&p[0]).then(q[1].total_cmp(&p[1])));
    let is_zero = |p: &[f64; 2]| p[0].hypot(p[1]) < ZERO_POLE_RAD_S;
    let zero_poles = poles.iter().filter(|p| is_zero(p)).count();
    let unstable_poles = poles.iter().filter(|p| !is_zero(p) && p[0] > UNSTABLE_RE_RAD_S).count();

    // The linear response from the initial error: exact discretisation, zero-order in nothing
    // (the closed loop is autonomous).
    let n2 = ss.a.nrows();
    let phi = (&a_cl * RESPONSE_STEP_S).exp();
    let theta = nalgebra::Vector3::from(opts.initial_error_deg.map(f64::to_radians));
    let mut z = DVector::<f64>::zeros(a_cl.nrows());
    // The initial error as a rigid rotation of the whole satellite, in reduced coordinates.
    z.rows_mut(0, n2 / 2).copy_from(&(ss.basis.transpose() * linear::rigid_rotation(cfg, &theta)));
    let n_struts = cfg.n_struts();
    let len_rows: Vec<usize> = (0..n_struts).map(|i| idx(Output::StrutLength(i))).collect::<Result<_, _>>()?;
    let mut peak = vec![0.0f64; n_struts];
    let steps = (opts.horizon_s / RESPONSE_STEP_S).ceil() as usize;
    let plant_c = ss.c.columns(0, n2);
    for _ in 0..=steps {
        let zp = z.rows(0, n2);
        for (p, &r) in peak.iter_mut().zip(&len_rows) {
            *p = p.max(plant_c.row(r).tr_dot(&zp).abs());
        }
        if !z.iter().all(|x| x.is_finite()) {
            peak.iter_mut().for_each(|p| *p = f64::INFINITY);
            break;
        }
        z = &phi * z;
    }
    let zp = z.rows(0, n2);
    let err = nalgebra::Vector3::from_fn(|i, _| plant_c.row(rows[i]).tr_dot(&zp));
    Ok(LoopAnalysis {
        axes,
        mimo_return_difference_min: rd_min,
        mimo_return_difference_hz: rd_hz,
        closed_loop_poles: poles,
        zero_poles,
        unstable_poles,
        peak_travel_m: peak,
        final_error_deg: err.norm().to_degrees(),
    })
}

/// The margins analysis of one failure set (present from the start) for the baseline
/// controller with the flight-software parameters `params` (as
/// `fsw::fsw_params::fsw_params` builds them from `cfg`): the gains are the ones the
/// flight software designs from them ([`PdGains::design`]); the servo lag and the hold
/// come from `cfg`.
pub fn margins(cfg: &VipConfig, params: &FswParams<f64>, failures: &[FailureSpec], opts: &MarginOptions) -> anyhow::Result<MarginResult> {
    let k = constants(cfg, params);
    let mut lin_opts = LinearOptions::new(opts.strut_model, BusMode::Free);
    lin_opts.fix_centre_of_mass = true;
    let ss = state_space(cfg, failures, &lin_opts)?;
    let linear = analyse_loop(&ss, cfg, &k, opts)?;
    let stroke: Vec<f64> = cfg.struts.iter().map(|s| s.params.stroke_limit_m).collect();
    let id = |i: usize| cfg.struts[i].id;
    let mut notes = Vec::new();
    // A fractured strut of eq. 2 has no stops: its travel is bounded by nothing but the
    // linear range. A captive one's stops engage beyond its stroke.
    let free: Vec<u8> = failures.iter().filter(|f| f.kind == FailureKind::Fractured).map(|f| f.strut).collect();
    let beyond: Vec<usize> = (0..cfg.n_struts()).filter(|&i| linear.peak_travel_m[i] > stroke[i] && !free.contains(&id(i))).collect();
    let fractured: Vec<u8> = failures.iter().filter(|f| f.kind == FailureKind::FracturedCaptive).map(|f| f.strut).collect();
    travel_notes(cfg, &linear, &beyond, opts, &mut notes);
    let on_stops: Vec<u8> = beyond.iter().map(|&i| id(i)).filter(|s| fractured.contains(s)).collect();
    let linear_range: Vec<f64> = cfg.struts.iter().map(|s| LINEAR_TRAVEL_FRACTION * cfg.natural_length_m(s)).collect();
    // A mechanism nothing bounds (eq. 2) leaves the loop drifting: not stabilised.
    let unbounded = !free.is_empty() && linear.zero_poles > 0;
    if unbounded {
        notes.push(format!(
            "fractured strut(s) {free:?} (eq. 2) keep no travel stops: nothing of the broken strut bounds the mechanism, and the loop does not stabilise the attitude; where the platform comes to rest (on the healthy struts' stops, far from the reference) is beyond the linear model"
        ));
    }
    let linear_ok = linear.unstable_poles == 0
        && !unbounded
        && beyond.is_empty()
        && linear.peak_travel_m.iter().zip(&linear_range).all(|(p, r)| p.is_finite() && p <= r);
    let far_stops: Vec<u8> =
        beyond.iter().filter(|&&i| fractured.contains(&id(i)) && stroke[i] > linear_range[i]).map(|&i| id(i)).collect();
    let (stable, regime, end_stop) = if !far_stops.is_empty() {
        notes.push(format!(
            "the end stops of fractured strut(s) {far_stops:?} lie beyond {:.0} % of the strut length: the platform leaves the range \
             of the linear model before they engage, and the attitude is not held",
            100.0 * LINEAR_TRAVEL_FRACTION
        ));
        (false, "beyond-linear", None)
    } else if !on_stops.is_empty() {
        let e = end_stop_loop(cfg, failures, &lin_opts, &k, opts, &on_stops)?;
        let ok = e.unstable_poles == 0 && e.zero_poles == 0;
        notes.push(format!(
            "fractured strut(s) {on_stops:?} reach their end stops, and the contacts pass the torque the mechanism cannot: with the contact linearised the loop is {}",
            if ok { "stable; the verdict is that of this regime" } else { "not stable" }
        ));
        (ok, "end-stop", Some(e))
    } else {
        if !beyond.is_empty() {
            notes.push("a strut with its force law (healthy or degraded) reaches its end stop in the linear response: the linear verdict is optimistic".to_string());
        }
        (linear_ok, if unbounded { "unbounded" } else { "linear" }, None)
    };
    if linear.unstable_poles > 0 {
        notes.push(format!("{} closed-loop poles of the linear model in the right half-plane", linear.unstable_poles));
    }
    notes.push(format!(
        "margins loop at a time up to the attitude loop's Nyquist frequency ({} Hz); hold and servo lag included, estimator ideal",
        0.5 * cfg.controller.rate_hz
    ));
    let governing = end_stop.as_ref().unwrap_or(&linear);
    Ok(MarginResult {
        failures: failures.to_vec(),
        strut_model: opts.strut_model.name(),
        stable,
        regime,
        axes: governing.axes.clone(),
        closed_loop_poles: governing.closed_loop_poles.clone(),
        linear: linear.clone(),
        end_stop: end_stop.clone(),
        stroke_m: stroke,
        notes,
    })
}

/// The notes on the linear response: zero poles (a mechanism), struts whose travel
/// passes their stroke.
fn travel_notes(cfg: &VipConfig, linear: &LoopAnalysis, beyond: &[usize], opts: &MarginOptions, notes: &mut Vec<String>) {
    if linear.zero_poles > 0 {
        notes.push(format!(
            "{} closed-loop poles at zero: a mechanism of the platform that no strut resists; the loop cannot hold it, it only \
             drifts",
            linear.zero_poles
        ));
    }
    for &i in beyond {
        notes.push(format!(
            "the linear response from a {:?} deg error needs {:.1} mm of travel on strut {}, beyond its {:.1} mm stroke",
            opts.initial_error_deg,
            1e3 * linear.peak_travel_m[i],
            cfg.struts[i].id,
            1e3 * cfg.struts[i].params.stroke_limit_m
        ));
    }
}

/// The loop with the captive fractured struts `on_stops` on their end stops (the contact
/// linearised, [`LinearOptions::stops_engaged`]).
fn end_stop_loop(
    cfg: &VipConfig,
    failures: &[FailureSpec],
    lin_opts: &LinearOptions,
    k: &LoopConstants,
    opts: &MarginOptions,
    on_stops: &[u8],
) -> anyhow::Result<LoopAnalysis> {
    let mut stop_opts = lin_opts.clone();
    stop_opts.stops_engaged = on_stops.to_vec();
    analyse_loop(&state_space(cfg, failures, &stop_opts)?, cfg, k, opts)
}

/// Nominal and every single-strut failure (fractured, fractured-captive, then stuck, by
/// strut id).
pub fn single_failure_sets(cfg: &VipConfig) -> Vec<Vec<FailureSpec>> {
    let mut sets = vec![Vec::new()];
    for kind in [FailureKind::Fractured, FailureKind::FracturedCaptive, FailureKind::Stuck] {
        for s in &cfg.struts {
            sets.push(vec![FailureSpec::new(s.id, kind)]);
        }
    }
    sets
}
