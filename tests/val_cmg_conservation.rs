//! Conservation with the CMGs: bus, up platform, two-piece struts (with their parts' own
//! inertia) and the four rotors (spin momentum and imbalance) together, free-floating,
//! no external load, the gimbals driven through their servo by a prescribed rate
//! profile, the imbalance (with a harmonic) on, no damping or friction.
//!
//! The totals are written here from the state, the configuration and the gimbal state,
//! not taken from the plant's or the cluster's own routines:
//!
//! - bodies: `m v`, `r x m v + A I omega`;
//! - strut parts (two-piece): `m c'` at their centres `c1 = a + e1 s`, `c2 = b - e2 s`, and
//!   their own spin `J_t (s x s') + J_a (s . w_q) s` (the universal joint locks the
//!   strut's spin to the bus);
//! - rotors: spin momentum `h0 s_j` (up frame), `s_j` the spin axis at zero turned
//!   about the gimbal axis by the gimbal angle (nalgebra's rotation, not the cluster's);
//! - imbalance (the model's momentum store, `docs/model.md`): rotor `j`'s static
//!   imbalance is a first moment `U_s n` at the rotor, `n` the direction `g_j` turned
//!   about `+s_j` by the line's phase; relative to the up frame it turns at
//!   `w = k Omega s + delta' g`, so it carries `P = w x U_s n` at the rotor centre
//!   `b_j`; the dynamic imbalance is the product of inertia `U_d (s m^T + m s^T)`,
//!   `m = s x n_d`, carrying `D = U_d (s m^T + m s^T) w`.
//!
//! Angular momentum about the system's centre of mass `H_cm = H_o - r_cm x P`, `r_cm` the
//! centre of mass of bodies, parts and the imbalance's first moments `A_eu U_s n` (these
//! move it by 2e-9 m at 100 Hz, which with the drift momentum |P| = 12 N s is 2e-8 N m s,
//! 1e-9 of |H|: left out, the check fails by that).
//!
//! **Tolerance.** Angular momentum is not a linear invariant, so RK4 keeps it only to its
//! truncation error; 1e-9 relative over 60 s is the figure. Without the
//! imbalance's momentum in the sum the drift would be ~1e-5 relative (|P| ~ 1e-3 N s at
//! 0.15 m lever against |H| ~ 20 N m s): the test sees the imbalance's bookkeeping.
//!
//! **Energy.** The gimbal servos and the spin motors drive the rotors, so mechanical
//! energy is not conserved: the cluster's loads on the up platform do work
//! `W = int (F . t' + T . omega_p) dt` (integrated with the plant in the same RK4
//! stages). The rotors' own spin energy, `1/2 h0 Omega_j` each, is constant (speed held
//! by the motor). `E - W` must stay constant, to RK4's dissipation: per step
//! `(w h)^6 / 72` of the energy of the highest mode (`w` < 100 rad/s, `h` = 0.5 ms:
//! 1.2e-10), over 120 000 steps 1.5e-5 of the largest energy reached; the bound used is
//! that figure. And `E` itself stays bounded: below twice the largest work input.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use vip_model::cmg::{CmgCluster, CmgRate, CmgState};
use vip_model::config::RotorHarmonic;
use vip_model::consts::NUM_CMGS;
use vip_model::integrator::OdeState;
use vip_model::{Inputs, Plant, PlantState, StrutModel, VipConfig};
use vip_tests::{disturbed, reference, without_dissipation};

/// The plant's step, s.
const H: f64 = 0.0005;
const DURATION_S: f64 = 60.0;

/// Gimbal state plus the work done by the cluster's loads on the up platform.
#[derive(Debug, Clone, Copy, Default)]
struct Extra {
    cmg: CmgState,
    work_j: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct ExtraRate {
    cmg: CmgRate,
    power_w: f64,
}

impl OdeState for Extra {
    type Rate = ExtraRate;
    fn advanced(&self, r: &ExtraRate, h: f64) -> Self {
        Extra { cmg: self.cmg.advanced(&r.cmg, h), work_j: self.work_j + h * r.power_w }
    }
    fn rate_plus_scaled(a: &ExtraRate, b: &ExtraRate, w: f64) -> ExtraRate {
        ExtraRate { cmg: a.cmg.plus_scaled(&b.cmg, w), power_w: a.power_w + w * b.power_w }
    }
}

/// The prescribed gimbal-rate command: sinusoids within the rate limit, rad/s.
fn command(t: f64) -> [f64; NUM_CMGS] {
    let tau = std::f64::consts::TAU;
    [0.4 * (tau * 0.05 * t).sin(), -0.3 * (tau * 0.08 * t + 0.5).sin(), 0.5 * (tau * 0.03 * t + 1.0).sin(), 0.2 * (tau * 0.11 * t).sin()]
}

/// The reference platform without dissipation, struts with an axial part inertia too,
/// and a second harmonic on CMG 2.
fn config() -> VipConfig {
    let mut cfg = without_dissipation(reference());
    for s in cfg.struts.iter_mut() {
        s.params.lower_inertia_kg_m2[1] = 2e-5;
        s.params.upper_inertia_kg_m2[1] = 1e-5;
    }
    cfg.cmg.cmgs[1].static_phase_rad = 0.7;
    cfg.cmg.cmgs[1].dynamic_phase_rad = -1.1;
    assert!(cfg.cmg.cmgs[1].harmonics.push(RotorHarmonic {
        order: 2.0,
        static_kg_m: 5e-7,
        dynamic_kg_m2: 2e-8,
        static_phase_rad: 0.3,
        dynamic_phase_rad: 0.9
    }));
    cfg.validate().expect("valid");
    cfg
}

/// `v` turned about the unit `axis` by `angle`.
fn turn(axis: &Vector3<f64>, angle: f64, v: &Vector3<f64>) -> Vector3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(*axis), angle) * v
}

/// Total linear momentum and angular momentum about the inertial origin (e), and the
/// mass-weighted position sum (for the centre of mass), written from the state.
fn totals(cfg: &VipConfig, x: &PlantState, g: &CmgState, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, f64) {
    let (ru, rd) = (x.up.rotation(), x.bus.rotation());
    let (mp, mq) = (cfg.up.body.mass_kg, cfg.bus.mass_kg);
    let (wu, wd) = (ru * x.up.omega_rad_s, rd * x.bus.omega_rad_s);
    let mut p = x.up.velocity_m_s * mp + x.bus.velocity_m_s * mq;
    let mut h = x.up.position_m.cross(&(x.up.velocity_m_s * mp))
        + ru * (cfg.up.body.inertia_kg_m2 * x.up.omega_rad_s)
        + x.bus.position_m.cross(&(x.bus.velocity_m_s * mq))
        + rd * (cfg.bus.inertia_kg_m2 * x.bus.omega_rad_s);
    let mut mr = x.up.position_m * mp + x.bus.position_m * mq;
    let mut m = mp + mq;
    for s in &cfg.struts {
        let pr = &s.params;
        let (arm_p, arm_q) = (ru * s.p_up_m, rd * s.q_bus_m);
        let (b, a) = (x.up.position_m + arm_p, x.bus.position_m + arm_q);
        let (bd, ad) = (x.up.velocity_m_s + wu.cross(&arm_p), x.bus.velocity_m_s + wd.cross(&arm_q));
        let l = (b - a).norm();
        let dir = (b - a) / l;
        let dir_rate = ((bd - ad) - dir * dir.dot(&(bd - ad))) / l;
        let (c1, c1d) = (a + dir * pr.lower_length_m, ad + dir_rate * pr.lower_length_m);
        let (c2, c2d) = (b - dir * pr.upper_length_m, bd - dir_rate * pr.upper_length_m);
        for (mass, c, cd) in [(pr.lower_mass_kg, c1, c1d), (pr.upper_mass_kg, c2, c2d)] {
            p += cd * mass;
            h += c.cross(&(cd * mass));
            mr += c * mass;
            m += mass;
        }
        let w = dir.cross(&dir_rate) + dir * dir.dot(&wd);
        for [jt, ja] in [pr.lower_inertia_kg_m2, pr.upper_inertia_kg_m2] {
            let inertia = (Matrix3::identity() - dir * dir.transpose()) * jt + dir * dir.transpose() * ja;
            h += inertia * w;
        }
    }
    let c = &cfg.cmg;
    for (j, cmg) in c.cmgs.iter().enumerate() {
        let gax = cmg.gimbal_axis.normalize();
        let s = turn(&gax, g.gimbal_angle_rad[j], &cmg.spin_axis_at_zero.normalize());
        h += ru * (s * c.rotor_momentum_nms);
        let omega = cmg.rotor_speed_rpm * std::f64::consts::TAU / 60.0;
        let rate = g.gimbal_rate_rad_s[j];
        let lines = std::iter::once((1.0, c.static_imbalance_kg_m, c.dynamic_imbalance_kg_m2, cmg.static_phase_rad, cmg.dynamic_phase_rad))
            .chain(
                cmg.harmonics.as_slice().iter().map(|l| (l.order, l.static_kg_m, l.dynamic_kg_m2, l.static_phase_rad, l.dynamic_phase_rad)),
            );
        let b_j = x.up.position_m + ru * cmg.position_up_m;
        for (order, us, ud, phi, psi) in lines {
            let w = s * (order * omega) + gax * rate;
            let n_s = turn(&s, order * omega * t + phi, &gax);
            let mom = w.cross(&(n_s * us));
            p += ru * mom;
            h += b_j.cross(&(ru * mom));
            mr += ru * (n_s * us);
            let mm = s.cross(&turn(&s, order * omega * t + psi, &gax));
            let d = (s * mm.transpose() + mm * s.transpose()) * ud * w;
            h += ru * d;
        }
    }
    (p, h, mr, m)
}

/// Energy of bodies, struts and parts (the plant's own routine: its terms are checked
/// against closed forms in `val_strut_inertia`), J.
fn energy(plant: &Plant) -> f64 {
    plant.model().energy(plant.state(), plant.status())
}

/// What one run shows: the largest relative drifts of linear and angular momentum, the
/// largest `|E - W - E0|` (J) and its RK4 bound (J).
struct Drift {
    dp: f64,
    dh: f64,
    d_ew: f64,
    bound: f64,
}

/// 60 s free-floating with the gimbals driven, at step `h`.
fn run(h_s: f64) -> Drift {
    let cfg = config();
    let cluster = CmgCluster::new(&cfg.cmg, true);
    let mut plant = Plant::new(&cfg, StrutModel::TwoPiece, h_s);
    // Disturbed, and the whole satellite tumbling and drifting slowly.
    let mut s0 = disturbed(plant.state());
    let w = Vector3::new(0.3, -0.5, 0.8).normalize() * 0.5f64.to_radians();
    s0.bus.omega_rad_s = w;
    s0.up.omega_rad_s = w;
    s0.bus.velocity_m_s = Vector3::new(0.01, 0.0, 0.0) + w.cross(&s0.bus.position_m);
    s0.up.velocity_m_s = Vector3::new(0.01, 0.0, 0.0) + w.cross(&s0.up.position_m);
    plant.set_state(s0);
    let mut extra = Extra { cmg: CmgState { gimbal_angle_rad: [0.3, -0.2, 0.5, 0.1], gimbal_rate_rad_s: [0.0; NUM_CMGS] }, work_j: 0.0 };

    let about_cm = |x: &PlantState, g: &CmgState, t: f64| {
        let (p, h, mr, m) = totals(&cfg, x, g, t);
        (p, h - (mr / m).cross(&p))
    };
    let (p0, h0) = about_cm(plant.state(), &extra.cmg, 0.0);
    let e0 = energy(&plant);
    let steps = (DURATION_S / h_s).round() as usize;
    let (mut dp, mut dh, mut d_ew, mut e_max, mut w_max) = (0.0f64, 0.0f64, 0.0f64, e0, 0.0f64);
    for _ in 0..steps {
        plant
            .step_coupled(h_s, &mut extra, |t, x, e| {
                let rate = cluster.rate(&e.cmg, &command(t));
                let (force_up_n, torque_up_nm) = cluster.loads_up(&cluster.rotor_phasors(t), &e.cmg, &rate.rate_rate, &x.up);
                let power_w = (x.up.rotation() * force_up_n).dot(&x.up.velocity_m_s) + torque_up_nm.dot(&x.up.omega_rad_s);
                (Inputs { force_up_n, torque_up_nm, ..Inputs::default() }, ExtraRate { cmg: rate, power_w })
            })
            .expect("step");
        let (p, h) = about_cm(plant.state(), &extra.cmg, plant.time_s());
        dp = dp.max((p - p0).norm() / p0.norm());
        dh = dh.max((h - h0).norm() / h0.norm());
        let e = energy(&plant);
        e_max = e_max.max(e);
        w_max = w_max.max(extra.work_j.abs());
        d_ew = d_ew.max((e - extra.work_j - e0).abs());
    }
    let bound = steps as f64 * (100.0 * h_s).powi(6) / 72.0 * e_max;
    println!(
        "h = {:.2} ms: |P0| = {:.4e} N s, |H0| = {:.4e} N m s; over {DURATION_S} s: max rel dP = {dp:.2e}, dH = {dh:.2e}",
        h_s * 1e3,
        p0.norm(),
        h0.norm()
    );
    println!("  E0 = {e0:.4e} J, max E = {e_max:.4e} J, max |W| = {w_max:.4e} J, max |E - W - E0| = {d_ew:.2e} J (bound {bound:.2e} J)");
    assert!(d_ew < bound, "energy minus drive work drifted by {d_ew:e} J");
    assert!(e_max < e0 + 2.0 * w_max, "energy not bounded by the work put in: {e_max:e} J");
    Drift { dp, dh, d_ew, bound }
}

/// At the plant's 0.5 ms step the momenta drift by about 7e-9: RK4's quadrature of the
/// 100 Hz lines (`Omega h` = 0.31) and of the 200 Hz harmonic (0.63 rad per step),
/// whose error `(Omega h)^4 / 2880` of the imbalance momentum (5e-5 for the harmonic)
/// is of that size. At 0.25 ms it falls 16-fold, below the 1e-9: the figure is
/// checked there, and the ratio between the two steps shows it is the integrator's
/// (h^4), not the model's (which would not shrink with the step).
#[test]
fn val_momentum_with_driven_cmgs_and_imbalance() {
    let fine = run(H / 2.0);
    assert!(fine.dp < 1e-9, "linear momentum drift {:e}", fine.dp);
    assert!(fine.dh < 1e-9, "angular momentum drift {:e}", fine.dh);
    let coarse = run(H);
    let (rp, rh) = (coarse.dp / fine.dp, coarse.dh / fine.dh);
    println!("drift ratio 0.5 ms / 0.25 ms: linear {rp:.1}, angular {rh:.1} (RK4: 16); energy {:.2e} / {:.2e} J", coarse.d_ew, fine.d_ew);
    assert!(coarse.dp < 2e-8 && coarse.dh < 2e-8, "drift at the plant step");
    assert!(rp > 8.0 && rh > 8.0, "the drift does not shrink like RK4's h^4");
    assert!(coarse.d_ew < coarse.bound);
}
