//! Validation of the failure kinds (issue 11).
//!
//! 1. **The paper's fracture against the captive one** (the headline): the reference
//!    satellite, strut 1 broken from t = 0, the bus rotated 0.5 deg about (1, 1, 1) at
//!    rest, no noise, no imbalance, baseline law, 120 s (`scenarios/fractured-eq2-hold.toml`
//!    and `scenarios/fractured-captive-hold.toml`). The reference is a model written
//!    here: the five healthy struts' rows `j_i = [s_i; p_i x s_i]` (MODEL.md section 2)
//!    leave one held-bus mechanism `phi` (`J_5 phi = 0`); along it only strut 1's length
//!    changes, by `j_1 . phi`, so a captive strut's stops (at `|dl| = stroke`) end the
//!    mechanism at the relative rotation `theta_c = stroke |phi_rot| / |j_1 . phi|`.
//! 2. **The force law of each kind** at one state, against the law written here.
//! 3. **Every kind runs** with both strut models, no NaN.

use fsw_sim::input::scenario::{Scenario, load_scenario};
use fsw_sim::run::{self, Prepared, Row, summary::Summary};
use nalgebra::{DMatrix, DVector, Vector3};
use vip_model::{Failure, FailureKind, Inputs, Plant, StrutModel, StrutStatus, VipConfig};
use vip_tests::{reference, workspace_root};

fn scenario(name: &str) -> Scenario {
    load_scenario(&workspace_root().join("scenarios").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn run_rows(scn: &Scenario) -> (Summary, Vec<Row>) {
    let mut rows: Vec<Row> = Vec::new();
    let s = run::run(&Prepared::new(scn.clone()).unwrap(), Some(&mut rows), |_| {}).unwrap().summary;
    (s, rows)
}

/// Row `j_i = [s_i; p_i x s_i]` of strut index `i` at the reference pose (up frame = bus
/// frame there), written from the configuration.
fn up_row(cfg: &VipConfig, i: usize) -> DVector<f64> {
    let s = &cfg.struts[i];
    let u = (cfg.up.position_bus_m + s.p_up_m - s.q_bus_m).normalize();
    let r = s.p_up_m.cross(&u);
    DVector::from_column_slice(&[u.x, u.y, u.z, r.x, r.y, r.z])
}

/// The held-bus mechanism of the platform without strut index `broken`: the unit null
/// vector of the other struts' rows.
fn mechanism(cfg: &VipConfig, broken: usize) -> DVector<f64> {
    let rows: Vec<_> = (0..cfg.n_struts()).filter(|&i| i != broken).map(|i| up_row(cfg, i).transpose()).collect();
    let j = DMatrix::from_rows(&rows);
    let svd = (j.transpose() * &j).symmetric_eigen();
    let k = svd.eigenvalues.imin();
    svd.eigenvectors.column(k).into_owned()
}

#[test]
fn val_paper_fracture_is_not_stabilised_captive_one_holds() {
    let cfg = reference();
    let phi = mechanism(&cfg, 0);
    let dl = up_row(&cfg, 0).dot(&phi);
    let stroke = cfg.struts[0].params.stroke_limit_m;
    let theta_c_deg = (stroke * phi.rows(3, 3).norm() / dl.abs()).to_degrees();
    let free = scenario("fractured-eq2-hold.toml");
    let mut captive = free.clone();
    captive.failures[0].kind = FailureKind::FracturedCaptive;
    assert_eq!(captive.failures, scenario("fractured-captive-hold.toml").failures, "the shipped pair differs only in the kind");
    let (f, f_rows) = run_rows(&free);
    let (c, c_rows) = run_rows(&captive);
    for (name, s) in [("fractured", &f), ("fractured-captive", &c)] {
        println!(
            "{name:>18}: stable {}, final bus error {:.4} deg, largest platform rotation {:.3} deg, contacts {:?}; {}",
            s.figures.stable,
            s.figures.final_attitude_error_deg,
            s.figures.max_platform_rotation_deg,
            s.faults.end_stop_contacts,
            s.verdict
        );
    }
    println!("independent: stop of a captive strut 1 at a relative rotation of {theta_c_deg:.3} deg");

    // The paper's fracture: strut 1 never carries a force, the attitude is not stabilised
    // (the bus ends far outside the stability bound max(10 % of 0.5 deg, 0.05 deg)), and
    // nothing of strut 1 stops the mechanism: the platform turns well past the rotation
    // at which a captive strut's stop would have bitten (a factor 5, against the
    // measured factor of about 50).
    assert!(f.complete && !f.figures.stable, "{}", f.verdict);
    assert!(f.verdict.contains("NOT stabilised"), "{}", f.verdict);
    assert!(f.figures.final_attitude_error_deg > 0.5, "final bus error {} deg", f.figures.final_attitude_error_deg);
    assert!(f.figures.max_platform_rotation_deg > 5.0 * theta_c_deg, "{} deg", f.figures.max_platform_rotation_deg);
    // (From the first step on: the row at t = 0 is evaluated before the plant's first
    // step applies the onset.)
    assert!(f_rows.iter().skip(1).all(|r| r.strut_force_n[0] == 0.0), "a fractured strut carries nothing");
    // Early on, while the motion is small, the platform moves along the mechanism: its
    // relative rotation is parallel to phi's rotation part (to 5 %: the healthy struts'
    // elastic deflection under the control torque is a few microradians against the
    // mechanism's milliradians).
    let phi_rot = Vector3::new(phi[3], phi[4], phi[5]).normalize();
    let early = f_rows.iter().find(|r| Vector3::from(r.up_rotation_rad).norm() > 2e-3).expect("the platform moves");
    let dir = Vector3::from(early.up_rotation_rad).normalize();
    assert!(dir.dot(&phi_rot).abs() > 0.95, "at {} s the rotation {dir:?} is not along the mechanism {phi_rot:?}", early.time_s);

    // The captive fracture holds as before issue 11: stable, settled within 0.01 deg,
    // and the platform stops where strut 1's stops are: its largest relative rotation is
    // theta_c to within 15 % (the mechanism's geometry at 2 deg departs from the linear
    // phi by a few per cent; the stop's penetration F / k_stop is micrometres against
    // the 10 mm stroke; the healthy struts' elastic deflection adds microradians).
    assert!(c.complete && c.figures.stable && c.figures.settling_time_s.is_some(), "{}", c.verdict);
    assert!(c.figures.final_attitude_error_deg < 0.01);
    assert!(c.faults.end_stop_contacts.count > 0);
    let rel = (c.figures.max_platform_rotation_deg - theta_c_deg).abs() / theta_c_deg;
    assert!(rel < 0.15, "captive: largest rotation {} deg vs stop at {theta_c_deg} deg", c.figures.max_platform_rotation_deg);
    let max_len = c_rows.iter().map(|r| (r.strut_length_m[0] - cfg.natural_length_m(&cfg.struts[0])).abs()).fold(0.0, f64::max);
    assert!(max_len < stroke + 1e-3, "captive strut 1 travelled {max_len} m, through its stop");
}

/// The axial force of strut 1 under each kind at one disturbed state, from the law
/// written here: `f = r_k k x + r_c c l' - a sat(u) + f_stop` with `r_k`, `r_c` the
/// remaining shares (`1 - fraction` at the end of a ramp, `1 - fraction t / ramp`
/// inside it), `a = 0` for a lost actuator, nothing for a fracture, only the stop for a
/// captive fracture. Exact to rounding (1e-9 relative).
#[test]
fn val_force_law_of_each_kind() {
    let cfg = reference();
    let p = cfg.struts[0].params;
    let h = 5e-4;
    for model in [StrutModel::Massless, StrutModel::TwoPiece] {
        for kind in FailureKind::ALL.into_iter().filter(|k| *k != FailureKind::Stuck) {
            for (ramp_s, t_eval) in [(None, 0.0), (Some(0.02), 0.01)] {
                if ramp_s.is_some() && !kind.takes_fraction() {
                    continue;
                }
                let mut plant = Plant::new(&cfg, model, h);
                let f = if kind.takes_fraction() { Failure::degraded(1, kind, 0.0, 0.6, ramp_s) } else { Failure::new(1, kind, 0.0) };
                plant.schedule(f).unwrap();
                let mut inputs = Inputs::default();
                inputs.strut_actuator_n[0] = 7.0;
                // Step to the evaluation time at rest (the strut barely moves), then
                // impose a state: strut 1 stretched 12 mm (beyond its 10 mm stroke) and
                // extending.
                let n = (t_eval / h).round() as usize;
                for _ in 0..n.max(1) {
                    plant.step(h, &Inputs::default()).unwrap();
                }
                let mut s = plant.model().reference_state();
                let dir = plant.model().strut_kinematics(&s, 0).unwrap().dir;
                s.up.position_m += dir * 0.012;
                s.up.velocity_m_s = dir * 0.003;
                s.up.attitude = plant.state().up.attitude;
                plant.set_state(s);
                let e = plant.evaluate(&inputs).unwrap();
                let k = plant.model().strut_kinematics(&s, 0).unwrap();
                let x = k.length_m - plant.model().struts[0].natural_length_m;
                let stop = if x > p.stroke_limit_m {
                    p.end_stop_stiffness_n_m * (x - p.stroke_limit_m) + p.end_stop_damping_n_s_m * k.length_rate_m_s
                } else {
                    0.0
                };
                let lost = match ramp_s {
                    Some(r) => 0.6 * (plant.time_s() / r).min(1.0),
                    None => 0.6,
                };
                let want = match kind {
                    FailureKind::Fractured => 0.0,
                    FailureKind::FracturedCaptive => stop,
                    FailureKind::ActuatorLost => p.stiffness_n_m * x + p.damping_n_s_m * k.length_rate_m_s + stop,
                    FailureKind::StiffnessLoss => (1.0 - lost) * p.stiffness_n_m * x + p.damping_n_s_m * k.length_rate_m_s - 7.0 + stop,
                    FailureKind::DampingLoss => p.stiffness_n_m * x + (1.0 - lost) * p.damping_n_s_m * k.length_rate_m_s - 7.0 + stop,
                    FailureKind::Stuck => unreachable!(),
                };
                let got = e.struts[0].force_n;
                assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0), "{model:?} {kind} ramp {ramp_s:?}: {got} N, want {want} N");
                let status = plant.status()[0];
                assert_eq!(status.kind(), Some(kind));
                if let StrutStatus::StiffnessLoss { remaining } | StrutStatus::DampingLoss { remaining } = status {
                    assert!((remaining - (1.0 - lost)).abs() < 1e-12, "{kind}: remaining {remaining}");
                }
            }
        }
    }
}

/// Every kind with both strut models in the closed loop (the nominal scenario, noise and
/// imbalance on, 8 s, the failure at 2 s, a degradation of 0.7 ramped over 3 s): the
/// run completes and every figure is finite.
#[test]
fn val_every_kind_runs_with_both_strut_models() {
    let base = scenario("nominal.toml");
    for model in [StrutModel::Massless, StrutModel::TwoPiece] {
        for kind in FailureKind::ALL {
            let mut scn = base.clone();
            scn.duration_s = 8.0;
            scn.strut_model = model;
            let f = if kind.takes_fraction() { Failure::degraded(2, kind, 2.0, 0.7, Some(3.0)) } else { Failure::new(2, kind, 2.0) };
            scn.failures = vec![f];
            let s = run::run(&Prepared::new(scn).unwrap(), None, |_| {}).unwrap().summary;
            let g = &s.figures;
            let figures = [
                g.pointing_error_rms_deg,
                g.pointing_error_max_deg,
                g.rate_jitter_rms_rad_s,
                g.rotor_band_torque_rms_nm,
                g.max_bus_disturbance_torque_nm,
                g.final_attitude_error_deg,
                g.max_platform_rotation_deg,
            ];
            println!("{model:?} {kind}: {}", s.verdict);
            assert!(s.complete, "{model:?} {kind}: {:?}", s.error);
            assert!(figures.iter().all(|x| x.is_finite()), "{model:?} {kind}: {figures:?}");
            assert_eq!(s.failures[0].kind, kind.name());
            assert_eq!(s.failures[0].fraction, f.fraction);
        }
    }
}
