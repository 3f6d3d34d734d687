//! Validation of the baseline attitude controller (`vip_fsw::BaselineController`) in a
//! rigid-body closed loop against the analytic second-order response it is designed for.
//!
//! Plant (here, independent of the code under test): the whole satellite rigid, total
//! inertia `J` about the system centre of mass (from `config/vip-reference.toml`), four
//! CMGs with an ideal gimbal-rate servo (`delta' = command`, held over each 1 ms base
//! period), no external torque:
//!
//! ```text
//!     J w' = -w x (J w + h) - h',   h = h0 sum s_j(delta_j),   h' = h0 sum delta_j' (g_j x s_j)
//!     q'   = 1/2 q (x) [0, w]
//! ```
//!
//! which is `J w' + w x J w = T` with `T = -h' - w x h` the CMG torque: the rigid
//! satellite `J theta'' = T` of the design, with its (here tiny) gyroscopic term. RK4 at
//! the base period. Perfect sensors: star tracker (true attitude) at 10 Hz, bus and up
//! gyro (true rate) and gimbal angles every tick.
//!
//! Expected: the gains make each small-angle axis `theta'' + 2 zeta w_n theta' + w_n^2
//! theta = 0` (`w_n = 2 pi 0.08 Hz`, `zeta = 0.7`). From `theta(0) = 0.5 deg`,
//! `theta'(0) = 0` on each axis the reference response is
//! `theta(t) = theta0 e^{-zeta w_n t} (cos w_d t + zeta / sqrt(1 - zeta^2) sin w_d t)`,
//! `w_d = w_n sqrt(1 - zeta^2)`, whose envelope `theta0 e^{-zeta w_n t} / sqrt(1 - zeta^2)`
//! reaches 0.01 deg at `t_env = -ln(0.01 / 0.5 sqrt(1 - zeta^2)) / (zeta w_n)` = 12.07 s.
//! The settling time (last time an axis error exceeds 0.01 deg) of the reference itself,
//! on the same 1 ms grid, is the number compared against.
//!
//! Tolerance, 20 % of the reference settling time, and why it is safe: what the linear
//! reference leaves out is small. The 100 Hz zero-order hold acts as a delay of half a
//! period, 5 ms (0.14 deg of phase at `w_n`), which offsets the response by at most
//! `max|theta'| T / 2 = 0.115 deg/s * 5 ms = 5.8e-4 deg`; `sin(theta/2)` vs `theta/2` is
//! `theta^2 / 24` = 1e-5 relative at 0.87 deg; the singularity-robust bias is below
//! `lambda <= 0.01 exp(-10 * 1.18) = 7e-8` relative (det(A A^T) >= 1.18 here); the gyroscopic term `w x J w` is second order in the error; the
//! estimator sees exact samples (its f32 rounding is about 1e-6 rad). Each moves the
//! 0.01 deg crossing by well under 1 % (measured: -0.15 to -0.19 %). Because the crossing
//! happens on the decaying undershoot lobe (peak 0.023 deg at 8.7 s), where a change of
//! the response shifts it by `change / |theta'|`, the test also bounds the whole
//! trajectory: the closed-loop error stays within 0.002 deg (0.4 % of `theta0`, 3.4
//! times the hold's offset; measured 8.4e-4 deg) of the reference at every tick. 20 %
//! is reached by a wrong gain scale: dropping the factor 2 of `K_p` (`w_n / sqrt 2`,
//! `zeta sqrt 2`) settles at 16.1 s, +35 %; a `K_p` twice too large settles at 11.4 s,
//! -4 %, which only the trajectory bound catches.
//! The same loop runs with the controller in f32 (plant in f64).

use fsw_sim::fsw::fsw_params::fsw_params;
use nalgebra::{Matrix3, Quaternion, RealField, UnitQuaternion, Vector3};
use vip_fsw::{BaselineController, FswParams, Mode, SensorFrame};
use vip_tests::reference;

const THETA0_DEG: f64 = 0.5;
const THRESHOLD_DEG: f64 = 0.01;
const DURATION_S: f64 = 40.0;

fn to<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

fn back<T: RealField + Copy>(x: T) -> f64 {
    nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN)
}

/// The plant: rigid satellite with its CMGs (written from `docs/MODEL.md` section 6, not
/// taken from the flight software).
struct Plant {
    j: Matrix3<f64>,
    j_inv: Matrix3<f64>,
    g: [Vector3<f64>; 4],
    s0: [Vector3<f64>; 4],
    h0: f64,
}

#[derive(Clone, Copy)]
struct State {
    q: Quaternion<f64>,
    w: Vector3<f64>,
    delta: [f64; 4],
}

impl Plant {
    fn spin(&self, j: usize, d: f64) -> Vector3<f64> {
        self.s0[j] * d.cos() + self.g[j].cross(&self.s0[j]) * d.sin()
    }

    fn momentum(&self, delta: &[f64; 4]) -> Vector3<f64> {
        (0..4).map(|j| self.spin(j, delta[j])).sum::<Vector3<f64>>() * self.h0
    }

    fn momentum_rate(&self, delta: &[f64; 4], rate: &[f64; 4]) -> Vector3<f64> {
        (0..4).map(|j| self.g[j].cross(&self.spin(j, delta[j])) * rate[j]).sum::<Vector3<f64>>() * self.h0
    }

    fn derivative(&self, s: &State, rate: &[f64; 4]) -> State {
        let h = self.momentum(&s.delta);
        let wdot = self.j_inv * (-s.w.cross(&(self.j * s.w + h)) - self.momentum_rate(&s.delta, rate));
        State { q: s.q * Quaternion::from_imag(s.w) * 0.5, w: wdot, delta: *rate }
    }

    fn rk4(&self, s: &State, rate: &[f64; 4], dt: f64) -> State {
        let add = |a: &State, b: &State, k: f64| State {
            q: a.q + b.q * k,
            w: a.w + b.w * k,
            delta: std::array::from_fn(|j| a.delta[j] + b.delta[j] * k),
        };
        let k1 = self.derivative(s, rate);
        let k2 = self.derivative(&add(s, &k1, dt / 2.0), rate);
        let k3 = self.derivative(&add(s, &k2, dt / 2.0), rate);
        let k4 = self.derivative(&add(s, &k3, dt), rate);
        let mut n = add(&add(&add(&add(s, &k1, dt / 6.0), &k2, dt / 3.0), &k3, dt / 3.0), &k4, dt / 6.0);
        n.q = n.q.normalize();
        n
    }
}

/// The closed loop from 0.5 deg per axis, with the controller in `T`.
struct Trace {
    dt: f64,
    /// Per tick: rotation vector of `q_target^-1 q`, deg.
    error_deg: Vec<Vector3<f64>>,
    max_gimbal_rate: f64,
    min_singularity: f64,
    standby_ticks: usize,
}

fn closed_loop<T: RealField + Copy>(p64: &FswParams<f64>) -> Trace {
    let params = fsw_params::<T>(&reference());
    let mut ctl = BaselineController::new(&params).expect("reference parameters are valid");
    let plant = Plant {
        j: p64.inertia_total_bus_kg_m2,
        j_inv: p64.inertia_total_bus_kg_m2.try_inverse().expect("inertia invertible"),
        g: p64.cmg.gimbal_axes_up.map(|v| v.normalize()),
        s0: p64.cmg.spin_axes_at_zero_up.map(|v| v.normalize()),
        h0: p64.cmg.rotor_momentum_nms,
    };
    let target = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
    ctl.set_target(UnitQuaternion::new_normalize(Quaternion::from(target.into_inner().coords.map(to::<T>))));
    let theta0 = Vector3::repeat(THETA0_DEG.to_radians());
    let mut s = State { q: (target * UnitQuaternion::from_scaled_axis(theta0)).into_inner(), w: Vector3::zeros(), delta: [0.0; 4] };

    let dt = 1.0 / p64.base_rate_hz;
    let star_every = (p64.base_rate_hz / p64.star_tracker_rate_hz).round() as u64;
    let n = (DURATION_S / dt).round() as u64;
    let mut tr = Trace { dt, error_deg: Vec::new(), max_gimbal_rate: 0.0, min_singularity: f64::INFINITY, standby_ticks: 0 };
    for tick in 0..=n {
        let q = UnitQuaternion::new_normalize(s.q);
        tr.error_deg.push((target.inverse() * q).scaled_axis().map(f64::to_degrees));
        let w = s.w.map(to::<T>);
        let frame = SensorFrame::<T> {
            tick,
            time_s: to(tick as f64 * dt),
            star_q_inertial_from_bus: [q.w, q.i, q.j, q.k].map(to::<T>),
            star_fresh: tick.is_multiple_of(star_every),
            omega_bus_rad_s: w.into(),
            bus_gyro_fresh: true,
            omega_up_rad_s: w.into(),
            up_gyro_fresh: true,
            n_struts: 6,
            gimbal_angle_rad: s.delta.map(to::<T>),
            ..SensorFrame::default()
        };
        let cmd = ctl.step(&frame);
        assert!(cmd.is_finite());
        if cmd.mode == Mode::Standby {
            tr.standby_ticks += 1;
        } else {
            tr.min_singularity = tr.min_singularity.min(back(cmd.singularity_measure));
        }
        let rate = cmd.gimbal_rate_cmd_rad_s.map(back::<T>);
        tr.max_gimbal_rate = rate.iter().fold(tr.max_gimbal_rate, |m, r| m.max(r.abs()));
        s = plant.rk4(&s, &rate, dt);
    }
    let t = ctl.telemetry();
    assert_eq!((t.overruns, t.steering_failures, t.invalid_gimbal_angles, t.rate_limited), (0, 0, 0, 0));
    tr
}

/// Last time the signal exceeds the threshold (0 if never).
fn settling_time(dt: f64, samples: impl Iterator<Item = f64>) -> f64 {
    samples.enumerate().filter(|(_, x)| x.abs() > THRESHOLD_DEG).last().map_or(0.0, |(k, _)| (k + 1) as f64 * dt)
}

/// The reference response of the linear design, deg.
fn reference_response(zeta: f64, wn: f64, t: f64) -> f64 {
    let s = (1.0 - zeta * zeta).sqrt();
    THETA0_DEG * (-zeta * wn * t).exp() * ((wn * s * t).cos() + zeta / s * (wn * s * t).sin())
}

fn check(tr: &Trace, p: &FswParams<f64>, label: &str) {
    let (zeta, wn) = (p.damping_ratio, p.natural_frequency_rad_s());
    let t_env = -(THRESHOLD_DEG / THETA0_DEG * (1.0 - zeta * zeta).sqrt()).ln() / (zeta * wn);
    let t_ref = settling_time(tr.dt, (0..tr.error_deg.len()).map(|k| reference_response(zeta, wn, k as f64 * tr.dt)));
    let mut max_dev = 0.0f64;
    for (k, e) in tr.error_deg.iter().enumerate() {
        let r = reference_response(zeta, wn, k as f64 * tr.dt);
        max_dev = max_dev.max((e - Vector3::repeat(r)).amax());
    }
    println!(
        "{label}: w_n = {wn:.5} rad/s, zeta = {zeta}; envelope time {t_env:.3} s, reference settling {t_ref:.3} s; \
         standby ticks {}, max gimbal rate {:.4} rad/s, min det(AA^T) {:.4}, max deviation from reference {max_dev:.2e} deg",
        tr.standby_ticks, tr.max_gimbal_rate, tr.min_singularity
    );
    assert!((t_env - 12.07).abs() < 0.01, "envelope time {t_env}");
    for axis in 0..3 {
        let ts = settling_time(tr.dt, tr.error_deg.iter().map(|e| e[axis]));
        let rel = (ts - t_ref) / t_ref;
        println!("{label}: axis {axis}: settled to {THRESHOLD_DEG} deg at {ts:.3} s ({:+.3} % of the reference)", rel * 100.0);
        assert!(rel.abs() <= 0.20, "{label} axis {axis}: settling {ts} s vs reference {t_ref} s");
        assert!(ts <= t_env * 1.2, "{label} axis {axis}: settling {ts} s beyond the envelope time {t_env} s");
        let last = tr.error_deg.last().map_or(f64::NAN, |e| e[axis]);
        assert!(last.abs() < THRESHOLD_DEG, "{label} axis {axis}: final error {last} deg");
    }
    assert!(max_dev < 0.002, "{label}: trajectory off the reference by {max_dev} deg");
    // Standby only until the first attitude tick (the star tracker samples at tick 0).
    assert!(tr.standby_ticks == 0, "{label}: {} standby ticks", tr.standby_ticks);
    assert!(tr.max_gimbal_rate < p.cmg.gimbal_rate_limit_rad_s);
}

#[test]
fn val_baseline_settling_f64() {
    let p = fsw_params::<f64>(&reference());
    let tr = closed_loop::<f64>(&p);
    check(&tr, &p, "f64");
}

#[test]
fn val_baseline_settling_f32() {
    let p = fsw_params::<f64>(&reference());
    let tr = closed_loop::<f32>(&p);
    check(&tr, &p, "f32");
}
