//! The two-piece struts' inertia, parts with their own inertia about their centres
//! (`strut::two_piece_inertia`, the mass matrix), against closed forms of the kinetic
//! energy `1/2 v^T M v`:
//!
//! - the whole platform turning rigidly at `w` about the origin (bus and up platform
//!   together): each part moves as a rigid body, `1/2 m |w x c|^2 + 1/2 w . I_k w` with
//!   `I_k = J_t (I - s s^T) + J_a s s^T` (this exercises the axial inertia: the spin
//!   `s . w` is the bus's);
//! - the up platform translating at `u`, the bus still: strut `i` pivots about its
//!   universal joint at `|P u| / l` and its upper part slides at `s . u`, so
//!   `T_i = 1/2 m2 (s . u)^2 + 1/2 (|P u| / l)^2 (m1 e1^2 + J_t1 + m2 (l - e2)^2 + J_t2)`;
//! - the default part inertia is a slender rod of length `2 e`: `m (2 e)^2 / 12`.
//!
//! Tolerance 1e-12 relative: the assembled matrix and the closed forms differ only by
//! rounding of sums of a few dozen terms.

use nalgebra::{Matrix3, Vector3};
use vip_model::{Plant, StrutModel, VipConfig};
use vip_tests::reference;

fn config() -> VipConfig {
    let mut cfg = reference();
    for s in cfg.struts.iter_mut() {
        s.params.lower_inertia_kg_m2 = [4e-3, 3e-4];
        s.params.upper_inertia_kg_m2 = [2e-3, 1e-4];
    }
    cfg.validate().expect("valid");
    cfg
}

/// `1/2 v^T M v` of the plant's mass matrix, minus the bodies' kinetic energy.
fn strut_energy(cfg: &VipConfig, state: &vip_model::PlantState) -> f64 {
    let plant = Plant::new(cfg, StrutModel::TwoPiece, 5e-4);
    let m = plant.model().mass_matrix(state, plant.status());
    let v = state.velocity();
    let total = 0.5 * v.dot(&(m * v));
    let bodies = 0.5 * cfg.up.body.mass_kg * state.up.velocity_m_s.norm_squared()
        + 0.5 * state.up.omega_rad_s.dot(&(cfg.up.body.inertia_kg_m2 * state.up.omega_rad_s))
        + 0.5 * cfg.bus.mass_kg * state.bus.velocity_m_s.norm_squared()
        + 0.5 * state.bus.omega_rad_s.dot(&(cfg.bus.inertia_kg_m2 * state.bus.omega_rad_s));
    total - bodies
}

#[test]
fn val_part_inertia_rigid_rotation() {
    let cfg = config();
    let plant = Plant::new(&cfg, StrutModel::TwoPiece, 5e-4);
    let mut state = *plant.state();
    let w = Vector3::new(0.02, -0.05, 0.03);
    state.up.omega_rad_s = w;
    state.bus.omega_rad_s = w;
    state.up.velocity_m_s = w.cross(&state.up.position_m);
    state.bus.velocity_m_s = w.cross(&state.bus.position_m);
    let mut want = 0.0;
    for s in &cfg.struts {
        let (a, b) = (state.bus.position_m + s.q_bus_m, state.up.position_m + s.p_up_m);
        let dir = (b - a).normalize();
        let p = &s.params;
        for (m, c, [jt, ja]) in [
            (p.lower_mass_kg, a + dir * p.lower_length_m, p.lower_inertia_kg_m2),
            (p.upper_mass_kg, b - dir * p.upper_length_m, p.upper_inertia_kg_m2),
        ] {
            let inertia = (Matrix3::identity() - dir * dir.transpose()) * jt + dir * dir.transpose() * ja;
            want += 0.5 * m * w.cross(&c).norm_squared() + 0.5 * w.dot(&(inertia * w));
        }
    }
    let got = strut_energy(&cfg, &state);
    let from_energy = plant.model().energy(&state, plant.status())
        - (0.5 * cfg.up.body.mass_kg * state.up.velocity_m_s.norm_squared()
            + 0.5 * w.dot(&(cfg.up.body.inertia_kg_m2 * w))
            + 0.5 * cfg.bus.mass_kg * state.bus.velocity_m_s.norm_squared()
            + 0.5 * w.dot(&(cfg.bus.inertia_kg_m2 * w)));
    println!("rigid rotation: struts' kinetic energy {got:.12e} J (mass matrix), {from_energy:.12e} J (energy), closed form {want:.12e} J");
    assert!((got - want).abs() < 1e-12 * want);
    assert!((from_energy - want).abs() < 1e-12 * want);
}

#[test]
fn val_part_inertia_pivoting_struts() {
    let cfg = config();
    let plant = Plant::new(&cfg, StrutModel::TwoPiece, 5e-4);
    let mut state = *plant.state();
    let u = Vector3::new(0.03, -0.01, 0.02);
    state.up.velocity_m_s = u;
    let mut want = 0.0;
    for s in &cfg.struts {
        let l_vec = state.up.position_m + s.p_up_m - (state.bus.position_m + s.q_bus_m);
        let l = l_vec.norm();
        let dir = l_vec / l;
        let p = &s.params;
        let rate = (u - dir * dir.dot(&u)).norm() / l;
        let (e1, e2) = (p.lower_length_m, p.upper_length_m);
        let pivot = p.lower_mass_kg * e1 * e1 + p.lower_inertia_kg_m2[0] + p.upper_mass_kg * (l - e2).powi(2) + p.upper_inertia_kg_m2[0];
        want += 0.5 * p.upper_mass_kg * dir.dot(&u).powi(2) + 0.5 * rate * rate * pivot;
    }
    let got = strut_energy(&cfg, &state);
    println!("up platform translating: struts' kinetic energy {got:.12e} J, closed form {want:.12e} J");
    assert!((got - want).abs() < 1e-12 * want);
}

#[test]
fn val_part_inertia_defaults_to_slender_rods() {
    for s in &reference().struts {
        let p = &s.params;
        let rod = |m: f64, e: f64| m * (2.0 * e) * (2.0 * e) / 12.0;
        assert!((p.upper_inertia_kg_m2[0] - rod(p.upper_mass_kg, p.upper_length_m)).abs() < 1e-15);
        assert!((p.lower_inertia_kg_m2[0] - rod(p.lower_mass_kg, p.lower_length_m)).abs() < 1e-15);
        assert_eq!((p.upper_inertia_kg_m2[1], p.lower_inertia_kg_m2[1]), (0.0, 0.0));
    }
}
