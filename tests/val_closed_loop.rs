//! Validation of the closed loop (plant + CMGs + sensors + baseline flight software)
//! against the rigid-body design, and regression of its determinism.
//!
//! The rigid-body design: each axis `theta'' + 2 zeta w_n theta' + w_n^2 theta = 0`
//! (`w_n = 2 pi bandwidth_hz`, `zeta = damping_ratio`) from `theta0` at rest, whose
//! settling time to 0.01 deg is computed here on a fine grid (independent of the code
//! under test).

use std::path::Path;

use fsw_sim::input::scenario::{Scenario, load_scenario};
use fsw_sim::output::run_dir;
use fsw_sim::run::{self, Prepared, summary};
use vip_model::{Failure, FailureKind};
use vip_tests::workspace_root;

fn scenario(name: &str) -> Scenario {
    let path = workspace_root().join("scenarios").join(name);
    load_scenario(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Settling time of the rigid second-order design from `theta0_deg` to `threshold_deg`.
fn rigid_settling_s(scn: &Scenario, theta0_deg: f64, threshold_deg: f64) -> f64 {
    let wn = 2.0 * std::f64::consts::PI * scn.config.controller.bandwidth_hz;
    let z = scn.config.controller.damping_ratio;
    let wd = wn * (1.0 - z * z).sqrt();
    let mut last = 0.0;
    let dt = 1e-4;
    for k in 0..(100.0 / dt) as usize {
        let t = k as f64 * dt;
        let th = theta0_deg * (-z * wn * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin());
        if th.abs() > threshold_deg {
            last = t;
        }
    }
    last
}

fn run(scn: &Scenario) -> summary::Summary {
    run::run(&Prepared::new(scn.clone()).unwrap(), None, |_| {}).unwrap().summary
}

/// The nominal closed loop, with imbalance and sensor noise, settles within 20 % of
/// the rigid-body design: the platform modes (>= 4.5 Hz) sit far above the 0.08 Hz
/// loop, so they delay it by little.
#[test]
fn val_nominal_settles_as_designed() {
    let mut scn = scenario("nominal.toml");
    scn.duration_s = 40.0;
    let s = run(&scn);
    let design = rigid_settling_s(&scn, 0.5, 0.01);
    let got = s.figures.settling_time_s.expect("nominal run settles");
    println!("nominal settling {got:.3} s, rigid design {design:.3} s ({:+.2} %)", 100.0 * (got / design - 1.0));
    assert!(s.figures.stable);
    assert!((got - design).abs() < 0.2 * design, "settling {got} s vs design {design} s");
}

/// All six struts stuck from t = 0: the satellite is rigid. Without noise and
/// imbalance it must follow the rigid design closely (1 %: the 100 Hz hold and the
/// gimbal servo lag move the 0.01 deg crossing by a few tenths of a percent), and it
/// must transmit the rotor disturbance fully (far more rotor-band torque than nominal).
#[test]
fn val_rigid_mount_behaves_as_rigid_satellite() {
    let mut scn = scenario("nominal.toml");
    scn.duration_s = 40.0;
    scn.disturbances.sensor_noise = false;
    scn.disturbances.imbalance = false;
    scn.failures = (1..=6).map(|strut| Failure::new(strut, FailureKind::Stuck, 0.0)).collect();
    let s = run(&scn);
    let design = rigid_settling_s(&scn, 0.5, 0.01);
    let got = s.figures.settling_time_s.expect("rigid mount settles");
    println!("rigid-mount settling {got:.3} s, rigid design {design:.3} s ({:+.2} %)", 100.0 * (got / design - 1.0));
    assert!((got - design).abs() < 0.01 * design, "settling {got} s vs design {design} s");

    let mut with_imbalance = scenario("rigid-mount.toml");
    with_imbalance.duration_s = 20.0;
    let mut nominal = scenario("nominal.toml");
    nominal.duration_s = 20.0;
    let (r, n) = (run(&with_imbalance), run(&nominal));
    println!(
        "rotor-band torque: rigid {:.3e} N m, nominal {:.3e} N m",
        r.figures.rotor_band_torque_rms_nm, n.figures.rotor_band_torque_rms_nm
    );
    assert!(r.figures.rotor_band_torque_rms_nm > 10.0 * n.figures.rotor_band_torque_rms_nm);
}

/// Same scenario, same seed: the same bytes, twice.
#[test]
fn regress_same_seed_same_timeseries() {
    let mut scn = scenario("stuck-strut-1.toml");
    scn.duration_s = 25.0;
    let dir = std::env::temp_dir().join(format!("vip-determinism-{}", std::process::id()));
    let (a, b) = (dir.join("a"), dir.join("b"));
    run_dir::run(&Prepared::new(scn.clone()).unwrap(), &a, |_| {}).unwrap();
    run_dir::run(&Prepared::new(scn.clone()).unwrap(), &b, |_| {}).unwrap();
    let read = |d: &Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    let (ta, tb) = (read(&a), read(&b));
    assert!(ta.len() > 100_000, "a real time series: {} bytes", ta.len());
    assert!(ta == tb, "timeseries.csv differs between two runs of the same scenario and seed");
    // A different seed changes the noise, hence the file.
    scn.seed += 1;
    let c = dir.join("c");
    run_dir::run(&Prepared::new(scn.clone()).unwrap(), &c, |_| {}).unwrap();
    assert!(read(&c) != ta, "another seed gave the same time series");
    let _ = std::fs::remove_dir_all(&dir);
}
