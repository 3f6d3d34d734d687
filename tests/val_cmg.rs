//! Validation of the CMG cluster (`vip_model::cmg`) against the laws it must obey.
//!
//! - (a) Angular momentum balance of the rotors, up platform not rotating: the reaction
//!   torque equals `-dh/dt`, `h` the cluster momentum. Checked against a central
//!   difference of `momentum_up` along an RK4-integrated gimbal trajectory. The
//!   difference's truncation error is `h^2/6 |h'''|`, `h'''` estimated from the third
//!   difference of the same series; its rounding error `eps |h| / h`.
//! - (b) Up platform rotating at constant `omega`: in the inertial frame the rotors'
//!   momentum is `H = A(t) h`, `A(t) = exp([omega x] t)`, and the torque on the platform
//!   is `-dH/dt = -A (h' + omega x h)`. Checked the same way; without the `-omega x h`
//!   term the check fails by `|omega x h|`.
//! - (c) The gimbal rate never exceeds its limit, for huge, infinite and NaN commands:
//!   at every RK4 stage with the plant step (0.05 tau) and with 1.25 tau, and at every
//!   step result with 2.5 tau (module doc: the stage factors stay in [0, 1] up to
//!   1.295 tau, the step factor `R(-h/tau)` in (0, 1] up to 2.785 tau).
//! - (d) Imbalance spectrum: force and torque on a rigidly held platform (gimbals
//!   fixed), sampled at 10 kHz. The four rotors run 0.083 Hz apart (6000, 6010, 5990,
//!   6005 rpm), so a 2 s record (0.5 Hz resolution, Hann main lobe +/- 1 Hz) cannot
//!   separate them; the record is their common period, 12 s (1200, 1202, 1198, 1201
//!   cycles), where a rectangular-window DFT has no leakage at all: every rotor falls
//!   on its own bin and the bins are orthogonal. Expected per rotor (module doc): the
//!   force's complex amplitude is `U_s Omega^2 e^{i phi} (g - i w)`, `w = s x g` (the
//!   direction turns from `g` towards `s x g`, about `+s`), so its amplitude
//!   `|c| / sqrt 2 = U_s Omega^2`. (The sense itself is checked against the spin vector in
//!   `val_imbalance`.)

use core::convert::Infallible;

use nalgebra::{Rotation3, Vector3};
use vip_model::cmg::{CmgCluster, CmgState};
use vip_model::consts::NUM_CMGS;
use vip_model::integrator::rk4;
use vip_tests::reference;

fn cluster(imbalance: bool) -> CmgCluster {
    CmgCluster::new(&reference().cmg, imbalance)
}

/// A gimbal rate command exercising all four gimbals, saturating on two of them.
fn command(t: f64) -> [f64; NUM_CMGS] {
    let tau = std::f64::consts::TAU;
    [
        1.2 * (tau * 0.5 * t).sin(),
        2.0 * (tau * 0.8 * t + 0.3).sin(),
        -0.7 * (tau * 1.3 * t).sin() + 0.4 * (tau * 0.2 * t).sin(),
        2.5 * (tau * 0.3 * t + 1.0).sin(),
    ]
}

fn initial() -> CmgState {
    CmgState { gimbal_angle_rad: [0.3, -0.2, 0.5, 0.1], gimbal_rate_rad_s: [0.0; NUM_CMGS] }
}

/// Integrates the gimbals under `command` with step `h` for `n` steps; returns the
/// states at t = 0, h, ..., n h.
fn trajectory(c: &CmgCluster, h: f64, n: usize) -> Vec<CmgState> {
    let mut x = initial();
    let mut out = vec![x];
    for k in 0..n {
        let t = k as f64 * h;
        x = rk4(&x, t, h, |t, s| Ok::<_, Infallible>(c.rate(s, &command(t)))).unwrap();
        out.push(x);
    }
    out
}

/// Compares `torque(k)` with `-(H[k+1] - H[k-1]) / 2h` for every interior sample; returns
/// (max error, allowed, max |torque|).
fn check_fd(h: f64, mom: &[Vector3<f64>], torque: impl Fn(usize) -> Vector3<f64>) -> (f64, f64, f64) {
    let n = mom.len();
    let (mut err, mut d3, mut tmax, mut hmax) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 2..n - 2 {
        let fd = -(mom[k + 1] - mom[k - 1]) / (2.0 * h);
        let t = torque(k);
        err = err.max((t - fd).norm());
        tmax = tmax.max(t.norm());
        hmax = hmax.max(mom[k].norm());
        // Third derivative: (H[k+2] - 2 H[k+1] + 2 H[k-1] - H[k-2]) / (2 h^3).
        let third = (mom[k + 2] - mom[k + 1] * 2.0 + mom[k - 1] * 2.0 - mom[k - 2]) / (2.0 * h * h * h);
        d3 = d3.max(third.norm());
    }
    // Truncation h^2/6 |h'''| (doubled: h''' is itself estimated), rounding of the
    // difference of two momenta ~ 4 eps |h| / (2 h).
    let allowed = 2.0 * h * h / 6.0 * d3 + 4.0 * f64::EPSILON * hmax / (2.0 * h);
    (err, allowed, tmax)
}

#[test]
fn val_torque_is_minus_momentum_rate() {
    let c = cluster(false);
    let h = 1e-4;
    let traj = trajectory(&c, h, 30_000);
    let mom: Vec<_> = traj.iter().map(|s| c.momentum_up(s)).collect();
    let (err, allowed, tmax) = check_fd(h, &mom, |k| c.reaction_torque_up(&traj[k], &Vector3::zeros()));
    println!("omega = 0: max |T + dh/dt| = {err:.3e} N m (allowed {allowed:.3e}), max |T| = {tmax:.3} N m, rel {:.2e}", err / tmax);
    assert!(tmax > 10.0, "the profile should produce a sizeable torque, got {tmax}");
    assert!(err <= allowed, "CMG torque differs from -dh/dt by {err:e} N m (allowed {allowed:e})");
    // The Jacobian form agrees: h' = h0 A delta'.
    for s in traj.iter().step_by(997) {
        let a = c.jacobian(s);
        let hdot = a * nalgebra::Vector4::from(s.gimbal_rate_rad_s) * c.rotor_momentum_nms();
        assert!((hdot - c.momentum_rate_up(s)).norm() <= 1e-12 * (1.0 + hdot.norm()));
        for j in 0..NUM_CMGS {
            assert!((a.column(j).norm() - 1.0).abs() < 1e-12);
        }
    }
}

#[test]
fn val_rotating_platform_gyroscopic_term() {
    let c = cluster(false);
    let h = 1e-4;
    let omega = Vector3::new(0.2, -0.3, 0.5);
    let traj = trajectory(&c, h, 20_000);
    let rot = |k: usize| Rotation3::from_scaled_axis(omega * (k as f64 * h));
    let mom_e: Vec<_> = traj.iter().enumerate().map(|(k, s)| rot(k) * c.momentum_up(s)).collect();
    let (err, allowed, tmax) = check_fd(h, &mom_e, |k| rot(k) * c.reaction_torque_up(&traj[k], &omega));
    println!("omega != 0: max |A T + dH/dt| = {err:.3e} N m (allowed {allowed:.3e}), max |T| = {tmax:.3} N m");
    assert!(err <= allowed, "CMG torque in a rotating frame differs from -dH/dt by {err:e} N m");
    // The -omega x h term is what makes it hold: without it the error is |omega x h|.
    let (err0, _, _) = check_fd(h, &mom_e, |k| rot(k) * c.reaction_torque_up(&traj[k], &Vector3::zeros()));
    let gyro = traj.iter().map(|s| omega.cross(&c.momentum_up(s)).norm()).fold(0.0, f64::max);
    println!("without the omega x h term: max error {err0:.3e} N m (max |omega x h| = {gyro:.3e})");
    assert!(err0 > 0.5 * gyro && gyro > 1.0);
    for s in traj.iter().step_by(1009) {
        let d = c.reaction_torque_up(s, &omega) - c.reaction_torque_up(s, &Vector3::zeros());
        assert!((d + omega.cross(&c.momentum_up(s))).norm() <= 1e-12 * (1.0 + d.norm()));
    }
}

#[test]
fn val_rate_limit_respected() {
    let c = cluster(false);
    let limit = c.gimbal_rate_limit_rad_s();
    let tau = c.gimbal_time_constant_s();
    let cmd = [1e6, -1e9, f64::INFINITY, f64::NAN];
    // The servo sees the saturated command (NaN: hold still).
    let r = c.rate(&CmgState::default(), &cmd);
    assert_eq!(r.rate_rate, [limit / tau, -limit / tau, limit / tau, 0.0]);
    // (step, initial rate, whether the RK4 stages are checked too)
    for (h, start, stages) in
        [(5e-4, 0.0, true), (5e-4, -limit, true), (1.25 * tau, -limit, true), (2.5 * tau, -limit, false), (2.5 * tau, limit, false)]
    {
        let mut x = CmgState { gimbal_angle_rad: [0.0; NUM_CMGS], gimbal_rate_rad_s: [start, -start, start, start] };
        let mut worst = 0.0f64;
        // 0.5 s (50 tau), and at least 200 steps (R(-2.5)^200 ~ 1e-38).
        let steps = ((0.5 / h).ceil() as usize).max(200);
        for k in 0..steps {
            x = rk4(&x, k as f64 * h, h, |_, s| {
                if stages {
                    for r in s.gimbal_rate_rad_s {
                        worst = worst.max(r.abs());
                    }
                }
                Ok::<_, Infallible>(c.rate(s, &cmd))
            })
            .unwrap();
            for r in x.gimbal_rate_rad_s {
                worst = worst.max(r.abs());
            }
        }
        let want = [limit, -limit, limit, 0.0];
        let settle = x.gimbal_rate_rad_s.iter().zip(want).map(|(r, w)| (r - w).abs()).fold(0.0, f64::max);
        println!("h = {h:e} s, start {start}, stages checked {stages}: max |rate| = {worst:.17} (limit {limit}), final error {settle:.2e}");
        assert!(worst <= limit, "gimbal rate {worst} exceeds the limit {limit}");
        assert!(settle < 1e-9, "the rate should settle at the limit, off by {settle:e}");
    }
}

/// A rectangular-window DFT of a 3-vector series at bin `k`: `(2/N) sum x_n e^{-i 2 pi k n / N}`,
/// as (real, imaginary) parts.
fn dft_bin(x: &[Vector3<f64>], k: usize) -> (Vector3<f64>, Vector3<f64>) {
    let n = x.len();
    let (mut re, mut im) = (Vector3::zeros(), Vector3::zeros());
    for (i, v) in x.iter().enumerate() {
        let phase = std::f64::consts::TAU * ((k * i) % n) as f64 / n as f64;
        re += v * phase.cos();
        im -= v * phase.sin();
    }
    (re * (2.0 / n as f64), im * (2.0 / n as f64))
}

/// Hermitian norm of a complex 3-vector.
fn cnorm((re, im): &(Vector3<f64>, Vector3<f64>)) -> f64 {
    (re.norm_squared() + im.norm_squared()).sqrt()
}

#[test]
fn val_imbalance_spectrum() {
    let cfg = reference();
    let c = cluster(true);
    let fs = 10_000.0;
    let record_s = 12.0;
    let n = (fs * record_s) as usize;
    let state = initial();
    let (mut force, mut torque) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let (f, t) = c.imbalance_up(i as f64 / fs, &state);
        force.push(f);
        torque.push(t);
    }
    let freqs = c.rotor_frequencies_hz();
    let spin = c.spin_axes(&state);
    let mut rotor_bins = [0usize; NUM_CMGS];
    for j in 0..NUM_CMGS {
        let want = cfg.cmg.cmgs[j].rotor_speed_rpm / 60.0;
        assert!((freqs[j] - want).abs() < 1e-12 * want, "rotor {j}: {} Hz, want {want} Hz", freqs[j]);
        let k = (freqs[j] * record_s).round() as usize;
        assert!((k as f64 / record_s - freqs[j]).abs() < 1e-9, "rotor {j} is not on a bin of the 12 s record");
        rotor_bins[j] = k;
    }
    // Every bin from 95 to 105 Hz: energy only at the rotor bins.
    let peak = (c.static_imbalance_kg_m() * (2.0 * std::f64::consts::PI * 100.0_f64).powi(2)).abs();
    let mut leak = 0.0f64;
    for k in (95.0 * record_s) as usize..=(105.0 * record_s) as usize {
        if !rotor_bins.contains(&k) {
            leak = leak.max(cnorm(&dft_bin(&force, k)) / std::f64::consts::SQRT_2);
        }
    }
    println!("largest force line off the rotor bins (95..105 Hz): {leak:.2e} N (rotor lines ~{peak:.3e} N)");
    assert!(leak < 1e-6 * peak);
    for j in 0..NUM_CMGS {
        let k = rotor_bins[j];
        let omega = c.rotor_speeds_rad_s()[j];
        let phi = c.rotor_phases_rad()[j];
        let g = c.gimbal_axes()[j];
        let w = spin[j].cross(&g);
        let p = c.positions_up_m()[j];
        // e^{i phi} (g - i w) = (cos phi g + sin phi w) + i (sin phi g - cos phi w).
        let (er, ei) = (g * phi.cos() + w * phi.sin(), g * phi.sin() - w * phi.cos());
        let a_f = c.static_imbalance_kg_m() * omega * omega;
        let a_d = c.dynamic_imbalance_kg_m2() * omega * omega;
        let want_f = (er * a_f, ei * a_f);
        let want_t = (er * a_d + p.cross(&er) * a_f, ei * a_d + p.cross(&ei) * a_f);
        let got_f = dft_bin(&force, k);
        let got_t = dft_bin(&torque, k);
        let amp = cnorm(&got_f) / std::f64::consts::SQRT_2;
        let err_f = cnorm(&(got_f.0 - want_f.0, got_f.1 - want_f.1)) / cnorm(&want_f);
        let err_t = cnorm(&(got_t.0 - want_t.0, got_t.1 - want_t.1)) / cnorm(&want_t);
        println!(
            "rotor {}: {:.4} Hz, force amplitude {amp:.6e} N (U_s Omega^2 = {a_f:.6e} N, rel {:.1e}); complex vector rel error force {err_f:.1e}, torque {err_t:.1e}",
            j + 1,
            freqs[j],
            (amp - a_f).abs() / a_f
        );
        assert!((amp - a_f).abs() < 0.01 * a_f);
        assert!(err_f < 0.01 && err_t < 0.01);
    }
    // Off: no load at all.
    let off = cluster(false);
    let (f, t) = off.imbalance_up(0.123, &state);
    assert_eq!((f, t), (Vector3::zeros(), Vector3::zeros()));
}
