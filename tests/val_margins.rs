//! The margins verdicts against closed-loop nonlinear runs of the same cases.

use fsw_sim::analysis::margins::{self, MarginOptions};
use fsw_sim::fsw::fsw_params::fsw_params;
use fsw_sim::input::failures::FailureSpec;
use fsw_sim::input::scenario::load_scenario;
use fsw_sim::run::{self, Prepared, Row};
use vip_model::{Failure, FailureKind};
use vip_tests::{reference, workspace_root};

/// For nominal and each of the 18 single-strut failures (fractured, fractured-captive,
/// stuck, present from t = 0), the verdict of `margins` agrees with a 60 s nonlinear
/// closed-loop run from the shipped scenario's 0.5 deg error (noise and imbalance on):
/// the same `stable` (but for the `unbounded` regime, see below), and the regime says
/// what the run does with the end stops
/// (`end-stop`: a captive fractured strut reaches its stroke limit; `unbounded`: the
/// paper's fractured strut travels past it, having no stops; `linear`: no strut comes
/// within 10 % of it).
#[test]
fn val_margins_verdicts_match_nonlinear_runs() {
    let cfg = reference();
    let base = load_scenario(&workspace_root().join("scenarios").join("nominal.toml")).unwrap();
    let mut disagreements = Vec::new();
    for set in margins::single_failure_sets(&cfg) {
        let verdict = margins::margins(&cfg, &fsw_params(&cfg), &set, &MarginOptions::default()).unwrap();
        let mut scn = base.clone();
        scn.duration_s = 60.0;
        scn.failures = set.iter().map(|f: &FailureSpec| Failure::new(f.strut, f.kind, 0.0)).collect();
        let mut rows = Vec::<Row>::new();
        let summary = run::run(&Prepared::new(scn.clone()).unwrap(), Some(&mut rows), |_| {}).unwrap().summary;
        let mut reached = false;
        let mut near = false;
        let mut failed_end_mm = None;
        for (i, s) in cfg.struts.iter().enumerate() {
            let l: Vec<f64> = rows.iter().map(|r| r.strut_length_m[i]).collect();
            let l0 = cfg.natural_length_m(s);
            let peak = l.iter().map(|x| (x - l0).abs()).fold(0.0, f64::max);
            let stroke = cfg.struts[i].params.stroke_limit_m;
            reached |= peak >= 0.99 * stroke && set.iter().any(|f| f.strut == s.id && f.kind.is_fracture());
            near |= peak >= 0.9 * stroke;
            if set.iter().any(|f| f.strut == s.id) {
                failed_end_mm = l.last().map(|x| 1e3 * (x - l0));
            }
        }
        let label = if set.is_empty() { "nominal".to_string() } else { set[0].to_string() };
        println!(
            "{label:>12}: margins {} ({}), nonlinear {} (settling {:?} s), stroke reached {reached}, failed strut ends at {:?} mm",
            verdict.stable, verdict.regime, summary.figures.stable, summary.figures.settling_time_s, failed_end_mm
        );
        let regime_ok = match verdict.regime {
            // A captive strut rides its stops; the paper's fractured strut travels past
            // where they would be (it has none).
            "end-stop" | "unbounded" => reached,
            _ => !near,
        };
        // An unbounded mechanism has no linear verdict on where the platform comes to
        // rest: the run may end with the platform tens of millimetres along it, caught by
        // the healthy struts' stops (strut 2 does, after 25 s): only the regime is compared.
        let stable_ok = verdict.regime == "unbounded" || verdict.stable == summary.figures.stable;
        if !stable_ok || !regime_ok {
            disagreements.push(label);
        }
    }
    assert!(disagreements.is_empty(), "verdicts disagree with the nonlinear runs for {disagreements:?}");
}

/// The JSON object of `margins` carries the documented keys.
#[test]
fn margins_json_shape() {
    let cfg = reference();
    let r = margins::margins(&cfg, &fsw_params(&cfg), &[FailureSpec::new(2, FailureKind::Stuck)], &MarginOptions::default()).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(v["failures"][0]["strut"], 2);
    assert_eq!(v["failures"][0]["kind"], "stuck");
    assert!(v["stable"].is_boolean());
    let axes = v["axes"].as_array().unwrap();
    assert_eq!(axes.len(), 3);
    for (a, name) in axes.iter().zip(["x", "y", "z"]) {
        assert_eq!(a["axis"], name);
        assert!(a["gain_margin_db"].is_number() && a["phase_margin_deg"].is_number() && a["crossover_hz"].is_number());
    }
    let poles = v["closed_loop_poles"].as_array().unwrap();
    assert!(poles.iter().all(|p| p.as_array().is_some_and(|p| p.len() == 2)));
    assert!(v["notes"].is_array());
}

/// The nominal loop keeps the rigid design: crossover near the 0.08 Hz bandwidth's
/// (a PD loop on `1/(J s^2)` with `zeta = 0.7` crosses at about 1.55 w_n: 0.124 Hz) and
/// its slowest poles at `-zeta w_n` (-0.352 rad/s).
#[test]
fn nominal_loop_is_the_rigid_design() {
    let cfg = reference();
    let r = margins::margins(&cfg, &fsw_params(&cfg), &[], &MarginOptions::default()).unwrap();
    let wn = 2.0 * std::f64::consts::PI * cfg.controller.bandwidth_hz;
    let z = cfg.controller.damping_ratio;
    // |L| = 1 for L = (w_n^2 + 2 zeta w_n s)/s^2: w^4 = w_n^4 + 4 zeta^2 w_n^2 w^2.
    let w2 = wn * wn * (2.0 * z * z + (4.0 * z.powi(4) + 1.0).sqrt());
    let fc = w2.sqrt() / (2.0 * std::f64::consts::PI);
    for a in &r.axes {
        let c = a.crossover_hz.unwrap();
        assert!((c / fc - 1.0).abs() < 0.02, "axis {}: crossover {c} Hz vs {fc} Hz", a.axis);
        assert!(a.phase_margin_deg.unwrap() > 45.0);
        assert!(a.gain_margin_db.unwrap() > 6.0);
    }
    let slowest = r.closed_loop_poles.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max);
    assert!((slowest / (-z * wn) - 1.0).abs() < 0.02, "slowest pole {slowest} vs {}", -z * wn);
    assert!(r.stable && r.regime == "linear");
}

/// With a captive strut 1's end stops 25 cm out (88 % of its length) a fracture's
/// mechanism runs far beyond the linear range before the stops engage: the verdict is
/// "not stable", as the nonlinear run of `val_fractured_mechanism` finds (attitude lost).
/// With the reference 1 cm stops it is stable on the stops. The paper's fracture (no
/// stops at all) is not stable: its mechanism is unbounded.
#[test]
fn far_end_stops_are_not_a_stable_case() {
    let mut cfg = reference();
    cfg.struts[0].params.stroke_limit_m = 0.25;
    let captive = [FailureSpec::new(1, FailureKind::FracturedCaptive)];
    let r = margins::margins(&cfg, &fsw_params(&cfg), &captive, &MarginOptions::default()).unwrap();
    assert!(!r.stable && r.regime == "beyond-linear", "{} {}", r.stable, r.regime);
    let r = margins::margins(&reference(), &fsw_params(&reference()), &captive, &MarginOptions::default()).unwrap();
    assert!(r.stable && r.regime == "end-stop");
    let fractured = [FailureSpec::new(1, FailureKind::Fractured)];
    let r = margins::margins(&reference(), &fsw_params(&reference()), &fractured, &MarginOptions::default()).unwrap();
    assert!(!r.stable && r.regime == "unbounded", "{} {}", r.stable, r.regime);
}

/// The degraded kinds in the margins analysis: a stiffness or damping loss and a lost
/// actuator keep the loop stable in the linear regime (the platform's modes, 4 Hz and
/// up, stay far above the 0.08 Hz attitude loop), with the crossover within 2 % of the
/// nominal one.
#[test]
fn degraded_struts_keep_the_loop() {
    let cfg = reference();
    let nominal = margins::margins(&cfg, &fsw_params(&cfg), &[], &MarginOptions::default()).unwrap();
    for f in [
        FailureSpec::degraded(1, FailureKind::StiffnessLoss, 0.5),
        FailureSpec::degraded(1, FailureKind::DampingLoss, 1.0),
        FailureSpec::new(1, FailureKind::ActuatorLost),
    ] {
        let r = margins::margins(&cfg, &fsw_params(&cfg), &[f], &MarginOptions::default()).unwrap();
        assert!(r.stable && r.regime == "linear", "{f}: {} {}", r.stable, r.regime);
        for (a, n) in r.axes.iter().zip(&nominal.axes) {
            let (c, cn) = (a.crossover_hz.unwrap(), n.crossover_hz.unwrap());
            assert!((c / cn - 1.0).abs() < 0.02, "{f} axis {}: crossover {c} vs nominal {cn} Hz", a.axis);
        }
    }
}
