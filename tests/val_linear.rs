//! Validation of the linear state-space models against the nonlinear plant (sine dwell)
//! and against analytic limits.

use std::f64::consts::PI;

use fsw_sim::analysis::linear::{self, Input, Output, StateSpace};
use fsw_sim::analysis::modes;
use fsw_sim::analysis::options::{BusMode, LinearOptions};
use fsw_sim::fsw::fsw_params::total_inertia_kg_m2;
use fsw_sim::input::failures::FailureSpec;
use nalgebra::Complex;
use vip_model::{Failure, FailureKind, Inputs, Plant, StrutModel, VipConfig};
use vip_tests::reference;

const STEP_S: f64 = 5e-4;

fn cases() -> [(&'static str, Vec<FailureSpec>); 3] {
    [
        ("nominal", vec![]),
        ("fractured:1", vec![FailureSpec::new(1, FailureKind::Fractured)]),
        ("stuck:1", vec![FailureSpec::new(1, FailureKind::Stuck)]),
    ]
}

fn linear_model(cfg: &VipConfig, failures: &[FailureSpec], bus: BusMode) -> StateSpace {
    linear::state_space(cfg, failures, &LinearOptions::new(StrutModel::Massless, bus)).unwrap()
}

fn linear_h(ss: &StateSpace, input: Input, output: Output, f_hz: f64) -> Complex<f64> {
    let (r, c) = (ss.output_index(output).unwrap(), ss.input_index(input).unwrap());
    ss.response(f_hz, &[r], &[c]).unwrap()[(0, 0)]
}

/// Sine dwell of the nonlinear plant: torque `A cos(w t)` about up x from rest, then the
/// first harmonic of the struts' torque on the bus about x over whole periods.
///
/// The cosine start leaves the free bodies (and a fractured strut's mechanism) with a
/// bounded, not a drifting, rigid-body motion; the platform modes' transient decays as
/// `exp(-zeta w t)` (4.5 Hz at 2.9 % damping: 1.2 s), so after 10 s it is 1e-4 of the
/// forced response. The amplitude (0.05 N m) keeps the mechanism's travel below 0.1 mm,
/// far from the end stops: the nonlinear plant stays in its linear range.
fn sine_dwell(cfg: &VipConfig, failures: &[FailureSpec], f_hz: f64) -> Complex<f64> {
    let amp = 0.05;
    let mut plant = Plant::new(cfg, StrutModel::Massless, STEP_S);
    for f in failures {
        plant.schedule(Failure::new(f.strut, f.kind, 0.0)).unwrap();
    }
    let w = 2.0 * PI * f_hz;
    let load = |t: f64| {
        let mut i = Inputs::default();
        i.torque_up_nm.x = amp * (w * t).cos();
        i
    };
    let settle = (10.0 / STEP_S) as usize;
    let measure = (2.0 / STEP_S) as usize; // 2 s: whole periods at 1, 10 and 100 Hz
    let mut acc = Complex::new(0.0, 0.0);
    for i in 0..settle + measure {
        let t = i as f64 * STEP_S;
        if i >= settle {
            let y = plant.evaluate(&load(t)).unwrap().bus_torque_nm.x;
            // First harmonic: y ~ Re(H A e^{jwt}), so H = (2 / (A N)) sum y e^{-jwt}.
            acc += Complex::new((w * t).cos(), -(w * t).sin()) * y;
        }
        plant.step_with(STEP_S, |t, _| load(t)).unwrap();
    }
    acc * (2.0 / (amp * measure as f64))
}

/// The nonlinear plant's sine-dwell transmissibility (up torque x to the bus torque x)
/// at 1, 10 and 100 Hz agrees with the linear model within 0.5 dB, for nominal, a
/// fractured and a stuck strut; the phase within 3 deg.
#[test]
fn val_sine_dwell_matches_linear() {
    let cfg = reference();
    for (name, failures) in cases() {
        let ss = linear_model(&cfg, &failures, BusMode::Free);
        for f in [1.0, 10.0, 100.0] {
            let lin = linear_h(&ss, Input::Torque(0), Output::BusTorque(0), f);
            let non = sine_dwell(&cfg, &failures, f);
            let d_db = 20.0 * (non.norm() / lin.norm()).log10();
            let d_deg = (non / lin).arg().to_degrees();
            println!(
                "{name:>12} {f:>5} Hz: linear {:8.3} dB, nonlinear {:8.3} dB ({d_db:+.4} dB, {d_deg:+.3} deg)",
                20.0 * lin.norm().log10(),
                20.0 * non.norm().log10()
            );
            assert!(d_db.abs() < 0.5, "{name} at {f} Hz: {d_db} dB apart");
            assert!(d_deg.abs() < 3.0, "{name} at {f} Hz: {d_deg} deg apart");
        }
    }
}

fn db(h: Complex<f64>) -> f64 {
    20.0 * h.norm().log10()
}

/// With the bus held, a static torque on the up platform reaches the bus whole: a
/// couple is the same about any point, so the low-frequency torque transmissibility
/// tends to 0 dB (checked at 1 mHz, 4000 times below the first mode: the quasi-static
/// error is (f / f_1)^2 ~ 1e-7).
#[test]
fn val_held_bus_transmits_static_torque_whole() {
    let cfg = reference();
    let ss = linear_model(&cfg, &[], BusMode::Fixed);
    for a in 0..3 {
        let g = db(linear_h(&ss, Input::Torque(a), Output::BusTorque(a), 1e-3));
        println!("held bus, axis {a}: {g:+.2e} dB");
        assert!(g.abs() < 1e-3, "axis {a}: {g} dB");
    }
}

/// With the bus free, at low frequency the two bodies turn together with
/// `alpha = I_tot^-1 tau` (about the system's centre of mass: the pure torque does not
/// move it). The struts then give the bus what turns it: `I_bus alpha` about its centre
/// of mass. So the torque transmissibility tends to `[I_bus I_tot^-1]_ii` (-0.72 dB about
/// x, -0.05 dB about z for the reference: the bus's share of the total inertia).
#[test]
fn val_free_bus_low_frequency_is_the_rigid_body_share() {
    let cfg = reference();
    let ss = linear_model(&cfg, &[], BusMode::Free);
    let share = cfg.bus.inertia_kg_m2 * total_inertia_kg_m2(&cfg).try_inverse().unwrap();
    for a in 0..3 {
        let h = linear_h(&ss, Input::Torque(a), Output::BusTorque(a), 1e-3);
        let want = 20.0 * share[(a, a)].log10();
        println!("free bus, axis {a}: {:.5} dB, rigid-body share {want:.5} dB", db(h));
        assert!((db(h) - want).abs() < 1e-3, "axis {a}: {} dB vs {want} dB", db(h));
    }
}

/// Above the highest mode the transmissibility of the nominal platform (and of one
/// with a fractured strut) rolls off at least 20 dB/decade: massless spring-damper
/// struts pass `|k + j w c| / (m w^2)`, between 40 and 20 dB/decade, tending to 20 from
/// the steep side. A stuck strut is a rigid link: above the modes the constraint passes
/// the force in the ratio of the masses it joins, so the transmissibility levels off
/// instead (within 3 dB/decade of flat), tens of dB above nominal: the vibration leak of
/// a stuck strut. Checked over the decade from 10 to 100 times the highest mode, for the
/// torque and the axial force, bus held and free.
#[test]
fn val_roll_off_above_the_highest_mode() {
    let cfg = reference();
    for (name, failures) in cases() {
        for bus in [BusMode::Fixed, BusMode::Free] {
            let ss = linear_model(&cfg, &failures, bus);
            let nominal = linear_model(&cfg, &[], bus);
            let m = modes::modes(&cfg, StrutModel::Massless, &failures, bus).unwrap();
            let f_max = m.modes.iter().map(|x| x.frequency_hz).fold(0.0, f64::max);
            for (input, output) in [(Input::Torque(0), Output::BusTorque(0)), (Input::Force(2), Output::BusForce(2))] {
                let hi = db(linear_h(&ss, input, output, 100.0 * f_max));
                let slope = hi - db(linear_h(&ss, input, output, 10.0 * f_max));
                println!("{name:>12} bus {:>5} {input:?}->{output:?}: highest mode {f_max:.2} Hz, {slope:.2} dB/decade", bus.name());
                if name.starts_with("stuck") {
                    let leak = hi - db(linear_h(&nominal, input, output, 100.0 * f_max));
                    assert!(slope.abs() < 3.0 && leak > 20.0, "{name}, bus {}: {slope} dB/decade, {leak} dB above nominal", bus.name());
                } else {
                    assert!(slope <= -20.0, "{name}, bus {}: {slope} dB/decade", bus.name());
                }
            }
        }
    }
}

/// The Bode diagram is the response: magnitude in dB and unwrapped phase, log-spaced
/// from `from` to `to`.
#[test]
fn bode_points_are_the_response() {
    let cfg = reference();
    let ss = linear_model(&cfg, &[], BusMode::Free);
    let freqs = linear::log_space(0.01, 1000.0, 50);
    assert_eq!(freqs.len(), 50);
    assert!((freqs[0] - 0.01).abs() < 1e-15 && (freqs[49] - 1000.0).abs() < 1e-9);
    let pts = linear::bode(&ss, Input::Torque(1), Output::BusTorque(1), &freqs).unwrap();
    for (p, &f) in pts.iter().zip(&freqs) {
        let h = linear_h(&ss, Input::Torque(1), Output::BusTorque(1), f);
        assert!((p.magnitude_db - db(h)).abs() < 1e-9);
        let d = (p.phase_deg - h.arg().to_degrees()).rem_euclid(360.0);
        assert!(!(1e-6..=360.0 - 1e-6).contains(&d), "phase {} vs {}", p.phase_deg, h.arg().to_degrees());
    }
    // The unwrapped phase does not depend on how many points are asked for.
    let coarse = linear::bode(&ss, Input::Torque(1), Output::BusTorque(1), &linear::log_space(0.01, 1000.0, 3)).unwrap();
    for (c, f) in [(&coarse[0], &pts[0]), (&coarse[2], &pts[49])] {
        assert!((c.phase_deg - f.phase_deg).abs() < 1e-9, "{} vs {}", c.phase_deg, f.phase_deg);
    }
    let mid = linear::bode(&ss, Input::Torque(1), Output::BusTorque(1), &[0.01, 10.0]).unwrap();
    let fine = linear::bode(&ss, Input::Torque(1), Output::BusTorque(1), &linear::log_space(0.01, 10.0, 2001)).unwrap();
    assert!((mid[1].phase_deg - fine[2000].phase_deg).abs() < 1e-9);
}

/// Channel names parse and print back; wrong ones are refused naming the name.
#[test]
fn channel_names_round_trip() {
    let cfg = reference();
    for s in ["force-x", "torque-z", "strut-6"] {
        assert_eq!(Input::parse(s, &cfg).unwrap().name(&cfg), s);
    }
    for s in ["bus-force-y", "bus-torque-x", "bus-attitude-z", "bus-rate-y", "strut-3-length", "strut-1-force"] {
        assert_eq!(Output::parse(s, &cfg).unwrap().name(&cfg), s);
    }
    for s in ["torque-w", "strut-7", "strut-0", "moment-x"] {
        let e = Input::parse(s, &cfg).unwrap_err();
        assert!(e.contains(s), "{e}");
    }
    for s in ["bus-torque", "strut-9-length", "strut-1-speed"] {
        let e = Output::parse(s, &cfg).unwrap_err();
        assert!(e.contains(s), "{e}");
    }
}

/// The strut outputs are the tangent of the nonlinear ones. On a six-strut platform with
/// the bus held the strut Jacobian is square and invertible, so a static actuator force
/// `u` in one strut leaves every strut force zero (no other wrench balances the platform):
/// that strut extends by exactly `u / k` and the others not at all. A stuck strut's
/// length responds to nothing.
#[test]
fn strut_channels_behave() {
    let cfg = reference();
    let ss = linear_model(&cfg, &[], BusMode::Fixed);
    let k = cfg.struts[0].params.stiffness_n_m;
    for j in 0..cfg.n_struts() {
        let h = linear_h(&ss, Input::Strut(0), Output::StrutLength(j), 1e-3);
        let want = if j == 0 { 1.0 / k } else { 0.0 };
        // The real part is the static compliance; the imaginary part is the damper's
        // `w c / k^2`, 1e-10 m/N at 1 mHz.
        assert!((h.re - want).abs() < 1e-6 / k && h.im.abs() < 1e-9, "strut {}: {h} m/N, want {want}", j + 1);
        let f = linear_h(&ss, Input::Strut(0), Output::StrutForce(j), 1e-3);
        assert!(f.norm() < 1e-5, "strut {} force {f} N/N", j + 1);
    }
    let stuck = linear_model(&cfg, &[FailureSpec::new(1, FailureKind::Stuck)], BusMode::Fixed);
    for input in [Input::Torque(0), Input::Force(2), Input::Strut(1)] {
        let h = linear_h(&stuck, input, Output::StrutLength(0), 1.0);
        assert!(h.norm() < 1e-9, "{input:?}: {h}");
    }
}
