//! Validation against conservation laws (free-floating satellite, no external loads).
//!
//! - Linear and angular momentum are conserved by the exact dynamics. RK4 conserves
//!   linear momentum to rounding (it preserves linear invariants); angular momentum
//!   only to its truncation error, O(h^4) globally, here far below 1e-9 relative.
//! - Energy: without damping or friction it is conserved by the exact dynamics; RK4
//!   dissipates each mode by `(w h)^6 / 72` per step. The bound below is that figure
//!   for the highest mode (the worst case, all energy in it), so a larger drift means
//!   a modelling error, not integrator dissipation. With damping and joint friction the
//!   energy must never increase.

use nalgebra::Vector3;
use vip_model::{Failure, FailureKind, Inputs, Plant, PlantState, StrutModel};
use vip_tests::{disturbed, reference, without_dissipation};

const H: f64 = 0.0005;

/// The disturbed satellite, also tumbling slowly as a whole (0.5 deg/s) and drifting,
/// so that both momenta are far from zero.
fn tumbling(r: &PlantState) -> PlantState {
    let mut s = disturbed(r);
    let w = Vector3::new(0.3, -0.5, 0.8).normalize() * 0.5f64.to_radians();
    s.bus.omega_rad_s = w;
    s.up.omega_rad_s = w;
    s.bus.velocity_m_s = Vector3::new(0.01, 0.0, 0.0) + w.cross(&s.bus.position_m);
    s.up.velocity_m_s = Vector3::new(0.01, 0.0, 0.0) + w.cross(&s.up.position_m);
    s
}

fn run_momentum(model: StrutModel) {
    let cfg = without_dissipation(reference());
    let mut plant = Plant::new(&cfg, model, H);
    plant.set_state(tumbling(plant.state()));
    let status = plant.status().to_vec();
    let (l0, h0) = plant.model().momentum(plant.state(), &status);
    let (mut dl, mut dh) = (0.0f64, 0.0f64);
    for _ in 0..20_000 {
        plant.step(H, &Inputs::default()).unwrap();
        let (l, h) = plant.model().momentum(plant.state(), &status);
        dl = dl.max((l - l0).norm() / l0.norm());
        dh = dh.max((h - h0).norm() / h0.norm());
    }
    println!("{model:?}: |L0| = {:.3e}, |H0| = {:.3e}, max rel dL = {dl:.2e}, dH = {dh:.2e}", l0.norm(), h0.norm());
    assert!(dl < 1e-9, "linear momentum drift {dl:e}");
    assert!(dh < 1e-9, "angular momentum drift {dh:e}");
}

#[test]
fn val_momentum_conserved_massless() {
    run_momentum(StrutModel::Massless);
}

#[test]
fn val_momentum_conserved_two_piece() {
    run_momentum(StrutModel::TwoPiece);
}

/// Highest undamped natural frequency of the free-floating platform, rad/s, from the
/// modal analysis.
fn omega_max(model: StrutModel) -> f64 {
    let cfg = without_dissipation(reference());
    let r = fsw_sim::analysis::modes::modes(&cfg, model, &[], fsw_sim::analysis::options::BusMode::Free).unwrap();
    r.modes.last().unwrap().frequency_hz * 2.0 * std::f64::consts::PI
}

fn energy_drift(model: StrutModel, h: f64) -> f64 {
    let cfg = without_dissipation(reference());
    let mut plant = Plant::new(&cfg, model, h);
    plant.set_state(disturbed(plant.state()));
    let status = plant.status().to_vec();
    let e0 = plant.model().energy(plant.state(), &status);
    let mut de = 0.0f64;
    let steps = (10.0 / h).round() as usize;
    for _ in 0..steps {
        plant.step(h, &Inputs::default()).unwrap();
        de = de.max((plant.model().energy(plant.state(), &status) - e0).abs() / e0);
    }
    de
}

fn run_energy(model: StrutModel) {
    let w = omega_max(model);
    let z = w * H;
    let bound = (10.0 / H) * z.powi(6) / 72.0;
    let de = energy_drift(model, H);
    println!("{model:?}: w_max = {w:.2} rad/s, RK4 dissipation bound over 10 s at h = 0.5 ms = {bound:.2e}, measured {de:.2e}");
    assert!(de < bound, "energy drift {de:e} exceeds RK4's own dissipation bound {bound:e}");
    // Halving the step must cut the drift by about 2^5 (per-step error h^6, steps 1/h):
    // the drift is the integrator's, not the model's.
    let de_half = energy_drift(model, H / 2.0);
    println!("{model:?}: at h = 0.25 ms measured {de_half:.2e} (ratio {:.1})", de / de_half);
    assert!(de_half < 1e-6, "energy drift at 0.25 ms {de_half:e}");
    assert!(de / de_half > 20.0 && de / de_half < 45.0, "drift ratio {} is not RK4's 32", de / de_half);
}

#[test]
fn val_energy_drift_is_rk4_dissipation_massless() {
    run_energy(StrutModel::Massless);
}

#[test]
fn val_energy_drift_is_rk4_dissipation_two_piece() {
    run_energy(StrutModel::TwoPiece);
}

/// With damping and joint friction (and a stuck strut) energy never increases beyond
/// the integrator's rounding.
#[test]
fn val_dissipation_never_adds_energy() {
    for model in [StrutModel::Massless, StrutModel::TwoPiece] {
        let cfg = reference();
        let mut plant = Plant::new(&cfg, model, H);
        let mut s = disturbed(plant.state());
        s.up.omega_rad_s = Vector3::new(0.01, -0.02, 0.03);
        plant.set_state(s);
        plant.schedule(Failure::new(4, FailureKind::Stuck, 0.0)).unwrap();
        plant.step(H, &Inputs::default()).unwrap();
        let status = plant.status().to_vec();
        let mut e_prev = plant.model().energy(plant.state(), &status);
        let e0 = e_prev;
        for _ in 0..4000 {
            plant.step(H, &Inputs::default()).unwrap();
            let e = plant.model().energy(plant.state(), &status);
            assert!(e <= e_prev + 1e-12 * e0, "{model:?}: energy rose from {e_prev} to {e}");
            e_prev = e;
        }
        assert!(e_prev < 0.5 * e0, "{model:?}: damping removed too little energy: {e0} -> {e_prev}");
    }
}
