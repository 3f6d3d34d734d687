//! The rotor imbalance and the CMG installation errors (`vip_model::cmg`), checked
//! against the geometry of the configuration, not against the cluster's formulas.
//!
//! - Sense: one rotor running (the others at 0 rpm carry no imbalance load), platform
//!   held still, gimbals still: the static imbalance force, and the dynamic imbalance
//!   torque, turn about `+s_j`, where `s_j` is the spin axis the rotor's momentum
//!   `+h0 s_j` points along (nalgebra's rotation of `spin_axis_at_zero` about
//!   `gimbal_axis` by the gimbal angle): `(F(t) x F(t + dt)) . s_j > 0` at every sample,
//!   and the angle turned per sample is `Omega dt` (to 1e-9 rad: rounding of the phasors).
//! - Phases: at t = 0 the force points along `g_j` turned about `+s_j` by the static
//!   phase, the dynamic torque along `g_j` turned by the dynamic phase (1e-12: rounding).
//!   `rotor_phase` alone sets both (the reference files load unchanged).
//! - Harmonic: an order-2 line appears in the force's spectrum at exactly `2 Omega`
//!   with amplitude `U_2 (2 Omega)^2` (the first moment `U_2` whirling at `2 Omega`,
//!   its centripetal reaction), 1e-9 relative on a leak-free record of whole periods,
//!   and nothing there without it.
//! - Installation errors: a gimbal rate on one CMG gives the reaction torque `-h0 delta'
//!   (g x s)`; with a spin misalignment `c` about `g`, or a gimbal misalignment `a` about
//!   `s0`, its direction deviates from the nominal one by exactly that angle (1e-12 rad),
//!   about that axis; a tilt `d` about `g x s0` makes the spin axis sweep the cone of
//!   nalgebra's rotation of the tilted axis about the gimbal axis.

use nalgebra::{Rotation3, Unit, Vector3};
use vip_model::cmg::{CmgCluster, CmgState};
use vip_model::config::{RotorHarmonic, VipConfig};
use vip_model::consts::NUM_CMGS;
use vip_tests::reference;

/// `v` turned about `axis` by `angle` (nalgebra).
fn turn(axis: &Vector3<f64>, angle: f64, v: &Vector3<f64>) -> Vector3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(*axis), angle) * v
}

/// The reference cluster with only CMG `j` spinning.
fn one_rotor(j: usize) -> VipConfig {
    let mut cfg = reference();
    for (k, c) in cfg.cmg.cmgs.iter_mut().enumerate() {
        if k != j {
            c.rotor_speed_rpm = 0.0;
        }
    }
    cfg
}

fn gimbals(angle: f64) -> CmgState {
    CmgState { gimbal_angle_rad: [angle; NUM_CMGS], gimbal_rate_rad_s: [0.0; NUM_CMGS] }
}

/// The spin axis of CMG `j` at gimbal angle `delta`, from the configuration.
fn spin_axis(cfg: &VipConfig, j: usize, delta: f64) -> Vector3<f64> {
    let c = &cfg.cmg.cmgs[j];
    turn(&c.gimbal_axis, delta, &c.spin_axis_at_zero.normalize())
}

#[test]
fn val_imbalance_turns_with_the_rotor() {
    for j in 0..NUM_CMGS {
        for delta in [0.0, 0.4, -1.1] {
            let cfg = one_rotor(j);
            let s = spin_axis(&cfg, j, delta);
            let c = CmgCluster::new(&cfg.cmg, true);
            let mut only = gimbals(delta);
            for (k, a) in only.gimbal_angle_rad.iter_mut().enumerate() {
                if k != j {
                    *a = 0.0;
                }
            }
            // The rotor's momentum is +h0 s (the cluster's spin axis is the configuration's).
            let dh = c.momentum_up(&only) - c.momentum_up(&gimbals(0.0));
            let h0 = cfg.cmg.rotor_momentum_nms;
            assert!((dh - (s - spin_axis(&cfg, j, 0.0)) * h0).norm() < 1e-9 * h0);
            let omega = cfg.cmg.cmgs[j].rotor_speed_rpm * std::f64::consts::TAU / 60.0;
            let dt = 1e-4;
            let mut dyn_cfg = cfg.clone();
            dyn_cfg.cmg.static_imbalance_kg_m = 0.0;
            dyn_cfg.cmg.cmgs[j].position_up_m = Vector3::zeros();
            let d = CmgCluster::new(&dyn_cfg.cmg, true);
            for i in 0..200 {
                let t = 0.37 + i as f64 * dt;
                let (f0, _) = c.imbalance_up(t, &only);
                let (f1, _) = c.imbalance_up(t + dt, &only);
                let (_, t0) = d.imbalance_up(t, &only);
                let (_, t1) = d.imbalance_up(t + dt, &only);
                for (a, b, what) in [(f0, f1, "force"), (t0, t1, "torque")] {
                    let turned = a.cross(&b);
                    assert!(turned.dot(&s) > 0.0, "CMG {}: the {what} turns against the rotor", j + 1);
                    // Normal to s, and by Omega dt per sample.
                    assert!(a.dot(&s).abs() < 1e-12 * a.norm());
                    let angle = turned.norm().atan2(a.dot(&b));
                    assert!((angle - omega * dt).abs() < 1e-9, "CMG {}: turned {angle} rad, rotor {} rad", j + 1, omega * dt);
                }
            }
        }
    }
}

#[test]
fn val_imbalance_phases() {
    let j = 2;
    let mut cfg = one_rotor(j);
    let (phi, psi) = (0.3, 1.2);
    cfg.cmg.cmgs[j].static_phase_rad = phi;
    cfg.cmg.cmgs[j].dynamic_phase_rad = psi;
    cfg.cmg.cmgs[j].position_up_m = Vector3::zeros();
    let c = CmgCluster::new(&cfg.cmg, true);
    let delta = 0.25;
    let mut state = gimbals(0.0);
    state.gimbal_angle_rad[j] = delta;
    let (s, g) = (spin_axis(&cfg, j, delta), cfg.cmg.cmgs[j].gimbal_axis.normalize());
    let (f, t) = c.imbalance_up(0.0, &state);
    let (fe, te) = (turn(&s, phi, &g), turn(&s, psi, &g));
    println!("force along {:?}, torque along {:?}", f.normalize(), t.normalize());
    assert!((f.normalize() - fe).norm() < 1e-12, "static phase");
    assert!((t.normalize() - te).norm() < 1e-12, "dynamic phase");
    // The reader: `rotor_phase` alone sets both; the new keys override it.
    let text = include_str!("../config/vip-reference.toml");
    let r = fsw_sim::input::config::parse_config(text, "vip-reference.toml").expect("the reference loads");
    for c in &r.cmg.cmgs {
        assert_eq!((c.static_phase_rad, c.dynamic_phase_rad), (c.rotor_phase_rad, c.rotor_phase_rad));
        assert_eq!(c.harmonics.count, 0);
        assert_eq!((c.spin_misalignment_rad, c.gimbal_misalignment_rad), ([0.0; 2], [0.0; 2]));
    }
    let text2 = text.replacen("rotor_phase = 0.5\n", "rotor_phase = 0.5\nstatic_phase = 0.1\ndynamic_phase = -0.2\n", 1);
    let r2 = fsw_sim::input::config::parse_config(&text2, "x.toml").expect("loads");
    assert_eq!((r2.cmg.cmgs[1].static_phase_rad, r2.cmg.cmgs[1].dynamic_phase_rad), (0.1, -0.2));
}

/// The complex DFT coefficient of `x` at bin `k` (rectangular window), divided by n/2:
/// a sinusoid of amplitude `A` on the bin gives `|c| = A`.
fn bin(x: &[Vector3<f64>], k: usize) -> (Vector3<f64>, Vector3<f64>) {
    let n = x.len();
    let (mut re, mut im) = (Vector3::zeros(), Vector3::zeros());
    for (i, v) in x.iter().enumerate() {
        let a = std::f64::consts::TAU * (k * i % n) as f64 / n as f64;
        re += v * a.cos();
        im -= v * a.sin();
    }
    (re * (2.0 / n as f64), im * (2.0 / n as f64))
}

#[test]
fn val_imbalance_harmonic_in_the_spectrum() {
    let j = 0;
    let mut cfg = one_rotor(j);
    cfg.cmg.cmgs[j].rotor_speed_rpm = 6000.0; // 100 Hz
    let u2 = 1e-7;
    let plain = CmgCluster::new(&cfg.cmg, true);
    assert!(cfg.cmg.cmgs[j].harmonics.push(RotorHarmonic {
        order: 2.0,
        static_kg_m: u2,
        dynamic_kg_m2: 1e-9,
        static_phase_rad: 0.3,
        dynamic_phase_rad: 0.3
    }));
    cfg.validate().expect("valid");
    let c = CmgCluster::new(&cfg.cmg, true);
    // 1 s at 10 kHz: whole periods of 100 Hz and 200 Hz, on bins 100 and 200.
    let (fs, n) = (10_000.0, 10_000);
    let state = gimbals(0.0);
    let force: Vec<_> = (0..n).map(|i| c.imbalance_up(i as f64 / fs, &state).0).collect();
    let plain_force: Vec<_> = (0..n).map(|i| plain.imbalance_up(i as f64 / fs, &state).0).collect();
    let omega = std::f64::consts::TAU * 100.0;
    let amp = |(re, im): (Vector3<f64>, Vector3<f64>)| ((re.norm_squared() + im.norm_squared()) / 2.0).sqrt();
    let (a1, a2, a2_plain) = (amp(bin(&force, 100)), amp(bin(&force, 200)), amp(bin(&plain_force, 200)));
    let (w1, w2) = (cfg.cmg.static_imbalance_kg_m * omega * omega, u2 * (2.0 * omega).powi(2));
    println!(
        "line at 100 Hz {a1:.6e} N (U_s Omega^2 = {w1:.6e}), at 200 Hz {a2:.6e} N (U_2 (2 Omega)^2 = {w2:.6e}), without the harmonic {a2_plain:.1e} N"
    );
    assert!((a1 - w1).abs() < 1e-9 * w1);
    assert!((a2 - w2).abs() < 1e-9 * w2);
    assert!(a2_plain < 1e-12 * w2);
    // The harmonic turns with the rotor too: remove the fundamental and check the sense.
    let s = spin_axis(&cfg, j, 0.0);
    let mut only = cfg.clone();
    only.cmg.static_imbalance_kg_m = 0.0;
    let h = CmgCluster::new(&only.cmg, true);
    let (f0, f1) = (h.imbalance_up(0.01, &state).0, h.imbalance_up(0.01001, &state).0);
    assert!(f0.cross(&f1).dot(&s) > 0.0);
    let angle = f0.cross(&f1).norm().atan2(f0.dot(&f1));
    assert!((angle - 2.0 * omega * 1e-5).abs() < 1e-9);
}

/// The direction of CMG `j`'s reaction torque for a gimbal rate on it alone.
fn torque_direction(cfg: &VipConfig, j: usize) -> Vector3<f64> {
    let c = CmgCluster::new(&cfg.cmg, false);
    let mut state = gimbals(0.0);
    state.gimbal_rate_rad_s[j] = 0.3;
    let t = c.reaction_torque_up(&state, &Vector3::zeros());
    -t.normalize()
}

#[test]
fn val_installation_errors() {
    let j = 1;
    let nominal = reference();
    let (g, s0) = (nominal.cmg.cmgs[j].gimbal_axis.normalize(), nominal.cmg.cmgs[j].spin_axis_at_zero.normalize());
    let t0 = torque_direction(&nominal, j);
    assert!((t0 - g.cross(&s0)).norm() < 1e-6, "nominal torque axis");
    let angle_between = |a: &Vector3<f64>, b: &Vector3<f64>| a.cross(b).norm().atan2(a.dot(b));
    for (which, angle) in [("spin", 0.01), ("gimbal", -0.02)] {
        let mut cfg = nominal.clone();
        match which {
            "spin" => cfg.cmg.cmgs[j].spin_misalignment_rad = [angle, 0.0],
            _ => cfg.cmg.cmgs[j].gimbal_misalignment_rad = [angle, 0.0],
        }
        cfg.validate().expect("valid");
        let t = torque_direction(&cfg, j);
        // Spin turned about g by c turns g x s0 about g; the gimbal assembly turned
        // about s0 by a turns g, hence g x s0, about s0.
        let axis = if which == "spin" { g } else { s0 };
        let want = turn(&axis, angle, &t0);
        let dev = angle_between(&t0, &t);
        println!("{which} misalignment {angle} rad: torque direction deviates by {dev:.12} rad");
        assert!((dev - angle.abs()).abs() < 1e-12, "{which}: deviation {dev}");
        assert!((t - want).norm() < 1e-12, "{which}: direction");
        // The flight software's parameters keep the nominal axes.
        assert_eq!(cfg.cmg.cmgs[j].gimbal_axis, nominal.cmg.cmgs[j].gimbal_axis);
    }
    // A tilt out of the gimbal plane: the spin axis sweeps a cone about g.
    let mut cfg = nominal.clone();
    let d = 0.005;
    cfg.cmg.cmgs[j].spin_misalignment_rad = [0.0, d];
    let c = CmgCluster::new(&cfg.cmg, false);
    let tilted = turn(&g.cross(&s0), d, &s0);
    for delta in [0.0, 0.7, 2.0, -2.5] {
        let mut state = gimbals(0.0);
        state.gimbal_angle_rad[j] = delta;
        let want = turn(&g, delta, &tilted);
        let got = c.spin_axes(&state)[j];
        assert!((got - want).norm() < 1e-12, "cone at {delta}: {got:?} vs {want:?}");
        assert!((got.dot(&g) - (-d.sin())).abs() < 1e-12);
    }
}

#[test]
fn val_imbalance_keys_are_validated() {
    let text = include_str!("../config/vip-reference.toml");
    let bad = |from: &str, to: &str, parts: &[&str]| {
        let t = text.replacen(from, to, 1);
        assert_ne!(t, text);
        let m = fsw_sim::input::config::parse_config(&t, "bad.toml").expect_err("refused").to_string();
        println!("{m}");
        for p in parts {
            assert!(m.contains(p), "`{p}` not in: {m}");
        }
    };
    let entry = "rotor_phase = 0.5\n";
    bad(
        entry,
        "rotor_phase = 0.5\nharmonics = [{ order = 0.0, static = 1e-7 }]\n",
        &["bad.toml", "cmgs[1].harmonics[0].order = 0", "greater than zero", "id = 2"],
    );
    bad(
        entry,
        "rotor_phase = 0.5\nharmonics = [{ order = 2.0, static = -1e-7 }]\n",
        &["cmgs[1].harmonics[0].static = -0.0000001", "must not be negative"],
    );
    bad(entry, "rotor_phase = 0.5\nharmonics = [{ order = 2.0, statik = 1e-7 }]\n", &["statik"]);
    bad(
        entry,
        "rotor_phase = 0.5\nharmonics = [{order = 2.0}, {order = 3.0}, {order = 4.0}, {order = 5.0}, {order = 6.0}]\n",
        &["cmgs[1].harmonics = 5", "at most 4"],
    );
    bad(entry, "rotor_phase = 0.5\nspin_misalignment = [0.2, 0.0]\n", &["cmgs[1].spin_misalignment = [0.2, 0]", "must not exceed 0.1"]);
    bad(entry, "rotor_phase = 0.5\ngimbal_misalignment = [0.01]\n", &["gimbal_misalignment", "length"]);
    bad("stroke_limit = 0.01", "stroke_limit = 0.01\nupper_inertia = [1e-3, 5e-3]", &["strut.upper_inertia = [0.001, 0.005]", "triangle"]);
    // Good keys load.
    let good = text.replacen(
        entry,
        "rotor_phase = 0.5\nstatic_phase = 0.1\nharmonics = [{ order = 2, static = 1e-7, dynamic = 1e-9, phase = 0.3 }]\nspin_misalignment = [1e-3, -2e-3]\ngimbal_misalignment = [5e-4, 0.0]\n",
        1,
    );
    let c = fsw_sim::input::config::parse_config(&good, "good.toml").expect("loads");
    let h = c.cmg.cmgs[1].harmonics.as_slice()[0];
    assert_eq!((h.order, h.static_kg_m, h.dynamic_kg_m2, h.static_phase_rad, h.dynamic_phase_rad), (2.0, 1e-7, 1e-9, 0.3, 0.3));
    assert_eq!(c.cmg.cmgs[1].spin_misalignment_rad, [1e-3, -2e-3]);
}
