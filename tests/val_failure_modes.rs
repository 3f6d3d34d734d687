//! The modes of the new failure kinds against a linear model written here.
//!
//! **The independent model.** Massless struts about the unloaded reference pose
//! (MODEL.md section 7): rows `j_i = [s_i; p_i x s_i; -s_i; -q_i x s_i]` from the
//! configuration's joint positions, `K = sum k_i j_i j_i^T`, `C = sum c_i j_i j_i^T`,
//! `M = diag(m_p, I_p, m_q, I_q)`; with the bus held, the first six coordinates only.
//! A stiffness loss multiplies `k_i` by `1 - fraction`, a damping loss `c_i`; a lost
//! actuator changes nothing; a fracture (either kind: the captive one's stops are not
//! engaged at the reference) drops the row; a stuck strut turns it into a constraint
//! `j_i x = 0`, eliminated by an orthonormal null-space basis `Z`. The damped modes are
//! the eigenvalues `s` of `[0 I; -M^-1 K  -M^-1 C]` (reduced by `Z`): frequency
//! `|s| / 2 pi`, damping ratio `-Re(s) / |s|`. Joint friction is set to zero in both
//! models (it is not part of this model); nothing else is left out.
//!
//! **Tolerance.** The tool's matrices are central differences of the nonlinear forces
//! (step 1e-6: truncation and rounding both below 1e-9 relative) and its held bus is
//! 10^8 times heavier than the real one (a relative effect of 1e-8 m_up / m_bus on the
//! frequencies); 1e-6 relative on frequencies and 1e-5 absolute on damping ratios leave
//! a margin of a hundred over both.

use fsw_sim::analysis::modes;
use fsw_sim::analysis::options::BusMode;
use fsw_sim::input::failures::FailureSpec;
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use vip_model::{FailureKind, StrutModel, VipConfig};
use vip_tests::{octostrut, reference};

const FREQ_REL: f64 = 1e-6;
const ZETA_ABS: f64 = 1e-5;

fn without_friction(mut cfg: VipConfig) -> VipConfig {
    for s in cfg.struts.iter_mut() {
        s.params.spherical_joint_friction_nms = 0.0;
        s.params.universal_joint_friction_nms = 0.0;
    }
    cfg
}

/// The independent model's damped modes `(Hz, zeta)` and its number of zero modes.
fn independent(cfg: &VipConfig, failures: &[FailureSpec], bus: BusMode) -> (Vec<(f64, f64)>, usize) {
    let n = if bus == BusMode::Free { 12 } else { 6 };
    let mut k = DMatrix::<f64>::zeros(n, n);
    let mut c = DMatrix::<f64>::zeros(n, n);
    let mut constraints: Vec<DVector<f64>> = Vec::new();
    for s in &cfg.struts {
        let u = (cfg.up.position_bus_m + s.p_up_m - s.q_bus_m).normalize();
        let (jp, jq) = (s.p_up_m.cross(&u), s.q_bus_m.cross(&u));
        let full = [u.x, u.y, u.z, jp.x, jp.y, jp.z, -u.x, -u.y, -u.z, -jq.x, -jq.y, -jq.z];
        let row = DVector::from_iterator(n, full.iter().take(n).cloned());
        let jjt = &row * row.transpose();
        let f = failures.iter().find(|f| f.strut == s.id);
        let kept = 1.0 - f.and_then(|f| f.fraction).unwrap_or(0.0);
        let (kk, cc) = (s.params.stiffness_n_m, s.params.damping_n_s_m);
        match f.map(|f| f.kind) {
            None | Some(FailureKind::ActuatorLost) => {
                k += &jjt * kk;
                c += &jjt * cc;
            }
            Some(FailureKind::StiffnessLoss) => {
                k += &jjt * (kept * kk);
                c += &jjt * cc;
            }
            Some(FailureKind::DampingLoss) => {
                k += &jjt * kk;
                c += &jjt * (kept * cc);
            }
            Some(FailureKind::Fractured | FailureKind::FracturedCaptive) => {}
            Some(FailureKind::Stuck) => constraints.push(row),
        }
    }
    let mut m = DMatrix::<f64>::zeros(n, n);
    let block = |m: &mut DMatrix<f64>, at: usize, mass: f64, inertia: &nalgebra::Matrix3<f64>| {
        for i in 0..3 {
            m[(at + i, at + i)] = mass;
        }
        m.view_mut((at + 3, at + 3), (3, 3)).copy_from(&DMatrix::from_iterator(3, 3, inertia.iter().cloned()));
    };
    block(&mut m, 0, cfg.up.body.mass_kg, &cfg.up.body.inertia_kg_m2);
    if n == 12 {
        block(&mut m, 6, cfg.bus.mass_kg, &cfg.bus.inertia_kg_m2);
    }
    // Null space of the constraints: eigenvectors of sum r r^T with eigenvalue zero.
    let z = if constraints.is_empty() {
        DMatrix::identity(n, n)
    } else {
        let mut g = DMatrix::<f64>::zeros(n, n);
        for r in &constraints {
            g += r * r.transpose();
        }
        let e = SymmetricEigen::new(g);
        let max = e.eigenvalues.max();
        let cols: Vec<_> =
            e.eigenvalues.iter().zip(e.eigenvectors.column_iter()).filter(|(v, _)| **v < 1e-9 * max).map(|(_, c)| c.into_owned()).collect();
        DMatrix::from_columns(&cols)
    };
    let (mr, kr, cr) = (z.transpose() * &m * &z, z.transpose() * &k * &z, z.transpose() * &c * &z);
    let r = mr.nrows();
    // Zero modes: the rank deficiency of K_r (relative to its largest eigenvalue).
    let ke = SymmetricEigen::new(kr.clone()).eigenvalues;
    let kmax = ke.max();
    let zero = ke.iter().filter(|v| **v < 1e-9 * kmax).count();
    let mi = mr.try_inverse().unwrap();
    let mut a = DMatrix::<f64>::zeros(2 * r, 2 * r);
    a.view_mut((0, r), (r, r)).copy_from(&DMatrix::identity(r, r));
    a.view_mut((r, 0), (r, r)).copy_from(&(-&mi * kr));
    a.view_mut((r, r), (r, r)).copy_from(&(-&mi * cr));
    let eig = a.complex_eigenvalues();
    let max = eig.iter().map(|s| s.norm()).fold(0.0, f64::max);
    // The zero modes' eigenvalues are zero to rounding: left out.
    let mut out: Vec<(f64, f64)> = eig
        .iter()
        .filter(|s| s.norm() > 1e-6 * max && s.im > 1e-6 * s.norm())
        .map(|s| (s.norm() / (2.0 * std::f64::consts::PI), -s.re / s.norm()))
        .collect();
    out.sort_by(|x, y| x.0.total_cmp(&y.0));
    (out, zero)
}

/// Compares the tool's modes with the independent ones; returns the tool's result.
fn check(cfg: &VipConfig, failures: &[FailureSpec], bus: BusMode) -> modes::ModalResult {
    let got = modes::modes(cfg, StrutModel::Massless, failures, bus).unwrap();
    let (want, zero) = independent(cfg, failures, bus);
    let label = format!("{bus:?} {}", failures.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(" "));
    assert_eq!(got.zero_modes, zero, "{label}: zero modes");
    assert_eq!(got.modes.len(), want.len(), "{label}: {:?} vs {want:?}", got.modes);
    let mut worst = (0.0f64, 0.0f64);
    for (g, (f, z)) in got.modes.iter().zip(&want) {
        let (ef, ez) = ((g.frequency_hz - f).abs() / f, (g.damping_ratio - z).abs());
        worst = (worst.0.max(ef), worst.1.max(ez));
        assert!(ef < FREQ_REL && ez < ZETA_ABS, "{label}: {} Hz, zeta {} vs independent {f} Hz, zeta {z}", g.frequency_hz, g.damping_ratio);
    }
    println!(
        "{label:>50}: {} zero modes, modes {} Hz; worst differences {:.1e} (frequency), {:.1e} (zeta)",
        got.zero_modes,
        got.modes.iter().map(|m| format!("{:.3} ({:.4})", m.frequency_hz, m.damping_ratio)).collect::<Vec<_>>().join(", "),
        worst.0,
        worst.1
    );
    got
}

#[test]
fn val_degraded_struts_modes() {
    let cfg = without_friction(reference());
    for bus in [BusMode::Fixed, BusMode::Free] {
        let nominal = check(&cfg, &[], bus);
        for f in [
            FailureSpec::degraded(1, FailureKind::StiffnessLoss, 0.5),
            FailureSpec::degraded(3, FailureKind::StiffnessLoss, 1.0),
            FailureSpec::degraded(1, FailureKind::DampingLoss, 0.5),
            FailureSpec::degraded(2, FailureKind::DampingLoss, 1.0),
        ] {
            let got = check(&cfg, &[f], bus);
            // A softer strut lowers no mode's frequency above nominal; a weaker damper
            // leaves the undamped frequencies and lowers no damping ratio's sum.
            let sum = |r: &modes::ModalResult, g: fn(&modes::Mode) -> f64| r.modes.iter().map(g).sum::<f64>();
            if f.kind == FailureKind::StiffnessLoss && f.fraction < Some(1.0) {
                assert!(sum(&got, |m| m.frequency_hz) < sum(&nominal, |m| m.frequency_hz));
            }
            if f.kind == FailureKind::DampingLoss {
                assert!(sum(&got, |m| m.damping_ratio) < sum(&nominal, |m| m.damping_ratio));
            }
        }
        // A lost actuator and a captive fracture linearise as the nominal platform and
        // the fracture of eq. 2.
        let lost = check(&cfg, &[FailureSpec::new(4, FailureKind::ActuatorLost)], bus);
        assert_eq!(lost.modes, nominal.modes);
        let fr = check(&cfg, &[FailureSpec::new(2, FailureKind::Fractured)], bus);
        let cap = check(&cfg, &[FailureSpec::new(2, FailureKind::FracturedCaptive)], bus);
        assert_eq!((fr.zero_modes, &fr.modes), (cap.zero_modes, &cap.modes));
    }
}

/// Strut 1 fractured and strut 4 stuck together on six struts: one mechanism of the
/// five-row platform, the stuck row a constraint; four flexible modes with the bus held.
#[test]
fn val_fracture_and_stuck_together() {
    let cfg = without_friction(reference());
    let set = [FailureSpec::new(1, FailureKind::Fractured), FailureSpec::new(4, FailureKind::Stuck)];
    let held = check(&cfg, &set, BusMode::Fixed);
    assert_eq!((held.zero_modes, held.modes.len()), (1, 4));
    check(&cfg, &set, BusMode::Free);
    // The stuck strut and a degradation of another together.
    check(&cfg, &[FailureSpec::new(4, FailureKind::Stuck), FailureSpec::degraded(2, FailureKind::StiffnessLoss, 0.3)], BusMode::Fixed);
}

/// Every pair of fractures of the eight-strut platform: six struts remain. The test's
/// own rank of their rows says how many mechanisms each pair leaves, and the tool must
/// agree, with the modes of the struts that remain.
#[test]
fn val_two_fractures_on_eight_struts() {
    let cfg = without_friction(octostrut());
    let mut leaves = std::collections::BTreeMap::<usize, Vec<(u8, u8)>>::new();
    for a in 1..=8u8 {
        for b in a + 1..=8 {
            let set = [FailureSpec::new(a, FailureKind::Fractured), FailureSpec::new(b, FailureKind::Fractured)];
            let r = check(&cfg, &set, BusMode::Fixed);
            assert_eq!(r.zero_modes + r.modes.len(), 6, "{a}, {b}: the held-bus platform has six coordinates");
            leaves.entry(r.zero_modes).or_default().push((a, b));
        }
    }
    for (zero, pairs) in &leaves {
        println!("{} pairs leave {zero} mechanism(s): {pairs:?}", pairs.len());
    }
    // No pair leaves more than one mechanism (measured: the 16 pairs of an odd and an
    // even strut leave none, the 12 pairs within the odd or within the even struts one).
    assert!(leaves.keys().all(|z| *z <= 1), "{leaves:?}");
    check(&cfg, &[FailureSpec::new(1, FailureKind::Fractured), FailureSpec::new(5, FailureKind::Fractured)], BusMode::Free);
}
