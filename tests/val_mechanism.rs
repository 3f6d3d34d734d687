//! The mechanism of a fractured strut, as the linear model predicts it, checked on the
//! nonlinear plant: the conserved combination of bus attitude and mechanism position,
//! and the torque direction that leaves the mechanism alone.

use fsw_sim::analysis::mechanism::{Mechanism, mechanism};
use nalgebra::Vector3;
use vip_model::{Failure, FailureKind, Inputs, Plant, StrutModel, VipConfig};
use vip_tests::{octostrut, reference, without_dissipation};

const H: f64 = 5e-4;

/// Runs the nonlinear plant (strut `strut` fractured from t = 0, bus free, from rest)
/// under a torque `dir * A sin(pi t / T)` for `T` = 2 s; returns the bus rotation vector
/// (rad) and the fractured strut's length change (m) at the end.
fn push(cfg: &VipConfig, strut: u8, dir: Vector3<f64>) -> (Vector3<f64>, f64) {
    let mut plant = Plant::new(cfg, StrutModel::Massless, H);
    plant.schedule(Failure::new(strut, FailureKind::Fractured, 0.0)).unwrap();
    let (amp, dur) = (0.002, 2.0);
    let l0 = plant.evaluate(&Inputs::default()).unwrap().struts[usize::from(strut - 1)].length_m;
    let n = (dur / H) as usize;
    for _ in 0..n {
        plant
            .step_with(H, |t, _| Inputs { torque_up_nm: dir * (amp * (std::f64::consts::PI * t / dur).sin().powi(2)), ..Inputs::default() })
            .unwrap();
    }
    let e = plant.evaluate(&Inputs::default()).unwrap();
    let rot = plant.state().bus.unit_attitude().scaled_axis();
    (rot, e.struts[usize::from(strut - 1)].length_m - l0)
}

fn v(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

fn check(cfg: &VipConfig, m: &Mechanism) {
    let b = v(m.torque_dir);
    // A torque along b moves the mechanism; the bus attitude and the mechanism keep the
    // conserved combination (zero from rest) to the linearisation's accuracy.
    let (rot, dl) = push(cfg, m.strut, b);
    let q = dl / m.length_per_q;
    let c = v(m.conserved_rotation).dot(&rot) + m.conserved_q * q;
    let scale = (v(m.conserved_rotation).dot(&rot)).abs().max((m.conserved_q * q).abs());
    println!(
        "strut {}: along b: bus turned {:.3e} rad, strut moved {:.3e} m; combination {:.2e} of {:.2e}",
        m.strut,
        rot.norm(),
        dl,
        c,
        scale
    );
    assert!(c.abs() < 1e-3 * scale, "combination {c} vs {scale}");
    // Torques orthogonal to b leave the mechanism (and so the strut length) alone while
    // they turn the bus.
    let e = if b.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    for o in [b.cross(&e).normalize(), b.cross(&b.cross(&e)).normalize()] {
        let (rot_o, dl_o) = push(cfg, m.strut, o);
        println!("  orthogonal torque: bus turned {:.3e} rad, strut moved {:.3e} m", rot_o.norm(), dl_o);
        assert!(dl_o.abs() < 1e-4 * dl.abs(), "orthogonal torque moved the mechanism by {dl_o} m (along b: {dl} m)");
        // ... and they cannot turn the bus about the lost axis.
        assert!(v(m.lost_axis).dot(&rot_o).abs() < 1e-3 * rot_o.norm());
    }
}

/// Every fractured strut of the six-strut platform leaves one mechanism; its predicted
/// invariant holds on the nonlinear plant, and correcting 1 mrad about the lost axis
/// would need the strut to travel far beyond its 1 cm stroke.
///
/// The invariant is exact only without dissipation: the healthy struts swing as the
/// mechanism moves, and their joint friction (`c_s`, `c_u`) exchanges a little momentum.
/// So the plant runs without damping and friction here; the mechanism's geometry does not depend on them. The
/// tolerance, 1e-3 of the terms, covers the second-order geometry (the platform turns by
/// about 1e-4 rad) and the elastic modes' residual motion after the smooth push.
#[test]
fn val_fractured_strut_mechanism_invariant() {
    let cfg = without_dissipation(reference());
    for s in &cfg.struts {
        let m = mechanism(&cfg, StrutModel::Massless, s.id).unwrap().expect("a mechanism");
        println!(
            "strut {}: lost axis {:.3?}, torque direction {:.3?}, travel per mrad {:.1} mm, leak {:.1e}",
            m.strut,
            m.lost_axis,
            m.torque_dir,
            1e3 * m.travel_per_mrad_m,
            m.leak_orthogonal
        );
        assert!(m.leak_orthogonal < 1e-9);
        assert!(m.travel_per_mrad_m > s.params.stroke_limit_m);
        check(&cfg, &m);
    }
}

/// Eight struts: a single fracture leaves no mechanism.
#[test]
fn octostrut_fracture_leaves_no_mechanism() {
    let cfg = octostrut();
    for s in &cfg.struts {
        assert!(mechanism(&cfg, StrutModel::Massless, s.id).unwrap().is_none(), "strut {}", s.id);
    }
}
