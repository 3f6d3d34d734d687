//! Validation of the stuck-strut constraint: drift, force sign, dependent sets.
//!
//! The constraint is enforced by the multiplier at the acceleration level and
//! Baumgarte-stabilised (`beta = 1/(10 h)`), so its violation is what RK4's
//! truncation leaves per step, then pulled back within ~10 steps. Required: below
//! 1e-9 m over 100 s under damping and CMG-like loads (the slow control torque plus
//! the rotor-band imbalance force and torque).

use nalgebra::Vector3;
use vip_model::constraint::ConstraintError;
use vip_model::dynamics::DynamicsError;
use vip_model::{Failure, FailureKind, Inputs, Plant, StepError, StrutModel, StrutStatus};
use vip_tests::{disturbed, octostrut, reference};

const H: f64 = 0.0005;

/// CMG-like loads on the up platform: a slow control torque of 1 N m at 0.1 Hz and
/// the imbalance of a rotor at 100 Hz (0.8 N force, 0.04 N m torque, as U Omega^2
/// gives for the reference rotors).
fn cmg_like(t: f64) -> Inputs {
    let w = 2.0 * std::f64::consts::PI * 100.0;
    let slow = 2.0 * std::f64::consts::PI * 0.1;
    let rot = Vector3::new((w * t).cos(), (w * t).sin(), 0.0);
    Inputs { torque_up_nm: Vector3::new(1.0, -0.7, 0.5) * (slow * t).sin() + rot * 0.04, force_up_n: rot * 0.8, ..Inputs::default() }
}

fn run_drift(model: StrutModel, strut: u8) -> f64 {
    let cfg = reference();
    let mut plant = Plant::new(&cfg, model, H);
    let mut s = disturbed(plant.state());
    s.up.omega_rad_s = Vector3::new(2e-3, -1e-3, 3e-3);
    plant.set_state(s);
    // Onset inside a step and while the strut moves: exercises the split step and
    // the sticking impact.
    plant.schedule(Failure::new(strut, FailureKind::Stuck, 0.30025)).unwrap();
    let i = usize::from(strut) - 1;
    let mut worst = 0.0f64;
    let mut force_seen = 0.0f64;
    for _ in 0..(100.0 / H) as usize {
        plant.step_with(H, |t, _| cmg_like(t)).unwrap();
        if let StrutStatus::Stuck { length_m } = plant.status()[i] {
            let k = plant.model().strut_kinematics(plant.state(), i).unwrap();
            worst = worst.max((k.length_m - length_m).abs());
        }
    }
    let e = plant.evaluate(&cmg_like(plant.time_s())).unwrap();
    force_seen = force_seen.max(e.struts[i].force_n.abs());
    assert!(force_seen > 0.0, "a stuck strut under load carries force");
    println!("{model:?}, strut {strut} stuck: max |l - l*| over 100 s = {worst:.3e} m");
    worst
}

#[test]
fn val_stuck_length_holds_massless() {
    for strut in [1, 4] {
        assert!(run_drift(StrutModel::Massless, strut) < 1e-9);
    }
}

#[test]
fn val_stuck_length_holds_two_piece() {
    assert!(run_drift(StrutModel::TwoPiece, 1) < 1e-9);
}

/// Pulling the up platform away from the bus puts every strut, the stuck one too, in
/// tension, and the axial forces balance the pull (quasi-static, after the damping
/// has settled the transient).
#[test]
fn val_stuck_force_is_tension_under_pull() {
    let cfg = reference();
    let mut plant = Plant::new(&cfg, StrutModel::Massless, H);
    plant.schedule(Failure::new(2, FailureKind::Stuck, 0.0)).unwrap();
    let pull = 50.0;
    let inputs = Inputs { force_up_n: Vector3::new(0.0, 0.0, pull), force_bus_n: Vector3::new(0.0, 0.0, -pull), ..Inputs::default() };
    // Ramp the pull in over 1 s so the response is quasi-static, then settle.
    for k in 0..(6.0 / H) as usize {
        let ramp = ((k as f64 * H) / 1.0).min(1.0);
        let mut u = inputs;
        u.force_up_n *= ramp;
        u.force_bus_n *= ramp;
        plant.step(H, &u).unwrap();
    }
    let e = plant.evaluate(&inputs).unwrap();
    let mut fz = 0.0;
    for i in 0..cfg.n_struts() {
        let k = plant.model().strut_kinematics(plant.state(), i).unwrap();
        assert!(e.struts[i].force_n > 0.0, "strut {} force {} N is not tension", i + 1, e.struts[i].force_n);
        fz += e.struts[i].force_n * k.dir.z;
    }
    assert!((fz - pull).abs() < 1e-3 * pull, "axial forces carry {fz} N of the {pull} N pull");
    // The bus-side wrench equals the pull too (reported from the bus's own equations).
    assert!((e.bus_force_n.z - pull).abs() < 1e-3 * pull, "bus receives {} N", e.bus_force_n.z);
}

/// Eight stuck struts over-constrain the six degrees of freedom: a clear error, no NaN.
#[test]
fn val_dependent_stuck_set_is_refused() {
    let cfg = octostrut();
    let mut plant = Plant::new(&cfg, StrutModel::Massless, H);
    for strut in 1..=8 {
        plant.schedule(Failure::new(strut, FailureKind::Stuck, 0.0)).unwrap();
    }
    let err = plant.step(H, &Inputs::default()).unwrap_err();
    assert!(
        matches!(err, StepError::Dynamics { error: DynamicsError::Constraint(ConstraintError::Dependent { n_stuck: 8, .. }), .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("over-constrain"), "{err}");
    assert!(plant.state().is_finite());
}

/// All six struts stuck from t = 0: the platform is rigid, the six constraints are
/// independent, and the pair moves as one body.
#[test]
fn val_all_six_stuck_is_rigid() {
    let cfg = reference();
    let mut plant = Plant::new(&cfg, StrutModel::Massless, H);
    let mut s = *plant.state();
    s.up.omega_rad_s = Vector3::new(0.0, 0.0, 0.01);
    s.bus.omega_rad_s = Vector3::new(0.0, 0.0, 0.01);
    s.up.velocity_m_s = Vector3::new(0.0, 0.0, 0.01).cross(&s.up.position_m);
    plant.set_state(s);
    for strut in 1..=6 {
        plant.schedule(Failure::new(strut, FailureKind::Stuck, 0.0)).unwrap();
    }
    for _ in 0..20_000 {
        plant.step_with(H, |t, _| Inputs { torque_up_nm: Vector3::new(0.1 * t.sin(), 0.0, 0.0), ..Inputs::default() }).unwrap();
    }
    let rel = plant.state().up_attitude_in_bus();
    assert!(rel.angle() < 1e-9, "relative rotation {} rad", rel.angle());
    let d = plant.state().up_position_in_bus_m() - cfg.up.position_bus_m;
    assert!(d.norm() < 1e-9, "relative displacement {} m", d.norm());
}
