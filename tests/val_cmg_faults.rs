//! CMG failures in the closed loop (plant with rotor imbalance and the full sensor error
//! models, the fault-aware flight software): each `[[cmg_failures]]` kind on two CMGs is
//! isolated by the CMG monitor (`vip_fsw::cmg_fdi`) with the right kind and within its
//! latency bound, no CMG is named in a nominal hold or a 5.2 deg slew, and the attitude
//! hold on three CMGs stays within its bound.
//!
//! The runs start from `scenarios/nominal.toml` (0.5 deg about each axis, settling in
//! 12 s): the gimbals are turning while the error is taken out, so a stuck gimbal is
//! commanded to move. Latency bounds (`fsw_sim::fsw::cmg_fdi_params`):
//! - gimbal stuck or rate bias: the window holding the onset may be clean, then
//!   `PERSISTENCE` = 2 flagged windows of 0.2 s: at most 3 windows, 0.6 s, provided the
//!   commanded (stuck) or biased motion exceeds twice the 11 urad encoder threshold in a
//!   window (1.1e-4 rad/s), which the recovery's rates (1e-3 rad/s and more) and a
//!   0.01 rad/s bias do.
//! - rotor stop with `tau_r` = 10 s: the momentum departure `h0 (1 - exp(-t / tau_r))`
//!   reaches the 3 N m s threshold at `t1 = -tau_r ln(1 - 3 / 20)` = 1.63 s; then 10
//!   checks in a row 10 ms apart: detection at `t1 + 0.10 s`, to within a check. The
//!   monitor's estimate also carries its model error `e` (the up frame taken as the bus
//!   frame, the rigid inertia; `J sigma_w` of the rate estimate is three orders below),
//!   measured here as the largest departure of the same run without the failure; it
//!   moves the crossing by at most `e / h'`, `h' = (h0 - 3) / tau_r` = 1.7 N m s/s the
//!   departure's growth there.
use fsw_sim::fsw::cmg_fdi_params::{MOMENTUM_DIVISOR, MOMENTUM_PERSISTENCE, MOMENTUM_THRESHOLD_NMS, PERSISTENCE, WINDOW_TICKS};
use fsw_sim::fsw::fault_params::fault_aware_params;
use fsw_sim::input::scenario::{ControllerKind, Scenario, load_scenario};
use fsw_sim::link::FswLink;
use fsw_sim::run::{self, Prepared, Row};
use nalgebra::{UnitQuaternion, Vector3, Vector4};
use vip_fsw::{ActuatorCommand, CmgFinding, CmgSteering, Event, EventCode, FaultAwareController, SensorFrame};
use vip_model::cmg_failure::{CmgFailure, CmgFailureKind};
use vip_tests::workspace_root;

/// Base period, s.
const DT: f64 = 1e-3;

/// The fault-aware flight software in the loop, its events and monitor kept.
struct Direct {
    fsw: FaultAwareController<f64>,
    events: Vec<Event<f64>>,
}

impl FswLink for Direct {
    fn exchange(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>> {
        self.fsw.set_target(*target);
        let cmd = self.fsw.step(frame);
        let mut buf = [Event::blank(); 16];
        let n = self.fsw.drain_events(&mut buf);
        self.events.extend_from_slice(&buf[..n]);
        Ok(cmd)
    }
}

struct Outcome {
    /// `(CMG id, finding, time s, size)` of every CmgFault event.
    findings: Vec<(u8, CmgFinding, f64, f64)>,
    /// Other events that name a fault (strut, sensor).
    other_faults: usize,
    rows: Vec<Row>,
    /// Largest momentum departure the monitor saw, N m s, and its largest encoder ratio.
    max_departure_nms: f64,
    max_angle_ratio: f64,
    complete: bool,
}

fn scenario(name: &str, duration_s: f64, failures: Vec<CmgFailure>) -> Scenario {
    let mut scn: Scenario = load_scenario(&workspace_root().join("scenarios").join(name)).unwrap();
    scn.controller = ControllerKind::FaultAware;
    scn.duration_s = duration_s;
    scn.output_rate_hz = 100.0;
    scn.cmg_failures = failures;
    scn
}

fn run(scn: Scenario) -> Outcome {
    let params = fault_aware_params::<f64>(&scn.config, scn.fault_aware.dither_n).unwrap();
    let mut link = Direct { fsw: FaultAwareController::new(&params).unwrap(), events: Vec::new() };
    let prepared = Prepared::new(scn).unwrap();
    let mut rows: Vec<Row> = Vec::new();
    let summary = run::run_with(&prepared, Some(&mut rows), &mut link, |_| {}).unwrap().summary;
    let findings = link
        .events
        .iter()
        .filter(|e| e.code == EventCode::CmgFault)
        .map(|e| (e.strut, CmgFinding::from_code(e.values[0] as u8).unwrap(), e.tick as f64 * DT, e.values[1]))
        .collect();
    let other_faults =
        link.events.iter().filter(|e| matches!(e.code, EventCode::FaultIsolated | EventCode::SensorIsolated | EventCode::AxisLost)).count();
    let t = link.fsw.cmg_fdi().telemetry();
    Outcome {
        findings,
        other_faults,
        rows,
        max_departure_nms: t.max_momentum_departure_nms,
        max_angle_ratio: t.max_angle_ratio,
        complete: summary.complete,
    }
}

fn failure(cmg_id: usize, kind: CmgFailureKind, at_s: f64) -> CmgFailure {
    CmgFailure { cmg: cmg_id - 1, kind, at_s }
}

/// RMS of the attitude error norm over `[from, to)`, deg.
fn rms(rows: &[Row], from: f64, to: f64) -> f64 {
    let e: Vec<f64> =
        rows.iter().filter(|r| r.time_s >= from && r.time_s < to).map(|r| r.att_err_deg.iter().map(|x| x * x).sum::<f64>()).collect();
    (e.iter().sum::<f64>() / e.len().max(1) as f64).sqrt()
}

/// The gimbal windows' latency bound, s: `PERSISTENCE + 1` windows and a tick.
fn gimbal_latency_bound() -> f64 {
    f64::from(u32::from(PERSISTENCE) + 1) * f64::from(WINDOW_TICKS) * DT + DT
}

fn one_finding(o: &Outcome, id: u8, kind: CmgFinding, onset: f64, latency: (f64, f64)) -> f64 {
    assert!(o.complete);
    assert_eq!(o.findings.len(), 1, "exactly one CMG finding: {:?}", o.findings);
    let (got_id, got_kind, t, size) = o.findings[0];
    assert_eq!((got_id, got_kind), (id, kind), "{:?}", o.findings);
    let dt = t - onset;
    eprintln!("CMG {id} {kind:?}: isolated {dt:.3} s after the onset, size {size:.4e}");
    assert!(dt >= latency.0 && dt <= latency.1, "CMG {id} {kind:?}: latency {dt:.3} s outside {latency:?}");
    assert_eq!(o.other_faults, 0, "no strut or sensor isolated");
    size
}

#[test]
fn gimbal_stuck_isolated_on_two_cmgs() {
    for id in [2, 4] {
        let o = run(scenario("nominal.toml", 6.0, vec![failure(id, CmgFailureKind::GimbalStuck, 2.0)]));
        one_finding(&o, id as u8, CmgFinding::GimbalStuck, 2.0, (0.0, gimbal_latency_bound()));
    }
}

#[test]
fn gimbal_rate_bias_isolated_on_two_cmgs() {
    for (id, bias) in [(1, 0.01), (3, -0.01)] {
        let o = run(scenario("nominal.toml", 8.0, vec![failure(id, CmgFailureKind::GimbalRateBias { bias_rad_s: bias }, 5.0)]));
        let size = one_finding(&o, id as u8, CmgFinding::GimbalRateBias, 5.0, (0.0, gimbal_latency_bound()));
        // The window's mean offset: the bias, less the servo's lag when the onset falls
        // inside the window (at most tau / T = 5 %) and the noise (1e-5 rad/s).
        assert!((size - bias).abs() < 0.06 * bias.abs(), "bias estimate {size} for {bias}");
    }
}

#[test]
fn rotor_stop_isolated_on_two_cmgs() {
    let (tau, h0, onset, end) = (10.0, 20.0, 5.0, 8.0);
    let t1 = -tau * (1.0 - MOMENTUM_THRESHOLD_NMS / h0).ln();
    let growth = (h0 - MOMENTUM_THRESHOLD_NMS) / tau;
    let check = f64::from(MOMENTUM_DIVISOR) * DT;
    let persistence = f64::from(MOMENTUM_PERSISTENCE - 1) * check;
    // The model error: the healthy run's largest departure over the same span.
    let e = run(scenario("nominal.toml", end, Vec::new())).max_departure_nms;
    let shift = e / growth;
    let latency = (t1 + persistence - check - shift, t1 + persistence + check + shift);
    eprintln!("rotor stop: model error {e:.3} N m s, crossing {t1:.3} s, latency bound {latency:.3?} s");
    for id in [1, 2] {
        let o = run(scenario("nominal.toml", end, vec![failure(id, CmgFailureKind::RotorStop { time_constant_s: tau }, onset)]));
        let size = one_finding(&o, id as u8, CmgFinding::RotorStop, onset, latency);
        // Its size is the departure along the spin axis: the threshold, plus what the
        // rotor loses during the persistence (`h'` over `latency.1 - t1`), within `e`.
        let most = MOMENTUM_THRESHOLD_NMS + growth * (latency.1 - t1) + e;
        assert!(size > MOMENTUM_THRESHOLD_NMS - e && size < most, "departure {size} outside [{}, {most}]", MOMENTUM_THRESHOLD_NMS - e);
    }
}

/// No CMG finding in a nominal hold (30 s) or a 5.2 deg slew (40 s, the slew at 20 s);
/// the largest encoder residual and momentum departure are reported against their
/// thresholds (ratios below 1 mean no window came near a flag).
#[test]
fn no_false_cmg_alarm_in_hold_and_slew() {
    for (name, duration) in [("nominal.toml", 30.0), ("nominal-slew.toml", 40.0)] {
        let o = run(scenario(name, duration, Vec::new()));
        assert!(o.complete);
        assert!(o.findings.is_empty(), "{name}: {:?}", o.findings);
        eprintln!(
            "{name}: largest encoder residual {:.2} of its threshold, largest momentum departure {:.3} N m s (threshold {MOMENTUM_THRESHOLD_NMS})",
            o.max_angle_ratio, o.max_departure_nms
        );
        assert!(o.max_angle_ratio < 1.0, "{name}: encoder residual {}", o.max_angle_ratio);
        // The threshold is set at twice the slew's model error (`cmg_fdi_params`), so that
        // a spin-down's latency moves by at most half the threshold's crossing.
        assert!(o.max_departure_nms < 0.5 * MOMENTUM_THRESHOLD_NMS, "{name}: departure {}", o.max_departure_nms);
    }
}

/// Three-CMG attitude hold: CMG 2 stuck at 2 s, isolated and steered around. Bound: the
/// loss of a CMG changes the loop only by the steering's SR bias
/// `lambda / (sigma_min(A A^T) + lambda)` on the three remaining columns (a torque
/// shortfall, computed here at the end's gimbal angles), so the hold's RMS error over the
/// last 20 s is at most the nominal run's (same seed, same noise streams) divided by
/// `1 - bias`, times `1 + s` for the difference of the error the imbalance and noise
/// excite through other gimbal angles: `s` the spread `(max - min) / mean` of the
/// nominal hold's RMS over its four disjoint 5 s stretches (measured here; the 20 s
/// figure scatters less than a 5 s one).
#[test]
fn three_cmg_attitude_hold_within_bound() {
    let (end, from) = (40.0, 20.0);
    let nominal = run(scenario("nominal.toml", end, Vec::new()));
    let failed = run(scenario("nominal.toml", end, vec![failure(2, CmgFailureKind::GimbalStuck, 2.0)]));
    assert_eq!(failed.findings.len(), 1);
    let last = failed.rows.last().unwrap();
    let params = fault_aware_params::<f64>(&scenario("nominal.toml", end, Vec::new()).config, 0.0).unwrap();
    let steering = CmgSteering::new(&params.base.cmg);
    let mut a = steering.torque_matrix(&last.gimbal_angle_rad);
    a.column_mut(1).fill(0.0);
    let aat = a * a.transpose();
    let lambda = params.base.cmg.sr_lambda0 * (-params.base.cmg.sr_mu * aat.determinant()).exp();
    let sigma_min = nalgebra::SymmetricEigen::new(aat).eigenvalues.min();
    let bias = lambda / (sigma_min + lambda);
    let (rms_4, rms_3) = (rms(&nominal.rows, from, end), rms(&failed.rows, from, end));
    let stretches: Vec<f64> = (0..4).map(|i| rms(&nominal.rows, from + 5.0 * i as f64, from + 5.0 * (i + 1) as f64)).collect();
    let (lo, hi) = stretches.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), x| (lo.min(*x), hi.max(*x)));
    let spread = (hi - lo) / (stretches.iter().sum::<f64>() / 4.0);
    let bound = rms_4 / (1.0 - bias) * (1.0 + spread);
    // What the two runs differ by, sample by sample (the common part is the estimator's
    // error, which the actuators do not change).
    let diff: Vec<f64> = nominal
        .rows
        .iter()
        .zip(failed.rows.iter())
        .filter(|(r, _)| r.time_s >= from && r.time_s < end)
        .map(|(a, b)| a.att_err_deg.iter().zip(b.att_err_deg.iter()).map(|(x, y)| (x - y).powi(2)).sum::<f64>())
        .collect();
    let diff_rms = (diff.iter().sum::<f64>() / diff.len().max(1) as f64).sqrt();
    eprintln!("three-CMG hold: RMS of the error's difference from the four-CMG run {diff_rms:.3e} deg");
    eprintln!(
        "three-CMG hold: {rms_3:.4e} deg RMS ({rms_4:.4e} on four), SR bias {bias:.2e}, 5 s spread {spread:.3}, bound {bound:.4e} deg"
    );
    assert!(rms_3 <= bound, "three-CMG hold {rms_3:e} deg > bound {bound:e}");
    // The stuck gimbal stays where it stuck, and the others still steer.
    let at_stick = failed.rows.iter().find(|r| r.time_s >= 2.01).unwrap().gimbal_angle_rad[1];
    assert!((last.gimbal_angle_rad[1] - at_stick).abs() < 1e-9);
    let moved = Vector4::from(last.gimbal_angle_rad) - Vector4::from(failed.rows[0].gimbal_angle_rad);
    assert!(moved.iter().enumerate().any(|(j, d)| j != 1 && d.abs() > 1e-4));
}

/// Directions on the unit sphere (Fibonacci lattice), `n` of them.
fn directions(n: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5.0_f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// The lost capability with three CMGs (`docs/cmg-faults.md`). The momentum the cluster
/// can reach along a unit direction `d` (its envelope there) is `h0 sum_j |P_j d|`,
/// `P_j = I - g_j g_j^T` (each spin axis turned to the projection of `d` onto its gimbal
/// plane); the singular states are, for each unit `u` and signs `e_j`, the spin axes
/// `s_j = e_j P_j u / |P_j u|` (every torque axis `g_j x s_j` then normal to `u`): all
/// signs positive is the envelope, mixed signs the internal singular surfaces, at the
/// momentum `h0 sum_j s_j`. Checked: the envelope formula against the largest `d . h`
/// over a grid of gimbal angles (three CMGs, 48 steps each, so within `h0 3 (1 - cos(pi /
/// 48))` below), and every internal singular state against `det(A A^T) = 0` of the
/// steering's own torque matrix. Reported: the envelope's smallest and largest radius
/// with four and with three CMGs, and the smallest momentum of a three-CMG internal
/// singular state (with four CMGs, the same figure for comparison).
#[test]
fn three_cmg_envelope_and_singular_states() {
    let params = fault_aware_params::<f64>(&scenario("nominal.toml", 1.0, Vec::new()).config, 0.0).unwrap();
    let cmg = &params.base.cmg;
    let steering = CmgSteering::new(cmg);
    let h0 = steering.rotor_momentum_nms();
    let g: Vec<Vector3<f64>> = cmg.gimbal_axes_up.iter().map(|v| v.normalize()).collect();
    let s0: Vec<Vector3<f64>> = cmg.spin_axes_at_zero_up.iter().map(|v| v.normalize()).collect();
    let project = |j: usize, d: &Vector3<f64>| d - g[j] * g[j].dot(d);
    let envelope = |used: &[usize], d: &Vector3<f64>| used.iter().map(|&j| project(j, d).norm()).sum::<f64>() * h0;
    let angle_of = |j: usize, s: &Vector3<f64>| s.dot(&g[j].cross(&s0[j])).atan2(s.dot(&s0[j]));
    let dirs = directions(4000);
    let all = [0, 1, 2, 3];
    let three = [0, 2, 3]; // CMG 2 out (the pyramid's symmetry makes any one the same)
    let radius =
        |used: &[usize]| dirs.iter().map(|d| envelope(used, d)).fold((f64::INFINITY, 0.0_f64), |(lo, hi), x| (lo.min(x), hi.max(x)));
    let (lo4, hi4) = radius(&all);
    let (lo3, hi3) = radius(&three);
    let worst = dirs.iter().min_by(|a, b| envelope(&three, a).total_cmp(&envelope(&three, b))).unwrap();
    eprintln!(
        "envelope: four CMGs {lo4:.2} to {hi4:.2} N m s, three {lo3:.2} to {hi3:.2} N m s (smallest along {:.3?}, CMG 2's gimbal axis {:.3?})",
        worst.as_slice(),
        g[1].as_slice()
    );
    // The formula against a brute-force search, three CMGs.
    let steps = 48;
    let grid: Vec<f64> = (0..steps).map(|k| 2.0 * std::f64::consts::PI * k as f64 / steps as f64).collect();
    let grid_error = h0 * 3.0 * (1.0 - (std::f64::consts::PI / steps as f64).cos());
    for d in directions(12) {
        let mut best = f64::NEG_INFINITY;
        for a in &grid {
            for b in &grid {
                for c in &grid {
                    // CMG 2 out: its spin axis at zero taken away.
                    let h = steering.momentum_nms(&[*a, 0.0, *b, *c]) - s0[1] * h0;
                    best = best.max(d.dot(&h));
                }
            }
        }
        let formula = envelope(&three, &d);
        assert!(best <= formula + 1e-9 && best >= formula - grid_error, "envelope along {d:?}: search {best}, formula {formula}");
    }
    // Internal singular states: the smallest momentum, three and four CMGs.
    let smallest_internal = |used: &[usize]| {
        let mut smallest = (f64::INFINITY, Vector3::zeros());
        for u in &dirs {
            for signs in 1..(1u32 << used.len()) - 1 {
                let mut angles = [0.0; 4];
                let mut h = Vector3::zeros();
                for (k, &j) in used.iter().enumerate() {
                    let e = if signs & (1 << k) != 0 { -1.0 } else { 1.0 };
                    let s = project(j, u).normalize() * e;
                    angles[j] = angle_of(j, &s);
                    h += s * h0;
                }
                let mut a = steering.torque_matrix(&angles);
                for j in 0..4 {
                    if !used.contains(&j) {
                        a.column_mut(j).fill(0.0);
                    }
                }
                let det = (a * a.transpose()).determinant();
                assert!(det.abs() < 1e-9, "not singular: det {det}");
                if h.norm() < smallest.0 {
                    smallest = (h.norm(), h);
                }
            }
        }
        smallest
    };
    let (m3, at3) = smallest_internal(&three);
    let (m4, _) = smallest_internal(&all);
    eprintln!("internal singular states: three CMGs from {m3:.2} N m s (at {:.2?}), four from {m4:.2} N m s", at3.as_slice());
    assert!(lo3 < lo4 && hi3 < hi4);
}
