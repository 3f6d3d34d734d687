//! The attitude sensors' monitor (`vip_fsw::gyro_fdi`) in the closed loop: every
//! sensor-fault kind on the bus gyro, the up gyro and the star tracker (fault-aware
//! flight software, plant, sensors with their full error models, rotor imbalance, the
//! strut monitor's dither), read back from the run's summary.
//!
//! Each case is either **isolated** as that sensor (summary `sensor_detections`, the
//! sensor's name) or **absorbed** by the estimator (no isolation at all), as the table in
//! `docs/gyro-fdi.md` says and [`CASES`] encodes; in every case no strut is blamed
//! (`detections` and `false_alarms` empty), no other unit is (`unit_false_alarms`
//! empty), no axis is given up, and the largest attitude error from the onset on stays
//! within the case's bound (its derivation on [`Bound`]). Plus: nothing isolated in a
//! 300 s nominal run and in the 3 deg slew.

use std::sync::OnceLock;

use fsw_sim::fsw::gyro_fdi_params::gyro_fdi_params;
use fsw_sim::input::scenario::{ControllerKind, Scenario, load_scenario};
use fsw_sim::link::{FswLink, InProcess};
use fsw_sim::run::{self, Prepared, Row, summary::Summary};
use nalgebra::UnitQuaternion;
use vip_fsw::events::EventLog;
use vip_fsw::{ActuatorCommand, GyroFdi, GyroFdiTelemetry, SensorFrame};
use vip_model::sensors::{RAD_PER_ARCSEC, SensorFault, SensorFaultKind, SensorId};
use vip_msgs::TelemetryMsg;
use vip_tests::workspace_root;

/// The fault onset, s: the 0.5 deg initial error of `nominal.toml` has settled.
const ONSET_S: f64 = 40.0;
/// The run's end, s.
const END_S: f64 = 80.0;

/// The in-process flight software, with a second monitor fed the same frames and
/// commands (the same decisions, and its counters to print).
struct Shadowed {
    inner: InProcess,
    shadow: GyroFdi<f64>,
    log: EventLog<f64, 64>,
}

impl FswLink for Shadowed {
    fn exchange(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>> {
        let cmd = self.inner.exchange(frame, target)?;
        self.shadow.step(frame, &mut self.log);
        self.shadow.note_torque(&cmd.torque_cmd_up_nm);
        let mut sink = [vip_fsw::Event::blank(); 64];
        self.log.drain(&mut sink);
        Ok(cmd)
    }

    fn telemetry(&self) -> Option<&TelemetryMsg> {
        self.inner.telemetry()
    }
}

struct Outcome {
    summary: Summary,
    monitor: GyroFdiTelemetry<f64>,
    /// Largest attitude error from the onset on, rad.
    pointing_max_rad: f64,
    /// Largest bus rate from the onset on, rad/s.
    rate_max_rad_s: f64,
}

fn run_scenario(name: &str, duration_s: f64, faults: Vec<SensorFault>) -> Outcome {
    let mut scn: Scenario = load_scenario(&workspace_root().join("scenarios").join(name)).unwrap();
    scn.controller = ControllerKind::FaultAware;
    scn.duration_s = duration_s;
    scn.sensor_faults = faults;
    let prepared = Prepared::new(scn.clone()).unwrap();
    let base = fsw_sim::fsw::fsw_params::fsw_params::<f64>(&scn.config);
    let shadow = GyroFdi::new(&gyro_fdi_params::<f64>(&scn.config), &base);
    let mut fsw = Shadowed { inner: InProcess::new(&scn).unwrap(), shadow, log: EventLog::new() };
    let mut rows: Vec<Row> = Vec::new();
    let summary = run::run_with(&prepared, Some(&mut rows), &mut fsw, |_| {}).unwrap().summary;
    let from = |r: &&Row| r.time_s >= ONSET_S.min(duration_s / 2.0);
    let norm = |x: &[f64; 3]| x.iter().map(|v| v * v).sum::<f64>().sqrt();
    let pointing_max_rad = rows.iter().filter(from).map(|r| norm(&r.att_err_deg).to_radians()).fold(0.0, f64::max);
    let rate_max_rad_s = rows.iter().filter(from).map(|r| norm(&r.rate_rad_s)).fold(0.0, f64::max);
    Outcome { summary, monitor: *fsw.shadow.telemetry(), pointing_max_rad, rate_max_rad_s }
}

fn nominal() -> &'static Outcome {
    static N: OnceLock<Outcome> = OnceLock::new();
    N.get_or_init(|| run_scenario("nominal.toml", END_S, Vec::new()))
}

/// What a case is expected to end as.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Expect {
    /// Isolated as that sensor.
    Isolated,
    /// Left to the estimator: nothing isolated.
    Absorbed,
}

/// The pointing bound of a case beyond the nominal run's largest error from the onset
/// `e_0` (same seed: the runs are the same until the onset), rad. With `t_d` the
/// isolation's delay after the onset, `T` the time from the onset to the end, `tau` the
/// estimator's time constant (5.4 s), `v` the fault's value, `sqrt 3` for a fault on
/// every axis:
#[derive(Debug, Clone, Copy)]
enum Bound {
    /// A bus-gyro rate error of `v` (bias) is integrated into the estimate until it is
    /// isolated, at most `sqrt 3 v t_d`; a drift `sqrt 3 v t_d^2 / 2`; a dead or frozen
    /// gyro misses the true rate (at most the bus rate seen) for `t_d`. Then the up gyro
    /// stands in: its bias differs from the bus gyro's (which the estimator's bias
    /// estimate has taken up) by at most `db = 5 sqrt 2 sqrt(b_0^2 + (B / 0.6174)^2)` an
    /// axis (the monitor's own allowance: turn-on bias and Gauss-Markov bias at 5 sigma
    /// of their draw), which the complementary filter leaves at most `db tau` behind:
    /// `sqrt 3 db tau` more.
    BusRate,
    /// The up gyro only enters the gyroscopic term `w_up x h` (|h| <= 4 x 20 N m s):
    /// an error `dw` there is a torque `dw |h|`, which the PD holds at
    /// `dw |h| / K_p,min` (K_p,min = 2 J_zz w_n^2 = 305 N m); dead or frozen: `dw` the
    /// bus rate seen plus the platform's.
    UpRate,
    /// The estimate follows the tracker within `tau`: a tracker offset of `sqrt 3 v`.
    StarOffset,
    /// A tracker drifting at `sqrt 3 v` for `T`.
    StarDrift,
    /// Noise times `v` on the tracker: the estimate keeps `sqrt(k / (2 - k))` of it
    /// (`k` = 0.0198), within 6 sigma: `6 v sqrt(2 n_c^2 + n_a^2) sqrt(k / (2 - k))`
    /// (`n_c` across, `n_a` about the boresight).
    StarNoise,
    /// Noise times `v` on a gyro: the estimate integrates it over about `tau`:
    /// `6 v N sqrt(tau)`, plus a share of it through the law's rate.
    GyroNoise,
    /// The loop open while the estimate is stale (`val_estimator_faults`): the bus turns
    /// at most `w_max (T_out + 1 / w_n)`; `v` is the outage.
    Outage,
    /// Outliers refused by the gate or averaged: twice the nominal error.
    Twice,
    /// The star tracker isolated (dead, frozen) after `t_d`: the estimate propagates on
    /// the gyro alone for `T - t_d` with the bias estimate's error `e_b` an axis, adding
    /// `sqrt 3 (6 e_b (T - t_d) + 6 N sqrt(T - t_d))`. `e_b`: the filter's bias-estimate
    /// noise from the tracker's noise (`bias_noise`, per axis across and about the
    /// boresight) and the part of the turn-on bias the bias loop has not yet taken up by
    /// the onset (`bias_left`, of a 1 sigma draw) at its 5 sigma.
    StarLost,
}

struct Case {
    sensor: SensorId,
    kind: SensorFaultKind,
    value: f64,
    duration_s: f64,
    expect: Expect,
    bound: Bound,
}

const fn case(sensor: SensorId, kind: SensorFaultKind, value: f64, duration_s: f64, expect: Expect, bound: Bound) -> Case {
    Case { sensor, kind, value, duration_s, expect, bound }
}

use Bound::*;
use Expect::*;
use SensorFaultKind::*;
use SensorId::{BusGyro, StarTracker, UpGyro};

/// Every kind on each class; values inside the sensor-faults campaign's ranges.
const CASES: [Case; 21] = [
    case(BusGyro, Dead, 0.0, 0.0, Isolated, BusRate),
    case(BusGyro, Frozen, 0.0, 0.0, Isolated, BusRate),
    case(BusGyro, Bias, 3e-5, 0.0, Isolated, BusRate),
    case(BusGyro, Drift, 3e-6, 0.0, Isolated, BusRate),
    case(BusGyro, Noisy, 10.0, 0.0, Absorbed, GyroNoise),
    case(BusGyro, Dropout, 0.0, 1.0, Absorbed, Outage),
    case(BusGyro, Spikes, 5e-3, 0.0, Isolated, BusRate),
    case(UpGyro, Dead, 0.0, 0.0, Isolated, UpRate),
    case(UpGyro, Frozen, 0.0, 0.0, Isolated, UpRate),
    case(UpGyro, Bias, 3e-5, 0.0, Isolated, UpRate),
    case(UpGyro, Drift, 3e-6, 0.0, Isolated, UpRate),
    case(UpGyro, Noisy, 10.0, 0.0, Absorbed, UpRate),
    case(UpGyro, Dropout, 0.0, 1.0, Absorbed, UpRate),
    case(UpGyro, Spikes, 5e-3, 0.0, Isolated, UpRate),
    case(StarTracker, Dead, 0.0, 0.0, Isolated, StarLost),
    case(StarTracker, Frozen, 0.0, 0.0, Isolated, StarLost),
    case(StarTracker, Bias, 1e-4, 0.0, Absorbed, StarOffset),
    case(StarTracker, Drift, 3e-6, 0.0, Absorbed, StarDrift),
    case(StarTracker, Noisy, 10.0, 0.0, Absorbed, StarNoise),
    case(StarTracker, Dropout, 0.0, 1.0, Absorbed, Twice),
    case(StarTracker, Spikes, 1e-3, 0.0, Absorbed, Twice),
];

/// The bias estimate's steady standard deviation, rad/s, from star noise `sigma` (rad,
/// one axis) through the estimator's scalar recursion per star sample (module docs of
/// `vip_fsw::estimator`): with `x` the estimate's error, `e` the bias estimate's and `n`
/// the sample's noise, `theta = n - x`, `e <- e + g theta`, `x <- x + k theta`, then
/// `x <- x + e T` over the next period (`g = T / (20 tau^2)`); the 2x2 covariance
/// iterated to its fixed point.
fn bias_noise(sigma: f64, k: f64, tau: f64) -> f64 {
    let t = 0.1;
    let g = t / (vip_fsw::consts::ESTIMATOR_BIAS_TIME_FACTOR * tau * tau);
    // State (x, e); per sample: correction A = [[1-k, 0], [-g, 1]], noise input [k, g],
    // then propagation P = [[1, T], [0, 1]].
    let a = [[1.0 - k, 0.0], [-g, 1.0]];
    let u = [k, g];
    let p = [[1.0, t], [0.0, 1.0]];
    let m = |x: [[f64; 2]; 2], y: [[f64; 2]; 2]| {
        let mut r = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                r[i][j] = x[i][0] * y[0][j] + x[i][1] * y[1][j];
            }
        }
        r
    };
    let tr = |x: [[f64; 2]; 2]| [[x[0][0], x[1][0]], [x[0][1], x[1][1]]];
    let f = m(p, a);
    let w = m(p, [[u[0] * u[0], u[0] * u[1]], [u[1] * u[0], u[1] * u[1]]]);
    let w = m(w, tr(p));
    let mut c = [[0.0; 2]; 2];
    for _ in 0..100_000 {
        let n = m(m(f, c), tr(f));
        c = [
            [n[0][0] + w[0][0] * sigma * sigma, n[0][1] + w[0][1] * sigma * sigma],
            [n[1][0] + w[1][0] * sigma * sigma, n[1][1] + w[1][1] * sigma * sigma],
        ];
    }
    c[1][1].sqrt()
}

/// The fraction of a constant gyro bias the bias loop has not taken up `t_s` after the
/// start (the noise-free recursion of `bias_noise` from `b` = 0 against a unit bias).
fn bias_left(k: f64, tau: f64, t_s: f64) -> f64 {
    let t = 0.1;
    let g = t / (vip_fsw::consts::ESTIMATOR_BIAS_TIME_FACTOR * tau * tau);
    // Error of the bias estimate `e = b_true - b`; the attitude error grows by `e T`.
    let (mut x, mut e) = (0.0f64, 1.0f64);
    for _ in 0..(t_s / t).round() as u64 {
        x += e * t;
        let theta = -x;
        e += g * theta;
        x += k * theta;
    }
    e.abs()
}

fn check(c: &Case) -> Result<(), String> {
    let nominal = nominal();
    let fault = SensorFault { sensor: c.sensor, kind: c.kind, at_s: ONSET_S, value: c.value, duration_s: c.duration_s };
    let o = run_scenario("nominal.toml", END_S, vec![fault]);
    let f = &o.summary.faults;
    let name = c.sensor.to_string();
    let det = f.sensor_detections.iter().find(|d| d.sensor == name);
    let t_d = det.map_or(END_S - ONSET_S, |d| d.detected_s - ONSET_S);
    let cfg = vip_tests::reference();
    let k = 1.0 - (-0.1f64 / vip_fsw::consts::SUGGESTED_ESTIMATOR_TIME_CONSTANT_S).exp();
    let tau = vip_fsw::consts::SUGGESTED_ESTIMATOR_TIME_CONSTANT_S;
    let s3 = 3f64.sqrt();
    let e0 = nominal.pointing_max_rad;
    let w_n = 2.0 * std::f64::consts::PI * cfg.controller.bandwidth_hz;
    let kp_min = 2.0 * 603.6 * w_n * w_n;
    let h = 4.0 * cfg.cmg.rotor_momentum_nms;
    let extra = match c.bound {
        BusRate => {
            let g = &cfg.sensors.models.gyro;
            let db = 5.0 * 2f64.sqrt() * (g.bias_rad_s.powi(2) + (g.bias_instability_rad_s / 0.6174).powi(2)).sqrt();
            let before = match c.kind {
                Bias => s3 * c.value * t_d,
                Drift => s3 * c.value * t_d * t_d / 2.0,
                // Each spike (+/- v on every axis, 2 % of the 1 kHz samples) turns the
                // estimate by `v dt`: a random walk of 20 steps a second, which the filter
                // forgets over `tau`: `v dt sqrt(20 tau / 2)` an axis, at 6 sigma.
                Spikes => 6.0 * s3 * c.value * 1e-3 * (20.0 * tau / 2.0).sqrt(),
                _ => o.rate_max_rad_s * t_d,
            };
            before + s3 * db * tau
        }
        UpRate => match c.kind {
            Bias => s3 * c.value * h / kp_min,
            Drift => s3 * c.value * t_d * h / kp_min,
            Noisy => 6.0 * c.value * cfg.sensors.gyro_noise_density * h / kp_min,
            Spikes => s3 * c.value * h / kp_min,
            _ => (o.rate_max_rad_s + 1e-3) * h / kp_min,
        },
        StarOffset => s3 * c.value,
        StarDrift => s3 * c.value * (END_S - ONSET_S),
        StarNoise => {
            let n_c = cfg.sensors.star_tracker_noise_arcsec * RAD_PER_ARCSEC;
            let n_a = cfg.sensors.models.star_tracker.about_boresight_noise_arcsec * RAD_PER_ARCSEC;
            6.0 * c.value * (2.0 * n_c * n_c + n_a * n_a).sqrt() * (k / (2.0 - k)).sqrt()
        }
        GyroNoise => 6.0 * c.value * cfg.sensors.gyro_noise_density * tau.sqrt(),
        StarLost => {
            let n_c = cfg.sensors.star_tracker_noise_arcsec * RAD_PER_ARCSEC;
            let n_a = cfg.sensors.models.star_tracker.about_boresight_noise_arcsec * RAD_PER_ARCSEC;
            let (bc, ba) = (bias_noise(n_c, k, tau), bias_noise(n_a, k, tau));
            let left = bias_left(k, tau, ONSET_S) * cfg.sensors.models.gyro.bias_rad_s;
            let e_b = (2.0 * (6.0 * bc).powi(2) + (6.0 * ba).powi(2)).sqrt() + s3 * 5.0 * left;
            let t = END_S - ONSET_S - t_d;
            e_b * t + 6.0 * s3 * cfg.sensors.gyro_noise_density * t.sqrt()
        }
        Outage => o.rate_max_rad_s * (c.duration_s + 1.0 / w_n),
        Twice => e0,
    };
    // 10 % of the nominal error for the different noise the controller's response draws.
    let bound = 1.1 * e0 + extra;
    println!(
        "{name} {}: {:?} (expected {:?}), pointing max {:.3e} rad = {:.5} deg, bound {:.3e} rad (nominal {:.3e}); monitor {:?}",
        c.kind.name(),
        det.map(|d| (&d.kind, d.detected_s - d.onset_s)),
        c.expect,
        o.pointing_max_rad,
        o.pointing_max_rad.to_degrees(),
        bound,
        e0,
        o.monitor
    );
    let name = format!("{name} {}", c.kind.name());
    match c.expect {
        Isolated if det.is_none() => return Err(format!("{name}: not isolated: {f:?}")),
        Absorbed if !f.sensor_detections.is_empty() => return Err(format!("{name}: isolated: {:?}", f.sensor_detections)),
        _ => {}
    }
    if f.sensor_detections.iter().any(|d| d.sensor != c.sensor.to_string()) {
        return Err(format!("{name}: another sensor isolated: {:?}", f.sensor_detections));
    }
    if !f.unit_false_alarms.is_empty() {
        return Err(format!("{name}: other units blamed: {:?}", f.unit_false_alarms));
    }
    if !(f.detections.is_empty() && f.false_alarms.is_empty()) {
        return Err(format!("{name}: strut alarms: {f:?}"));
    }
    if !f.lost_axes.is_empty() {
        return Err(format!("{name}: an axis given up: {:?}", f.lost_axes));
    }
    if matches!(c.bound, StarDrift) {
        // The estimate follows the drifting tracker, so the true error grows at the
        // drift's rate and the summary's growth test (`stable`) trips on that alone; the
        // loop itself must still hold the bus: its rate within nominal plus twice the
        // drift's `sqrt 3 v`.
        if o.rate_max_rad_s > nominal.rate_max_rad_s + 2.0 * s3 * c.value {
            return Err(format!("{name}: bus rate {:.3e} rad/s", o.rate_max_rad_s));
        }
    } else if !o.summary.figures.stable {
        return Err(format!("{name}: unstable"));
    }
    if o.pointing_max_rad > bound {
        return Err(format!("{name}: pointing {:.3e} rad over {bound:.3e}", o.pointing_max_rad));
    }
    Ok(())
}

/// Every case of the class is run; the failures are reported together.
fn check_class(sensor: SensorId) {
    let failed: Vec<String> = CASES.iter().filter(|c| c.sensor == sensor).filter_map(|c| check(c).err()).collect();
    assert!(failed.is_empty(), "{failed:#?}");
}

#[test]
fn val_bus_gyro_faults() {
    check_class(BusGyro);
}

#[test]
fn val_up_gyro_faults() {
    check_class(UpGyro);
}

#[test]
fn val_star_tracker_faults() {
    check_class(StarTracker);
}

/// Nothing isolated in 300 s of nominal operation, nor in the 3 deg slew about every
/// axis (`nominal-slew.toml`, the fault-aware law): in the nominal run the largest
/// window ratio stays below 1; in the slew a window may pass it (the tilt term does not
/// cover the platform's transient in the slew's turn-around, measured ratio 3.6 in one
/// window, `docs/gyro-fdi.md`), but never two in a row: no arbitration is started. No
/// attitude sensor blamed as a unit either.
#[test]
fn val_no_isolation_nominal_or_slew() {
    for (name, duration) in [("nominal.toml", 300.0), ("nominal-slew.toml", 120.0)] {
        let o = run_scenario(name, duration, Vec::new());
        let f = &o.summary.faults;
        println!("{name}: monitor {:?}", o.monitor);
        // The attitude sensors only: the strut sensors' monitor (`fdi`) answers for its
        // own units (in the slew it raises a load-cell drift, printed).
        let attitude = ["bus-gyro", "up-gyro", "star-tracker"];
        let ours: Vec<_> = f.unit_false_alarms.iter().filter(|u| attitude.contains(&u.unit.as_str())).collect();
        println!("{name}: unit false alarms {:?}", f.unit_false_alarms);
        assert!(f.sensor_detections.is_empty() && ours.is_empty(), "{name}: {f:?}");
        if name == "nominal.toml" {
            assert_eq!(o.monitor.windows_over, 0, "{name}: {:?}", o.monitor);
        }
        assert_eq!(o.monitor.arbitrations, 0, "{name}: {:?}", o.monitor);
        assert!(f.detections.is_empty() && f.false_alarms.is_empty(), "{name}: {f:?}");
    }
}
