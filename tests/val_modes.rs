//! Validation of the linearised modes.
//!
//! 1. Against an independent stiffness computation: for massless struts about the
//!    unloaded reference pose, `K = J^T diag(k) J` with rows `j_i = [s_i; p_i x s_i]`
//!    (up) and `[s_i; q_i x s_i]` (bus), `dl = J_p x_p - J_q x_q`, and
//!    `M = diag(m_p, I_p, m_q, I_q)`. Fractured: the row is dropped. Stuck: the row
//!    becomes a constraint, eliminated by a null-space basis. Natural frequencies
//!    from `M^-1 K` must agree within 0.5 % with the modes the tool reports, which
//!    come from finite differences of the nonlinear code and its damped eigenvalues
//!    (strut damping proportional to stiffness keeps `|s| = w_n`; joint friction
//!    changes it by far less than 0.5 %).
//! 2. Zero modes: a fractured strut adds exactly one (bus fixed: 0 -> 1, free: 6 -> 7);
//!    a single fracture of the eight-strut platform adds none.
//! 3. Free vibration of the nonlinear model started in one mode shape oscillates at
//!    that mode's frequency and stays in it.

use fsw_sim::analysis::modes;
use fsw_sim::analysis::options::BusMode;
use fsw_sim::input::failures::FailureSpec;
use nalgebra::{DMatrix, DVector, SymmetricEigen, Vector3};
use vip_model::{FailureKind, Inputs, Plant, StrutModel, VipConfig};
use vip_tests::{octostrut, reference, without_dissipation};

fn independent_frequencies(cfg: &VipConfig, failures: &[FailureSpec], bus: BusMode) -> Vec<f64> {
    let n = match bus {
        BusMode::Free => 12,
        BusMode::Fixed => 6,
    };
    let mut k = DMatrix::<f64>::zeros(n, n);
    let mut constraints: Vec<DVector<f64>> = Vec::new();
    for s in &cfg.struts {
        let l = cfg.up.position_bus_m + s.p_up_m - s.q_bus_m;
        let u = l.normalize();
        let jp = s.p_up_m.cross(&u);
        let jq = s.q_bus_m.cross(&u);
        let full = [u.x, u.y, u.z, jp.x, jp.y, jp.z, -u.x, -u.y, -u.z, -jq.x, -jq.y, -jq.z];
        let row = DVector::from_iterator(n, full.iter().take(n).cloned());
        let failure = failures.iter().find(|f| f.strut == s.id);
        let kept = 1.0 - failure.and_then(|f| f.fraction).unwrap_or(0.0);
        match failure.map(|f| f.kind) {
            None | Some(FailureKind::ActuatorLost | FailureKind::DampingLoss) => k += &row * row.transpose() * s.params.stiffness_n_m,
            Some(FailureKind::StiffnessLoss) => k += &row * row.transpose() * (kept * s.params.stiffness_n_m),
            Some(FailureKind::Fractured | FailureKind::FracturedCaptive) => {}
            Some(FailureKind::Stuck) => constraints.push(row),
        }
    }
    let mut m = DMatrix::<f64>::zeros(n, n);
    for i in 0..3 {
        m[(i, i)] = cfg.up.body.mass_kg;
    }
    m.view_mut((3, 3), (3, 3)).copy_from(&DMatrix::from_iterator(3, 3, cfg.up.body.inertia_kg_m2.iter().cloned()));
    if n == 12 {
        for i in 6..9 {
            m[(i, i)] = cfg.bus.mass_kg;
        }
        m.view_mut((9, 9), (3, 3)).copy_from(&DMatrix::from_iterator(3, 3, cfg.bus.inertia_kg_m2.iter().cloned()));
    }
    // Null space of the constraints by SVD.
    let z = if constraints.is_empty() {
        DMatrix::identity(n, n)
    } else {
        let j = DMatrix::from_rows(&constraints.iter().map(|r| r.transpose()).collect::<Vec<_>>());
        let svd = j.clone().svd(false, true);
        let vt = svd.v_t.unwrap();
        {
            // Complete the basis: null space = orthogonal complement of the row space.
            let row_space = vt.rows(0, constraints.len()).transpose();
            let proj = DMatrix::identity(n, n) - &row_space * row_space.transpose();
            let e = SymmetricEigen::new(proj);
            let cols: Vec<DVector<f64>> =
                e.eigenvalues.iter().zip(e.eigenvectors.column_iter()).filter(|(v, _)| **v > 0.5).map(|(_, c)| c.into_owned()).collect();
            DMatrix::from_columns(&cols)
        }
    };
    let mr = z.transpose() * &m * &z;
    let kr = z.transpose() * &k * &z;
    let a = mr.try_inverse().unwrap() * kr;
    let mut w: Vec<f64> = a.complex_eigenvalues().iter().map(|e| e.re.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)).collect();
    w.sort_by(|a, b| a.total_cmp(b));
    let max = *w.last().unwrap();
    w.into_iter().filter(|f| *f > 1e-4 * max).collect()
}

fn single_failures(n: u8) -> Vec<Vec<FailureSpec>> {
    let mut cases = vec![vec![]];
    for kind in [FailureKind::Fractured, FailureKind::Stuck] {
        for strut in 1..=n {
            cases.push(vec![FailureSpec::new(strut, kind)]);
        }
    }
    cases
}

#[test]
fn val_modes_match_independent_stiffness() {
    let cfg = reference();
    let mut worst = 0.0f64;
    for bus in [BusMode::Fixed, BusMode::Free] {
        for failures in single_failures(6) {
            let got = modes::modes(&cfg, StrutModel::Massless, &failures, bus).unwrap();
            let want = independent_frequencies(&cfg, &failures, bus);
            assert_eq!(got.modes.len(), want.len(), "{bus:?} {failures:?}: {} flexible modes, independent {}", got.modes.len(), want.len());
            for (g, w) in got.modes.iter().zip(&want) {
                let rel = (g.frequency_hz - w).abs() / w;
                worst = worst.max(rel);
                assert!(rel < 5e-3, "{bus:?} {failures:?}: {} Hz vs independent {w} Hz", g.frequency_hz);
            }
        }
    }
    println!("worst relative frequency difference over 26 cases: {worst:.2e}");
}

#[test]
fn val_zero_modes_count() {
    let cfg = reference();
    let count = |f: &[FailureSpec], bus| modes::modes(&cfg, StrutModel::Massless, f, bus).unwrap().zero_modes;
    assert_eq!(count(&[], BusMode::Fixed), 0);
    assert_eq!(count(&[], BusMode::Free), 6);
    for strut in 1..=6 {
        let fr = [FailureSpec::new(strut, FailureKind::Fractured)];
        let st = [FailureSpec::new(strut, FailureKind::Stuck)];
        assert_eq!(count(&fr, BusMode::Fixed), 1, "fractured {strut}, bus fixed");
        assert_eq!(count(&fr, BusMode::Free), 7, "fractured {strut}, bus free");
        assert_eq!(count(&st, BusMode::Fixed), 0, "stuck {strut}, bus fixed");
        assert_eq!(count(&st, BusMode::Free), 6, "stuck {strut}, bus free");
    }
    // Two-piece struts change the mass, not the count.
    let fr = [FailureSpec::new(3, FailureKind::Fractured)];
    assert_eq!(modes::modes(&cfg, StrutModel::TwoPiece, &fr, BusMode::Fixed).unwrap().zero_modes, 1);
    // The redundant platform keeps all six degrees of freedom held after any fracture.
    let octo = octostrut();
    for strut in 1..=8 {
        let fr = [FailureSpec::new(strut, FailureKind::Fractured)];
        assert_eq!(modes::modes(&octo, StrutModel::Massless, &fr, BusMode::Fixed).unwrap().zero_modes, 0, "octostrut fractured {strut}");
    }
}

/// Coordinates `x` of a state (inverse of `linearise::displaced` to first order).
fn coordinates(p: &Plant, up0: Vector3<f64>) -> DVector<f64> {
    let s = p.state();
    let mut x = DVector::zeros(12);
    let parts = [s.up.position_m - up0, s.up.unit_attitude().scaled_axis(), s.bus.position_m, s.bus.unit_attitude().scaled_axis()];
    for (k, v) in parts.iter().enumerate() {
        for i in 0..3 {
            x[3 * k + i] = v[i];
        }
    }
    x
}

/// Frequency of a sampled signal from its upward zero crossings (linear interpolation).
fn crossing_frequency(t: &[f64], y: &[f64]) -> f64 {
    let mut ups = Vec::new();
    for i in 1..y.len() {
        if y[i - 1] < 0.0 && y[i] >= 0.0 {
            ups.push(t[i - 1] + (t[i] - t[i - 1]) * (-y[i - 1]) / (y[i] - y[i - 1]));
        }
    }
    (ups.len() - 1) as f64 / (ups.last().unwrap() - ups.first().unwrap())
}

#[test]
fn val_free_vibration_matches_linear_modes() {
    for model in [StrutModel::Massless, StrutModel::TwoPiece] {
        let cfg = without_dissipation(reference());
        let reduced = modes::reduced_model(&cfg, model, &[], BusMode::Free).unwrap();
        let und = modes::undamped_modes(&reduced).unwrap();
        let m = DMatrix::from_iterator(12, 12, {
            let pm = vip_model::PlantModel::new(&cfg, model, vip_model::constraint::Baumgarte::for_step(5e-4));
            pm.mass_matrix(&pm.reference_state(), &[vip_model::StrutStatus::Healthy; 6]).iter().cloned().collect::<Vec<_>>()
        });
        let h = 2.5e-4;
        for i in und.zero_modes..und.frequencies_hz.len() {
            let phi = und.shapes.column(i).into_owned();
            // 10 micrometre-scale amplitude: linear regime, far from the end stops.
            let amp = 1e-5 / phi.rows(0, 3).norm().max(0.1 * phi.rows(3, 3).norm()).max(1e-12);
            let x0 = &phi * amp;
            let mut plant = Plant::new(&cfg, model, h);
            let up0 = plant.state().up.position_m;
            let mut x = vip_model::state::GenVec::zeros();
            for k in 0..12 {
                x[k] = x0[k];
            }
            plant.set_state(vip_model::linearise::displaced(plant.state(), &x));
            let f = und.frequencies_hz[i];
            let steps = (8.0 / f / h) as usize;
            let (mut ts, mut ys) = (Vec::new(), Vec::new());
            let mut leak = 0.0f64;
            for _ in 0..steps {
                plant.step(h, &Inputs::default()).unwrap();
                let xi = coordinates(&plant, up0);
                let y = (phi.transpose() * &m * &xi)[0] / amp;
                // Share of the motion outside mode i: x - y phi, relative to the amplitude.
                let rest = (&xi / amp - &phi * y).norm() / phi.norm();
                leak = leak.max(rest);
                ts.push(plant.time_s());
                ys.push(y);
            }
            let measured = crossing_frequency(&ts, &ys);
            let rel = (measured - f).abs() / f;
            println!(
                "{model:?} mode {}: linear {f:.4} Hz, nonlinear {measured:.4} Hz ({rel:.1e}), leak {leak:.1e}",
                i - und.zero_modes + 1
            );
            // RK4 phase error at this step is ~(w h)^4 / 120 < 1e-8 and the zero-crossing
            // interpolation error smaller still: 1e-6 leaves room only for a model mismatch.
            assert!(rel < 1e-6, "{model:?} mode {i}: nonlinear {measured} Hz vs linear {f} Hz");
            assert!(leak < 0.02, "{model:?} mode {i}: {leak} of the motion leaves the mode");
        }
    }
}
