//! Joint angular limits and the up-platform-to-bus clearance (`vip_model::contact`).
//!
//! - their generalised forces match a model written here from the virtual work of the
//!   contacts' potential and dissipation (`Q = -(k pen + c pen') grad pen`, the
//!   gradient by finite differences), for both strut models;
//! - with the keys absent, or present but not engaged, the evaluation is bit for bit
//!   the one without them (eq. (2) for a fractured strut: nothing added);
//! - a fractured platform pushed along its mechanism comes to rest against them, the
//!   contacts counted;
//! - the energy with the contacts' potential is conserved without damping and never
//!   rises with it.
//!
//! Fractured strut 1 keeps end stops in this version of the model (`fractured` without
//! stops is `fractured` from issue 11 on, the kind with stops `fractured-captive`): every
//! configuration here gives strut 1 a stroke limit of 0.27 m (its natural length is
//! 0.282 m, and a stroke must be shorter than the strut), far beyond anything the joint
//! limits and the clearance let it reach, so its end stops never engage (checked) and
//! the tests hold before and after that change.

use fsw_sim::input::config::parse_config;
use fsw_sim::run::contacts::ContactTracker;
use nalgebra::{SMatrix, SVector, UnitQuaternion, Vector3};
use vip_model::config::VipConfig;
use vip_model::dynamics::{Evaluation, Inputs};
use vip_model::{Failure, FailureKind, Plant, PlantModel, PlantState, StrutModel, StrutStatus};

const LIMITS: &str = include_str!("../config/vip-reference-limits.toml");
const REFERENCE: &str = include_str!("../config/vip-reference.toml");
const H: f64 = 5e-4;

/// `text` with strut 1's stroke limit at 0.27 m and each `(from, to)` replaced once.
fn config(text: &str, edits: &[(&str, &str)]) -> VipConfig {
    let mut t = text.replacen("[[struts]]\nid = 1\n", "[[struts]]\nid = 1\nstroke_limit = 0.27\n", 1);
    for (from, to) in edits {
        assert_eq!(t.matches(from).count(), 1, "{from}");
        t = t.replacen(from, to, 1);
    }
    parse_config(&t, "test.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn model(cfg: &VipConfig, sm: StrutModel) -> PlantModel {
    PlantModel::new(cfg, sm, vip_model::constraint::Baumgarte::for_step(H))
}

/// `state` moved by `eps` along generalised coordinate `k` (rotations in the body frame,
/// as the rates of `v`).
fn moved(state: &PlantState, k: usize, eps: f64) -> PlantState {
    let mut s = *state;
    let mut d = Vector3::zeros();
    d[k % 3] = eps;
    let turn = |q: &mut nalgebra::Quaternion<f64>| {
        *q = (UnitQuaternion::from_quaternion(*q) * UnitQuaternion::from_scaled_axis(d)).into_inner();
    };
    match k / 3 {
        0 => s.up.position_m += d,
        1 => turn(&mut s.up.attitude),
        2 => s.bus.position_m += d,
        _ => turn(&mut s.bus.attitude),
    }
    s
}

/// The contacts as this test writes them from `docs/model.md`: every penetration
/// `(value, stiffness, damping)`, evaluated from the positions only.
fn penetrations(cfg: &VipConfig, state: &PlantState, status: &[StrutStatus]) -> Vec<(f64, f64, f64)> {
    let (ru, rd) = (state.up.rotation(), state.bus.rotation());
    let mut out = Vec::new();
    for (i, s) in cfg.struts.iter().enumerate() {
        if status[i] == StrutStatus::Fractured {
            continue;
        }
        let j = &s.params.joint_limits;
        let n0 = (cfg.up.position_bus_m + s.p_up_m - s.q_bus_m).normalize();
        let l = state.up.position_m + ru * s.p_up_m - state.bus.position_m - rd * s.q_bus_m;
        let dir = l.normalize();
        for (lim, r) in [(j.universal_rad, rd), (j.spherical_rad, ru)] {
            if let Some(c) = lim {
                let theta = dir.dot(&(r * n0)).clamp(-1.0, 1.0).acos();
                out.push((theta - c, j.stiffness_nm_rad, j.damping_nms_rad));
            }
        }
    }
    if let Some(c) = cfg.up.clearance {
        let z = cfg.struts.iter().map(|s| s.p_up_m.z).sum::<f64>() / cfg.struts.len() as f64;
        let plane = cfg.up.position_bus_m.z + z - c.gap_m;
        for k in 0..c.points {
            let phi = std::f64::consts::TAU * k as f64 / c.points as f64;
            let x = state.up.position_m + ru * Vector3::new(c.radius_m * phi.cos(), c.radius_m * phi.sin(), z);
            out.push((plane - (rd * Vector3::z()).dot(&(x - state.bus.position_m)), c.stiffness_n_m, c.damping_n_s_m));
        }
    }
    out
}

/// `Q = -sum (k p + c p') grad p` over the penetrations `p > 0` (the contact force
/// clamped at zero), `grad p` by central differences, `p' = grad p . v`.
fn virtual_work_forces(cfg: &VipConfig, state: &PlantState, status: &[StrutStatus]) -> SVector<f64, 12> {
    let eps = 1e-6;
    let p0 = penetrations(cfg, state, status);
    let mut grad = vec![SVector::<f64, 12>::zeros(); p0.len()];
    for k in 0..12 {
        let (a, b) = (penetrations(cfg, &moved(state, k, eps), status), penetrations(cfg, &moved(state, k, -eps), status));
        for (g, (pa, pb)) in grad.iter_mut().zip(a.iter().zip(&b)) {
            g[k] = (pa.0 - pb.0) / (2.0 * eps);
        }
    }
    let v = state.velocity();
    let mut q = SVector::<f64, 12>::zeros();
    for ((p, k, c), g) in p0.iter().zip(&grad) {
        if *p > 0.0 {
            q -= g * (k * p + c * g.dot(&v)).max(0.0);
        }
    }
    q
}

/// A state with the platform pushed down, sideways and tilted, moving.
fn pressed(m: &PlantModel) -> PlantState {
    let mut s = m.reference_state();
    s.up.position_m += Vector3::new(4e-3, -2e-3, -3e-3);
    s.up.attitude = UnitQuaternion::from_scaled_axis(Vector3::new(0.03, -0.01, 0.02)).into_inner();
    s.bus.attitude = UnitQuaternion::from_scaled_axis(Vector3::new(0.01, 0.02, -0.01)).into_inner();
    s.up.velocity_m_s = Vector3::new(0.01, -0.02, 0.005);
    s.up.omega_rad_s = Vector3::new(0.1, -0.05, 0.2);
    s.bus.velocity_m_s = Vector3::new(-0.001, 0.002, 0.001);
    s.bus.omega_rad_s = Vector3::new(0.01, 0.02, -0.03);
    s
}

#[test]
fn val_contact_forces_are_the_virtual_work_of_the_contacts() {
    // Tight limits so that both kinds engage in the pressed state.
    let edits = [
        ("universal_joint_limit = 0.2618 ", "universal_joint_limit = 0.02 "),
        ("spherical_joint_limit = 0.3491 ", "spherical_joint_limit = 0.03 "),
        ("clearance = 0.005 ", "clearance = 0.001 "),
    ];
    let with = config(LIMITS, &edits);
    let without = config(REFERENCE, &[]);
    let mut status = [StrutStatus::Healthy; 6];
    status[2] = StrutStatus::Fractured;
    for sm in [StrutModel::Massless, StrutModel::TwoPiece] {
        let (mw, mo) = (model(&with, sm), model(&without, sm));
        let state = pressed(&mw);
        let (Ok(qw), Ok(qo)) =
            (mw.generalised_forces(&state, &status, &Inputs::default()), mo.generalised_forces(&state, &status, &Inputs::default()))
        else {
            panic!("forces")
        };
        let reference = virtual_work_forces(&with, &state, &status);
        let Ok(e) = mw.evaluate(&state, &status, &Inputs::default()) else { panic!("evaluate") };
        let c = &e.contacts;
        println!(
            "{sm:?}: {} joints, {} clearance points in contact; |Q_contact| = {:.3e}",
            c.joints_in_contact,
            c.clearance_points_in_contact,
            reference.abs().max()
        );
        assert!(c.joints_in_contact >= 2 && c.clearance_points_in_contact >= 1, "{c:?}");
        assert!(c.universal_torque_nm[2] == 0.0 && c.spherical_torque_nm[2] == 0.0, "a fractured strut transmits no joint limit");
        // Central differences with eps = 1e-6 on penetrations of O(1e-2): truncation
        // eps^2 p''' ~ 1e-12, rounding 1e-16 / eps ~ 1e-10 of the gradient; the strut
        // loads cancel in the difference up to 1e-16 of theirs. 1e-7 of the largest
        // contact load leaves a wide margin over both.
        let err = (qw - qo - reference).abs().max() / reference.abs().max();
        assert!(err < 1e-7, "{sm:?}: relative difference {err:e}\n{}\n{}", (qw - qo).transpose(), reference.transpose());
    }
}

/// Every number of an evaluation, with the sign of zero (Debug prints `-0.0`).
fn bits(e: &Evaluation) -> String {
    format!("{:?} {:?} {:?} {:?} {:?}", e.rate, e.accel, e.struts, e.bus_force_n, e.bus_torque_nm)
}

#[test]
fn val_contacts_not_engaged_change_nothing() {
    // Limits far away: 80 deg cones and 5 cm of clearance, not reached in the states here.
    let far = [
        ("universal_joint_limit = 0.2618 ", "universal_joint_limit = 1.4 "),
        ("spherical_joint_limit = 0.3491 ", "spherical_joint_limit = 1.4 "),
        ("clearance = 0.005 ", "clearance = 0.05 "),
    ];
    let (with, without) = (config(LIMITS, &far), config(REFERENCE, &[]));
    let mut fractured = [StrutStatus::Healthy; 6];
    fractured[0] = StrutStatus::Fractured;
    let mut stuck = [StrutStatus::Healthy; 6];
    stuck[3] = StrutStatus::Stuck { length_m: without.natural_length_m(&without.struts[3]) };
    for sm in [StrutModel::Massless, StrutModel::TwoPiece] {
        let (mw, mo) = (model(&with, sm), model(&without, sm));
        assert!(mw.contacts().is_active() && !mo.contacts().is_active());
        let state = vip_tests::disturbed(&mw.reference_state());
        let mut moving = pressed(&mw);
        moving.up.position_m.z += 3e-3;
        for s in [state, moving] {
            for status in [[StrutStatus::Healthy; 6], fractured, stuck] {
                let inputs = Inputs { torque_up_nm: Vector3::new(0.1, -0.2, 0.3), ..Inputs::default() };
                let (Ok(a), Ok(b)) = (mw.evaluate(&s, &status, &inputs), mo.evaluate(&s, &status, &inputs)) else { panic!("evaluate") };
                assert_eq!(bits(&a), bits(&b), "{sm:?} {status:?}");
                assert_eq!(a.contacts, Default::default());
                assert_eq!(mw.energy(&s, &status).to_bits(), mo.energy(&s, &status).to_bits());
                if status[0] == StrutStatus::Fractured {
                    // Eq. (2): the broken strut carries nothing (its stops at 0.27 m are not reached).
                    assert_eq!(a.struts[0].force_n, 0.0);
                }
            }
        }
    }
}

/// The mechanism of the platform with strut 1 fractured: the unit twist `[t'; omega_p]`
/// (bus fixed) that leaves struts 2..6 at their lengths, from the reference geometry.
fn mechanism_twist(cfg: &VipConfig) -> SVector<f64, 6> {
    let mut j = SMatrix::<f64, 6, 6>::zeros();
    for (i, s) in cfg.struts.iter().enumerate().skip(1) {
        let u = (cfg.up.position_bus_m + s.p_up_m - s.q_bus_m).normalize();
        let m = s.p_up_m.cross(&u);
        j.fixed_view_mut::<1, 6>(i, 0).copy_from(&SMatrix::<f64, 1, 6>::from_row_slice(&[u.x, u.y, u.z, m.x, m.y, m.z]));
    }
    let svd = (j.transpose() * j).symmetric_eigen();
    let k = svd.eigenvalues.imin();
    svd.eigenvectors.column(k).into_owned()
}

/// Relative speed of the up platform with respect to the bus: `|v_rel| + r |w_rel|` (e),
/// `r` = 0.2 m, the joint radius.
fn relative_speed(s: &PlantState) -> f64 {
    let (ru, rd) = (s.up.rotation(), s.bus.rotation());
    let w = ru * s.up.omega_rad_s - rd * s.bus.omega_rad_s;
    let rel = s.up.velocity_m_s - s.bus.velocity_m_s - (rd * s.bus.omega_rad_s).cross(&(s.up.position_m - s.bus.position_m));
    rel.norm() + 0.2 * w.norm()
}

#[test]
fn val_fractured_platform_comes_to_rest_against_the_limits() {
    // The shipped limits: the clearance catches the platform first (1.4 deg).
    let f = comes_to_rest(&config(LIMITS, &[]));
    assert!(f.clearance.is_some_and(|c| c.count >= 1 && c.total_time_s > 20.0), "{f:?}");
    // Without the clearance, the joint limits do (at about 10 deg).
    let f = comes_to_rest(&config(LIMITS, &[("clearance = 0.005 ", "")]));
    assert!(f.clearance.is_none() && f.joint_limits.is_some_and(|c| c.count >= 1 && c.total_time_s > 20.0), "{f:?}");
}

/// Strut 1 fractured from t = 0, a torque pair along the mechanism's rotation for 30 s:
/// checks the relative motion has died out and some contact holds the platform at the
/// end; returns the contact figures.
fn comes_to_rest(cfg: &VipConfig) -> fsw_sim::run::contacts::ContactFigures {
    let mut plant = Plant::new(cfg, StrutModel::Massless, H);
    assert!(plant.schedule(Failure::new(1, FailureKind::Fractured, 0.0)).is_ok());
    // 0.5 N m about the mechanism's rotation on the up platform and its opposite on the
    // bus (no external load: the system's momentum stays zero), like a CMG torque the
    // fractured platform cannot pass on. The sign drives the rim toward the bus plane
    // with the point that touches first on the side that blocks the mechanism (with the
    // other sign one frictionless point lets the platform roll slowly about it).
    let twist = mechanism_twist(cfg);
    let torque_e = -Vector3::new(twist[3], twist[4], twist[5]).normalize() * 0.5;
    let mut tracker = ContactTracker::new(plant.model().contacts(), 1e-3);
    let (mut peak_speed, mut final_speed) = (0.0f64, 0.0f64);
    let n = 60_000; // 30 s
    for i in 0..n {
        if i % 2 == 0 {
            let Ok(e) = plant.evaluate(&Inputs::default()) else { panic!("evaluate") };
            assert_eq!(e.struts[0].end_stop_force_n, 0.0, "strut 1's end stops must not engage");
            tracker.plant(&e);
        }
        let step = plant.step_with(H, |_, x| Inputs {
            torque_up_nm: x.up.rotation().transpose() * torque_e,
            torque_bus_nm: -(x.bus.rotation().transpose() * torque_e),
            ..Inputs::default()
        });
        assert!(step.is_ok(), "{step:?}");
        let v = relative_speed(plant.state());
        peak_speed = peak_speed.max(v);
        if i >= n - 2000 {
            final_speed = final_speed.max(v);
        }
    }
    let rot = plant.state().up_attitude_in_bus().scaled_axis();
    let Ok(e) = plant.evaluate(&Inputs::default()) else { panic!("evaluate") };
    let figures = tracker.finish().unwrap_or_default();
    println!(
        "relative rotation {:.2} deg, relative speed peak {peak_speed:.3e}, last second max {final_speed:.3e}; contacts now: {} joints, {} points; {figures:?}",
        rot.norm().to_degrees(),
        e.contacts.joints_in_contact,
        e.contacts.clearance_points_in_contact
    );
    // At rest: over the last second the relative speed stays below 1e-5 of its peak (the
    // contacts' damping ratio, about the end stops' 0.04, damps the contact modes in
    // tens of ms; what remains is the slow settling against them).
    assert!(final_speed < 1e-5 * peak_speed, "{final_speed:e} vs peak {peak_speed:e}");
    // Against the limits, held there: some contact carries the torque at the end.
    assert!(e.contacts.joints_in_contact + e.contacts.clearance_points_in_contact > 0, "{:?}", e.contacts);
    figures
}

/// Runs `cfg` with strut 1 fractured from an initial drift along the mechanism, no
/// inputs, and returns the energies at every step (the first one initial) and the
/// contacts seen.
fn drift_energies(cfg: &VipConfig, sm: StrutModel, h: f64, seconds: f64) -> (Vec<f64>, Option<fsw_sim::run::contacts::ContactFigures>) {
    let mut plant = Plant::new(cfg, sm, h);
    assert!(plant.schedule(Failure::new(1, FailureKind::Fractured, 0.0)).is_ok());
    let twist = mechanism_twist(cfg) * 0.3; // m/s at the centre, rad/s: a fast drift
    let mut s = *plant.state();
    s.up.velocity_m_s = Vector3::new(twist[0], twist[1], twist[2]);
    s.up.omega_rad_s = Vector3::new(twist[3], twist[4], twist[5]);
    plant.set_state(s);
    let mut tracker = ContactTracker::new(plant.model().contacts(), h);
    let status = [
        StrutStatus::Fractured,
        StrutStatus::Healthy,
        StrutStatus::Healthy,
        StrutStatus::Healthy,
        StrutStatus::Healthy,
        StrutStatus::Healthy,
    ];
    let mut energies = vec![plant.model().energy(plant.state(), &status)];
    for _ in 0..(seconds / h).round() as usize {
        assert!(plant.step(h, &Inputs::default()).is_ok());
        let Ok(e) = plant.evaluate(&Inputs::default()) else { panic!("evaluate") };
        assert_eq!(e.struts[0].end_stop_force_n, 0.0, "strut 1's end stops must not engage");
        tracker.plant(&e);
        energies.push(plant.model().energy(plant.state(), &status));
    }
    (energies, tracker.finish())
}

#[test]
fn val_contact_energy_bounded() {
    // The shipped limits (the drift ends on the clearance), and without the clearance (on
    // the joint limits).
    for (what, edits) in [("clearance", vec![]), ("joint limits", vec![("clearance = 0.005 ", "")])] {
        for sm in [StrutModel::Massless, StrutModel::TwoPiece] {
            // Damping on: the energy never rises above the initial one (no inputs do work).
            let cfg = config(LIMITS, &edits);
            let (e, figures) = drift_energies(&cfg, sm, H, 2.0);
            let e0 = e[0];
            let max = e.iter().copied().fold(0.0, f64::max);
            let last = e.last().copied().unwrap_or(f64::NAN);
            println!("{what}, {sm:?}, damped: E0 = {e0:.6e} J, max {max:.6e} J, final {last:.3e} J; {figures:?}");
            let count = |f: Option<fsw_sim::run::contacts::ContactFigures>| {
                f.map_or(0, |f| f.joint_limits.map_or(0, |c| c.count) + f.clearance.map_or(0, |c| c.count))
            };
            assert!(count(figures) >= 1, "the drift must reach the contacts: {figures:?}");
            assert!(max <= e0 * (1.0 + TOLERANCE), "energy rose: {max:e} > {e0:e}");
            assert!(last < e0, "the contacts and struts dissipate: {last:e}");

            // No damping anywhere (struts, joints, end stops, contacts): conserved.
            let mut cfg = vip_tests::without_dissipation(cfg);
            for s in cfg.struts.iter_mut() {
                s.params.joint_limits.damping_nms_rad = 0.0;
            }
            if let Some(c) = cfg.up.clearance.as_mut() {
                c.damping_n_s_m = 0.0;
            }
            let drift = |h: f64| {
                let (e, figures) = drift_energies(&cfg, sm, h, 2.0);
                let d = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max) / e[0];
                println!("{what}, {sm:?}, undamped, h = {h:e} s: relative energy drift {d:.3e}; {figures:?}");
                assert!(count(figures) >= 1, "the drift must reach the contacts: {figures:?}");
                d
            };
            let d1 = drift(H);
            assert!(d1 < TOLERANCE, "{d1:e}");
            if sm == StrutModel::Massless {
                // The drift is the integrator's, not a force doing work: it vanishes with
                // the step, by more than 8 over three halvings (where the contact's onset
                // falls in a step is chance, so one halving may gain little).
                let d8 = drift(H / 8.0);
                assert!(d8 < d1 / 8.0, "h/8: {d8:e} vs h: {d1:e}");
            }
        }
    }
}

/// Energy tolerance at the step `H`, relative. Where a contact begins or ends the force
/// has a kink, and RK4 errs by about `(w h)^3 / 12` of the energy in the contact on the
/// step that straddles it: 1e-2 at `w h = 0.5`, the step limit's `w = 1000 rad/s` (the
/// end stops', which the contacts' derived defaults match). Inside a contact RK4 loses
/// `(w h)^6 / 72` per step, less. A 2 s drift has one to a few tens of impacts, mostly
/// on one or two points far below the limit frequency; the measured drift (1e-3 to 3e-3)
/// is printed, and that it vanishes with the step is checked.
const TOLERANCE: f64 = 1e-2;

#[test]
fn val_limits_variant_runs_within_the_step_limit() {
    let cfg = vip_tests::load("vip-reference-limits.toml");
    let limits = fsw_sim::analysis::step_limits::StepLimits::of(&cfg, StrutModel::Massless).unwrap_or_else(|e| panic!("{e}"));
    let steps = limits.steps();
    let (end_stop, contacts) = (steps[1].1, steps[4].1);
    // With the derived defaults the contacts are exactly as fast as the end stops.
    assert!((contacts / end_stop - 1.0).abs() < 1e-9, "{contacts} vs {end_stop}");
    let none =
        fsw_sim::analysis::step_limits::StepLimits::of(&vip_tests::reference(), StrutModel::Massless).unwrap_or_else(|e| panic!("{e}"));
    assert!(none.steps()[4].1.is_infinite());
}
