//! The environment (`vip_model::environment`): gravity gradient and tidal forces on the
//! two bodies of a free-floating satellite, and the one-orbit fault-aware run.
//!
//! - **Pitch libration.** The reference satellite on healthy struts (quasi-rigid: its
//!   slowest flexible mode is ~1e4 times the libration frequency) in a circular orbit,
//!   its roll axis (bus x) along the orbit normal, its bus z axis (least inertia in the
//!   orbit plane) near the local vertical, turned 1 deg in pitch, spinning once per
//!   orbit. A rigid body librates about that equilibrium at `w = n sqrt(3 (I_t - I_r) /
//!   I_n)` (along-track, radial, normal inertia), here with the whole satellite's
//!   inertia about its centre of mass written separately: `I_bus + I_up + mu (d^2 1 -
//!   d d^T)`, `mu` the reduced mass, `d` the up platform's offset. The `mu` part comes
//!   from the tidal forces alone (10 % of `I_t - I_r`), so the test checks them too.
//! - **Angular momentum.** In the same run the momentum about the inertial origin changes
//!   by the integral of the external moments, computed in the test from `3 n^2 r x (I r)`
//!   and `m n^2 (3 r (r . rho) - rho)` on the state of each step (trapezoidal rule).
//! - **One orbit** (`#[ignore]`d, ~40 s in release): `scenarios/fractured-strut-1-orbit-
//!   fault-aware.toml`; the lost axis's drift over the orbit is reported.

use std::f64::consts::TAU;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use vip_model::environment::{Bodies, Environment, Orbit};
use vip_model::{Inputs, Plant, PlantState, StrutModel};
use vip_tests::{reference, workspace_root};

/// Orbit rate of the libration test, rad/s: ten times a LEO rate, for a short run (the
/// closed form holds for any `n` far below the flexible modes, 90 rad/s and up).
const N: f64 = 0.01;
/// Step, s: RK4 error at w h = 5e-5 is nil; 0.005 s is within the flexible-mode limit.
const H: f64 = 0.005;
/// Initial pitch offset, rad.
const THETA0: f64 = 0.017_453_292_519_943_295;

/// The whole satellite's inertia about its centre of mass, bus frame, written from the
/// configuration (not from the model).
fn composite_inertia() -> (Matrix3<f64>, f64, Vector3<f64>) {
    let cfg = reference();
    let (m_b, m_u) = (cfg.bus.mass_kg, cfg.up.body.mass_kg);
    let d = cfg.up.position_bus_m;
    let mu = m_b * m_u / (m_b + m_u);
    let i = cfg.bus.inertia_kg_m2 + cfg.up.body.inertia_kg_m2 + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mu;
    (i, m_u / (m_b + m_u), d)
}

/// The satellite rigidly at the pitch equilibrium turned by `THETA0`, spinning at `N`
/// about the orbit normal `z_e`, its centre of mass at rest at the origin. Bus axes in
/// `e`: x = z_e (normal), y = -y_e, z = x_e (radial at t = 0, phase 0).
fn librating(reference: &PlantState) -> PlantState {
    let lvlh = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        Vector3::z(),
        -Vector3::y(),
        Vector3::x(),
    ])));
    let q = lvlh * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), THETA0);
    let w_e = Vector3::new(0.0, 0.0, N);
    let (_, up_share, d) = composite_inertia();
    let d_e = q * d;
    let mut s = *reference;
    for (body, rho) in [(&mut s.up, d_e * (1.0 - up_share)), (&mut s.bus, -d_e * up_share)] {
        body.attitude = q.into_inner();
        body.omega_rad_s = q.inverse_transform_vector(&w_e);
        body.position_m = rho;
        body.velocity_m_s = w_e.cross(&rho);
    }
    s
}

/// The external moment about the inertial origin on `s` at `t`, e, from the test's own
/// formulas.
fn moment_about_origin(b: &Bodies, t: f64, s: &PlantState) -> Vector3<f64> {
    let r = Vector3::new((N * t).cos(), (N * t).sin(), 0.0);
    let m = b.mass_up_kg + b.mass_bus_kg;
    let c = (s.up.position_m * b.mass_up_kg + s.bus.position_m * b.mass_bus_kg) / m;
    let mut total = Vector3::zeros();
    for (body, mass, inertia) in [(&s.up, b.mass_up_kg, &b.inertia_up), (&s.bus, b.mass_bus_kg, &b.inertia_bus)] {
        let a = body.rotation();
        let rb = a.transpose() * r;
        let torque_e = a * (rb.cross(&(inertia * rb)) * (3.0 * N * N));
        let rho = body.position_m - c;
        let force = (r * (3.0 * r.dot(&rho)) - rho) * (mass * N * N);
        total += torque_e + body.position_m.cross(&force);
    }
    total
}

#[test]
fn val_gravity_gradient_pitch_libration_and_momentum() {
    let cfg = reference();
    let mut plant = Plant::new(&cfg, StrutModel::Massless, H);
    plant.set_state(librating(plant.state()));
    let bodies = Bodies::of(plant.model());
    let env = Environment { orbit: Some(Orbit { rate_rad_s: N, phase_rad: 0.0 }), ..Environment::default() };
    let (i, _, _) = composite_inertia();
    let (i_n, i_t, i_r) = (i[(0, 0)], i[(1, 1)], i[(2, 2)]);
    let w = N * (3.0 * (i_t - i_r) / i_n).sqrt();
    let period = TAU / w;
    let status = plant.status().to_vec();
    let (_, h0) = plant.model().momentum(plant.state(), &status);
    let (mut integral, mut dh_max, mut err_max) = (Vector3::zeros(), 0.0f64, 0.0f64);
    let mut moment = moment_about_origin(&bodies, 0.0, plant.state());
    let (mut crossings, mut last) = (Vec::new(), (0.0, THETA0));
    let n_steps = (2.0 * period / H).ceil() as usize;
    for k in 1..=n_steps {
        plant
            .step_with(H, |t, x| {
                let mut inputs = Inputs::default();
                env.add_to(&bodies, t, x, &mut inputs);
                inputs
            })
            .unwrap();
        let t = k as f64 * H;
        let s = plant.state();
        let next = moment_about_origin(&bodies, t, s);
        integral += (moment + next) * (0.5 * H);
        moment = next;
        let (_, h) = plant.model().momentum(s, &status);
        dh_max = dh_max.max((h - h0).norm());
        err_max = err_max.max((h - h0 - integral).norm());
        // Pitch: the angle from the radial direction to the bus z axis about z_e.
        let r = Vector3::new((N * t).cos(), (N * t).sin(), 0.0);
        let z = s.bus.rotation() * Vector3::z();
        let theta = r.cross(&z).z.atan2(r.dot(&z));
        if theta.signum() != last.1.signum() {
            crossings.push(last.0 + H * last.1 / (last.1 - theta));
        }
        last = (t, theta);
    }
    assert!(crossings.len() >= 4, "{crossings:?}");
    let measured = 2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    println!(
        "libration: small-angle closed form {period:.3} s, measured {measured:.3} s (rel {:.2e}); momentum: change {dh_max:.3e} N m s, \
         off the moment integral by {err_max:.2e}",
        measured / period - 1.0
    );
    // The closed form is the small-angle limit: at amplitude theta0 the sin(2 theta)
    // torque (a Duffing term -2/3 theta^3) lowers the frequency by theta0^2 / 4 = 7.6e-5,
    // next order theta0^4 ~ 1e-7. The struts' static deflection under the spin and the
    // tidal load (1e-8 m on 1 m) shifts it by ~1e-8. 1e-5 allows for those and for the
    // zero crossings' linear interpolation (error ~ (w H)^2 = 2e-9).
    let expected = period * (1.0 + THETA0 * THETA0 / 4.0);
    assert!((measured / expected - 1.0).abs() < 1e-5, "period {measured} s against {expected} s");
    // Trapezoidal rule on a moment that turns at ~2n: (2 n H)^2 / 12 = 1e-8 of it per
    // unit, and RK4's own error far below (observed: 3e-9 of the change).
    assert!(err_max < 1e-7 * dh_max, "momentum off the moment integral by {err_max:e} (change {dh_max:e})");
}

/// The one-orbit fault-aware run with strut 1 fractured (`.ci/run` runs it with the
/// other ignored tests): it completes, the fracture is isolated, the environment is in
/// the summary with the orbit's period, and the lost axis's drift is reported: its end
/// value is the final row's error about the lost axis, its maximum the largest over the
/// rows (sampled at 1 Hz: the summary's maximum, taken at every base tick, is at least
/// that). The drift is printed with the no-environment figure for comparison.
#[test]
#[ignore = "one simulated orbit, ~40 s in release: run with --ignored"]
fn val_one_orbit_fault_aware_reports_the_lost_axis_drift() {
    let path = workspace_root().join("scenarios").join("fractured-strut-1-orbit-fault-aware.toml");
    let prepared = fsw_sim::run::prepare::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut rows: Vec<fsw_sim::run::Row> = Vec::new();
    let started = std::time::Instant::now();
    let s = fsw_sim::run::run(&prepared, Some(&mut rows), |_| {}).unwrap().summary;
    let wall = started.elapsed().as_secs_f64();
    println!("{}", s.verdict);
    println!(
        "lost-axis error at the end {:.4} deg, max {:.4} deg; controllable axes {:.5} deg RMS; wall {wall:.1} s",
        s.faults.lost_axis_error_end_deg, s.faults.lost_axis_error_max_deg, s.faults.controllable_pointing_error_rms_deg
    );
    assert!(s.complete, "{:?}", s.error);
    let env = s.environment.as_ref().expect("the environment is recorded");
    // Kepler, written again: 500 km above R_E = 6378.137 km, mu = 3.986004418e14.
    let a: f64 = 6_878_137.0;
    let period = TAU * (a.powi(3) / 3.986_004_418e14).sqrt();
    assert!((env.orbit_period_s.unwrap() - period).abs() < 1e-9 * period);
    assert!((s.sim_time_s - 5677.0).abs() < 1e-6 && (s.sim_time_s - period).abs() < 1.0);
    assert_eq!(s.faults.detections.len(), 1, "{:?}", s.faults.detections);
    assert_eq!(s.faults.lost_axes.len(), 1);
    let axis = Vector3::from(s.faults.lost_axes[0].axis);
    let about = |r: &fsw_sim::run::Row| axis.dot(&Vector3::from(r.att_err_deg));
    let last = rows.last().unwrap();
    assert!((last.time_s - 5677.0).abs() < 1e-6);
    // The same error at the same tick: rounding only.
    assert!((about(last) - s.faults.lost_axis_error_end_deg).abs() < 1e-9 * about(last).abs().max(1.0));
    let row_max = rows.iter().map(|r| about(r).abs()).fold(0.0, f64::max);
    assert!(s.faults.lost_axis_error_max_deg >= row_max && s.faults.lost_axis_error_max_deg >= s.faults.lost_axis_error_end_deg.abs());
    // What the issue says: the 100-s figure (0.0014 deg) does not hold over an orbit; the
    // same run without the environment drifts 0.005 deg (docs/results.md).
    assert!(s.faults.lost_axis_error_max_deg > 1.0, "drift {} deg", s.faults.lost_axis_error_max_deg);
}
