//! The fault-aware controller in the closed loop (plant, CMGs, sensors, noise and rotor
//! imbalance on): detection of every single-strut failure, what it keeps of the
//! attitude after reconfiguration, and no false alarms.

use fsw_sim::input::scenario::{ControllerKind, Scenario, load_scenario};
use fsw_sim::run::{self, Prepared, summary::Summary};
use vip_model::{Failure, FailureKind};
use vip_tests::workspace_root;

fn scenario(name: &str) -> Scenario {
    load_scenario(&workspace_root().join("scenarios").join(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// An onset not aligned with any tick of the 1 kHz monitor or the 100 Hz attitude loop.
const ONSET_S: f64 = 20.0123;

fn run(base: &Scenario, controller: ControllerKind, failure: Option<(u8, FailureKind)>) -> Summary {
    let mut scn = base.clone();
    scn.controller = controller;
    scn.failures = failure.map(|(strut, kind)| Failure::new(strut, kind, ONSET_S)).into_iter().collect();
    run::run(&Prepared::new(scn.clone()).unwrap(), None, |_| {}).unwrap().summary
}

/// Every single-strut failure of the six- and the eight-strut platform, 120 s with the
/// failure at 20.0123 s: the strut and kind identified within 20 ms, nothing else
/// flagged; then
/// - six struts, fractured: no end-stop contact after the detection, the lost axis
///   reported, the two controllable axes within twice the nominal pointing error, the
///   error about the lost axis bounded (below 0.1 deg: it drifts with the momentum the
///   satellite had along it, `docs/fault-aware.md`);
/// - stuck (six or eight struts) and fractured (eight): stable, pointing within twice
///   nominal.
///
/// "Nominal" is the fault-aware controller's own run without a failure (dither on).
#[test]
fn val_every_single_failure_is_handled() {
    let mut problems = Vec::new();
    for (file, n) in [("nominal.toml", 6u8), ("octostrut-fractured-strut-1.toml", 8)] {
        let base = scenario(file);
        let nominal = run(&base, ControllerKind::FaultAware, None);
        assert!(nominal.figures.stable && nominal.faults.false_alarms.is_empty(), "{file}: nominal {:?}", nominal.verdict);
        let p_nom = nominal.figures.pointing_error_rms_deg;
        println!("{file}: nominal pointing RMS {p_nom:.5} deg");
        for kind in [FailureKind::Fractured, FailureKind::Stuck] {
            for strut in 1..=n {
                let s = run(&base, ControllerKind::FaultAware, Some((strut, kind)));
                let label = format!("{file} strut {strut} {}", kind.name());
                let det = s.faults.detections.first();
                let latency = det.map_or(f64::INFINITY, |d| d.latency_ms);
                let c = s.faults.end_stop_contacts;
                println!(
                    "{label:>45}: detected in {latency:.1} ms, false alarms {}, contacts after detection {}, pointing {:.5} \
                     (controllable {:.5}) deg, lost axis max {:.4} deg, stable {}",
                    s.faults.false_alarms.len(),
                    c.after_detection,
                    s.figures.pointing_error_rms_deg,
                    s.faults.controllable_pointing_error_rms_deg,
                    s.faults.lost_axis_error_max_deg,
                    s.figures.stable
                );
                let identified = s.faults.detections.len() == 1 && det.is_some_and(|d| d.strut == strut && d.kind == kind.name());
                if !identified || latency > 20.0 || !s.faults.false_alarms.is_empty() {
                    problems.push(format!("{label}: detections {:?}, false alarms {:?}", s.faults.detections, s.faults.false_alarms));
                }
                if n == 6 && kind == FailureKind::Fractured {
                    let ok = c.after_detection == 0
                        && s.faults.lost_axes.len() == 1
                        && s.faults.controllable_pointing_error_rms_deg <= 2.0 * p_nom
                        && s.faults.lost_axis_error_max_deg < 0.1;
                    if !ok {
                        problems.push(format!("{label}: degraded mode {:?}", s.faults));
                    }
                } else if !(s.figures.stable && s.figures.pointing_error_rms_deg <= 2.0 * p_nom && s.faults.lost_axes.is_empty()) {
                    problems.push(format!("{label}: {}", s.verdict));
                }
            }
        }
    }
    assert!(problems.is_empty(), "{problems:#?}");
}

/// The baseline in the fractured slew scenario (strut 1 fractures at 5 s, during the
/// initial transient), for comparison: with a captive fracture (`fractured-captive`, the
/// broken strut's stops kept) it rides the end stops (the contacts are what hold its
/// attitude, `docs/analysis.md`); with the paper's fracture (the scenario as shipped, no
/// stops) it does not stabilise the attitude at all. The fault-aware controller never
/// touches the stops after its detection, and pays with the drift about the lost axis
/// that the momentum at the failure leaves (`docs/fault-aware.md`): the error about the
/// lost axis passes its bound and the run ends in safe mode (its behaviour there is
/// checked in `val_fsw_services.rs`).
#[test]
fn val_baseline_rides_the_end_stops_fault_aware_does_not() {
    let base = scenario("fractured-strut-1-slew.toml");
    let mut aware = base.clone();
    aware.controller = ControllerKind::FaultAware;
    let paper = run::run(&Prepared::new(base.clone()).unwrap(), None, |_| {}).unwrap().summary;
    assert!(!paper.figures.stable, "the baseline with the paper's fracture: {}", paper.verdict);
    let mut captive = base.clone();
    captive.failures[0].kind = FailureKind::FracturedCaptive;
    let baseline = run::run(&Prepared::new(captive).unwrap(), None, |_| {}).unwrap().summary;
    assert!(baseline.figures.stable, "the baseline on the captive strut's stops: {}", baseline.verdict);
    let aware = run::run(&Prepared::new(aware.clone()).unwrap(), None, |_| {}).unwrap().summary;
    println!(
        "baseline contacts {:?}, fault-aware {:?}, fault-aware controllable pointing {:.5} deg, lost axis max {:.3} deg",
        baseline.faults.end_stop_contacts,
        aware.faults.end_stop_contacts,
        aware.faults.controllable_pointing_error_rms_deg,
        aware.faults.lost_axis_error_max_deg
    );
    assert!(baseline.faults.end_stop_contacts.count > 0 && baseline.faults.detections.is_empty());
    assert_eq!(aware.faults.end_stop_contacts.after_detection, 0);
    let modes: Vec<&str> = aware.mode_history.iter().map(|m| m.mode.as_str()).collect();
    assert_eq!(modes, ["standby", "nominal", "degraded", "safe"], "the fault-aware run ends in safe mode");
}

/// One hour of the nominal scenario with noise and imbalance under the fault-aware
/// controller: no false alarm. About 20 s in release mode (`.ci/run` runs it).
#[test]
#[ignore = "one simulated hour: run with --ignored in release mode"]
fn val_no_false_alarm_in_one_hour() {
    let mut scn = scenario("nominal.toml");
    scn.controller = ControllerKind::FaultAware;
    scn.duration_s = 3600.0;
    let started = std::time::Instant::now();
    let s = run::run(&Prepared::new(scn.clone()).unwrap(), None, |_| {}).unwrap().summary;
    println!("one hour in {:.1} s: false alarms {:?}, stable {}", started.elapsed().as_secs_f64(), s.faults.false_alarms, s.figures.stable);
    assert!(s.faults.false_alarms.is_empty() && s.faults.detections.is_empty());
    assert!(s.figures.stable);
}

/// The fault-aware controller in `f32` (the onboard build) on the closed loop of the
/// fractured-strut scenario, against the same in `f64`: neither touches the end stops, and
/// the bus attitude error of the two runs stays within 1e-5 deg of each other over the
/// whole run (measured: 1.3e-7 deg; the f32 rounding of the commands, relative 1e-7,
/// moves the heavy bus by next to nothing; the bound leaves a factor of 75).
#[test]
fn val_f32_flight_software_tracks_f64() {
    use fsw_sim::fsw::fault_params::fault_aware_params;
    use fsw_sim::link::FswLink;
    use fsw_sim::run::Row;
    use nalgebra::UnitQuaternion;
    use vip_fsw::{ActuatorCommand, FaultAwareController, SensorFrame};

    struct F32Link(FaultAwareController<f32, 64>, UnitQuaternion<f64>);
    impl FswLink for F32Link {
        fn exchange(&mut self, f: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>> {
            if *target != self.1 {
                self.1 = *target;
                self.0.set_target(nalgebra::convert(*target));
            }
            let g = |x: [f64; 3]| x.map(|v| v as f32);
            let s = SensorFrame::<f32> {
                tick: f.tick,
                time_s: f.time_s as f32,
                star_q_inertial_from_bus: f.star_q_inertial_from_bus.map(|v| v as f32),
                star_fresh: f.star_fresh,
                omega_bus_rad_s: g(f.omega_bus_rad_s),
                bus_gyro_fresh: f.bus_gyro_fresh,
                omega_up_rad_s: g(f.omega_up_rad_s),
                up_gyro_fresh: f.up_gyro_fresh,
                strut_length_m: f.strut_length_m.map(|v| v as f32),
                strut_force_n: f.strut_force_n.map(|v| v as f32),
                n_struts: f.n_struts,
                struts_fresh: f.struts_fresh,
                gimbal_angle_rad: f.gimbal_angle_rad.map(|v| v as f32),
                gimbal_rate_rad_s: f.gimbal_rate_rad_s.map(|v| v as f32),
            };
            let c = self.0.step(&s);
            Ok(ActuatorCommand {
                tick: c.tick,
                gimbal_rate_cmd_rad_s: c.gimbal_rate_cmd_rad_s.map(f64::from),
                strut_force_cmd_n: c.strut_force_cmd_n.map(f64::from),
                mode: c.mode,
                torque_cmd_up_nm: c.torque_cmd_up_nm.map(f64::from),
                singularity_measure: f64::from(c.singularity_measure),
            })
        }
    }

    let mut scn = scenario("fractured-strut-1.toml");
    scn.controller = ControllerKind::FaultAware;
    let (mut a, mut b) = (Vec::<Row>::new(), Vec::<Row>::new());
    let s64 = run::run(&Prepared::new(scn.clone()).unwrap(), Some(&mut a), |_| {}).unwrap().summary;
    let p = fault_aware_params::<f32>(&scn.config, scn.fault_aware.dither_n).unwrap();
    let mut link = F32Link(FaultAwareController::new(&p).unwrap(), UnitQuaternion::identity());
    let s32 = run::run_with(&Prepared::new(scn.clone()).unwrap(), Some(&mut b), &mut link, |_| {}).unwrap().summary;
    assert!(a.len() == b.len() && a.len() > 1000, "{} and {} rows", a.len(), b.len());
    let mut worst: f64 = 0.0;
    for (x, y) in a.iter().zip(&b) {
        for (ex, ey) in x.att_err_deg.iter().zip(&y.att_err_deg) {
            worst = worst.max((ex - ey).abs());
        }
    }
    println!(
        "f32 vs f64: attitude error differs by {worst:.2e} deg at most; pointing {:.5} vs {:.5} deg",
        s32.figures.pointing_error_rms_deg, s64.figures.pointing_error_rms_deg
    );
    assert!(worst < 1e-5, "{worst} deg");
    // This link carries no telemetry, so the f32 run has no detections to count: compare
    // what the plant saw instead, no contact at all in either run.
    assert_eq!(s32.faults.end_stop_contacts.count, 0);
    assert_eq!(s64.faults.end_stop_contacts.count, 0);
    assert_eq!(s64.faults.detections.len(), 1);
}

/// The slews of `nominal-slew.toml` (3 deg about each axis) with the fault-aware
/// controller and the sensor error models: the strut forces reach some 80 N, and the
/// load cells' and encoders' scale-factor errors (1000 and 500 ppm 1-sigma) leave a
/// residual proportional to them. The monitor allows for it (`FdiParams::scale_error`):
/// no false alarm. (Measured before the allowance existed: this run flagged struts 3 and
/// 6 as stuck, 0.35 s and 0.38 s into the first slew.)
#[test]
fn val_no_false_alarm_in_a_slew_with_scale_factor_errors() {
    let base = scenario("nominal-slew.toml");
    let s = run(&base, ControllerKind::FaultAware, None);
    println!("nominal slew, fault-aware: false alarms {:?}, pointing {:.5} deg", s.faults.false_alarms, s.figures.pointing_error_rms_deg);
    assert!(s.figures.stable);
    assert!(s.faults.false_alarms.is_empty(), "{:?}", s.faults.false_alarms);
}

/// The strut sensors' faults in the closed loop, every kind on a load cell and on a length
/// encoder (strut 3; fault-aware controller, the reference platform in hold with noise and
/// imbalance, seed 1, onset 2.0123 s, 8 s), and a damping loss: each case is isolated as
/// that sensor's fault with the finding the table of `docs/fdi.md` gives, within its
/// bound ([`Bound`], derived from the monitor's windows), or left alone where the
/// physics says so; in every case no strut is blamed, no other unit is, and no axis is
/// given up.
mod strut_sensors {
    use super::*;
    use fsw_sim::fsw::fdi_params::fdi_params;
    use vip_fsw::FdiParams;
    use vip_model::sensors::{SensorFault, SensorFaultKind, SensorId};

    const ONSET_S: f64 = 2.0123;
    const END_S: f64 = 8.0;

    fn run_case(sensor: Option<SensorFault>, failure: Option<Failure>) -> Summary {
        let mut scn = scenario("nominal-fault-aware.toml");
        scn.controller = ControllerKind::FaultAware;
        scn.duration_s = END_S;
        scn.sensor_faults = sensor.into_iter().collect();
        scn.failures = failure.into_iter().collect();
        run::run(&Prepared::new(scn).unwrap(), None, |_| {}).unwrap().summary
    }

    /// The latency bound of a case, from the monitor's parameters `p` (ticks at 1 kHz).
    /// `chain` = first sample, a weak first residual, the fit's lag, the debounce and one
    /// isolation round (`1 + 1 + 2 + (D - 1) + K = 12`, module docs of `vip_fsw::fdi`).
    #[derive(Debug, Clone, Copy)]
    enum Bound {
        /// An invalid reading (a dropout's NaN, a dead encoder's zero out of range): its
        /// first sample, 2 ticks.
        FirstSample,
        /// Exact repeats: the flatline count plus `chain`.
        Flatline,
        /// A constant offset: `chain`, up to two more rounds (the first may still hold the
        /// onset's transient), then the slow window `N`.
        Offset,
        /// A drift of `v` (N/s through the load cell, or m/s times `k` through the encoder):
        /// detected once the energy test passes, `W r^2 / sigma_j^2 > E_thr`, with `sigma_j`
        /// the residual's noise and the law's tolerance at the strut's preload stretch,
        /// `sigma_j^2 = sigma_r^2 + (dk p_max)^2` (the spring carries the preload, `k dl =
        /// p`): `t_d = sqrt(E_thr / W) sigma_j / v`; then as `Offset`.
        Ramp,
        /// Noise or spikes: one second. Spikes arrive at 2 % of the samples (20 a second)
        /// and the finding needs at most four rounds of them (the count of three single
        /// spikes, or `max_inconclusive_rounds + 1` rounds); four or more in a second fail
        /// to arrive with probability `e^-20 (1 + 20 + 200 + 1333) = 3.2e-6`. Noise of these
        /// sizes trips every window (measured: each detection follows the clear before it
        /// within 30 ms), so the four rounds take a few tens of ms (measured 52 and 86 ms);
        /// the second leaves a factor of eleven.
        Rounds,
    }

    struct Case {
        sensor: &'static str,
        kind: SensorFaultKind,
        value: f64,
        duration_s: f64,
        /// The finding expected (`SensorFinding::name`).
        finding: &'static str,
        bound: Bound,
    }

    const fn case(sensor: &'static str, kind: SensorFaultKind, value: f64, duration_s: f64, finding: &'static str, bound: Bound) -> Case {
        Case { sensor, kind, value, duration_s, finding, bound }
    }

    use Bound::*;
    use SensorFaultKind::*;

    /// Every kind on both strut sensor classes; noise `x30` is 0.3 N on the load cell and
    /// 3 um on the encoder; spikes 3 N and 30 um (values inside the sensor-faults campaign's
    /// ranges, the encoder's spike 300 sigma as the load cell's).
    const CASES: [Case; 14] = [
        case("load-cell-3", Dead, 0.0, 0.0, "dead", Flatline),
        case("load-cell-3", Frozen, 0.0, 0.0, "frozen", Flatline),
        case("load-cell-3", Bias, 0.5, 0.0, "bias", Offset),
        case("load-cell-3", Drift, 0.5, 0.0, "drift", Ramp),
        case("load-cell-3", Noisy, 30.0, 0.0, "noisy", Rounds),
        case("load-cell-3", Dropout, 0.0, 0.2, "invalid", FirstSample),
        case("load-cell-3", Spikes, 3.0, 0.0, "spikes", Rounds),
        case("length-3", Dead, 0.0, 0.0, "dead", FirstSample),
        case("length-3", Frozen, 0.0, 0.0, "frozen", Flatline),
        case("length-3", Bias, 5e-6, 0.0, "bias", Offset),
        case("length-3", Drift, 5e-6, 0.0, "drift", Ramp),
        case("length-3", Noisy, 30.0, 0.0, "noisy", Rounds),
        case("length-3", Dropout, 0.0, 0.2, "invalid", FirstSample),
        case("length-3", Spikes, 30e-6, 0.0, "spikes", Rounds),
    ];

    fn bound_s(c: &Case, p: &FdiParams<f64>) -> f64 {
        let chain = (1 + 1 + 2 + (p.debounce_ticks as usize - 1) + p.isolation_window_ticks) as f64;
        let k = p.isolation_window_ticks as f64;
        let n = f64::from(p.isolation.slow_window_ticks);
        let dt = 1.0 / p.sample_rate_hz;
        let ticks = match c.bound {
            FirstSample => 2.0,
            Flatline => f64::from(p.isolation.flatline_force_ticks.max(p.isolation.flatline_length_ticks)) + chain,
            Offset => chain + 2.0 * k + n,
            Ramp => {
                let p_max = p.preload.pattern_n.iter().fold(0.0f64, |a, x| a.max(x.abs())) * (1.0 + p.preload.depth);
                let sigma_j = (p.residual_sigma_n(2).powi(2) + (p.stiffness_tolerance * p_max).powi(2)).sqrt();
                let v = if c.sensor.starts_with("length") { c.value * p.struts[2].stiffness_n_m } else { c.value };
                let t_d = (p.energy_threshold / p.residual_window_ticks as f64).sqrt() * sigma_j / v;
                t_d / dt + chain + 2.0 * k + n
            }
            Rounds => 1.0 / dt,
        };
        ticks * dt
    }

    /// No strut blamed, no other unit, no axis given up. (8 s from the 0.5 deg initial
    /// error is too short for the summary's settling verdict; the isolation is what is judged.)
    fn quiet_elsewhere(label: &str, s: &Summary, own: Option<&str>) -> Result<(), String> {
        let f = &s.faults;
        if !(f.detections.is_empty() && f.false_alarms.is_empty()) {
            return Err(format!("{label}: strut alarms {:?} {:?}", f.detections, f.false_alarms));
        }
        if !f.unit_false_alarms.is_empty() || f.sensor_detections.iter().any(|d| Some(d.sensor.as_str()) != own) {
            return Err(format!("{label}: other units blamed {:?} {:?}", f.unit_false_alarms, f.sensor_detections));
        }
        if !f.lost_axes.is_empty() {
            return Err(format!("{label}: an axis given up {:?}", f.lost_axes));
        }
        Ok(())
    }

    fn check(c: &Case, p: &FdiParams<f64>) -> Result<(), String> {
        let sensor = SensorId::parse(c.sensor).unwrap();
        let fault = SensorFault { sensor, kind: c.kind, at_s: ONSET_S, value: c.value, duration_s: c.duration_s };
        let s = run_case(Some(fault), None);
        let label = format!("{} {}", c.sensor, c.kind.name());
        let det = s.faults.sensor_detections.iter().find(|d| d.sensor == c.sensor);
        let bound = bound_s(c, p);
        println!(
            "{label:>22}: {:?} after {:.1} ms (bound {:.1} ms)",
            det.map(|d| d.kind.as_str()),
            det.map_or(f64::NAN, |d| (d.detected_s - ONSET_S) * 1e3),
            bound * 1e3
        );
        quiet_elsewhere(&label, &s, Some(c.sensor))?;
        let Some(d) = det else { return Err(format!("{label}: not isolated")) };
        if d.kind != c.finding {
            return Err(format!("{label}: isolated as {}, not {}", d.kind, c.finding));
        }
        if d.detected_s - ONSET_S > bound {
            return Err(format!("{label}: after {:.4} s, bound {bound:.4} s", d.detected_s - ONSET_S));
        }
        Ok(())
    }

    #[test]
    fn val_strut_sensor_faults_are_isolated() {
        let scn = scenario("nominal-fault-aware.toml");
        let p = fdi_params::<f64>(&scn.config, scn.fault_aware.dither_n);
        let failed: Vec<String> = CASES.iter().filter_map(|c| check(c, &p).err()).collect();
        assert!(failed.is_empty(), "{failed:#?}");
    }

    /// Damping loss in hold: the residual it leaves is `-phi c l'`, and the strut moves at
    /// `l' ~ p' / k` under the preload's modulation (0.94 N/s at most, 9.4e-6 m/s), at the
    /// dither and at the rotors' line (together about 2e-3 N through `c`), against
    /// `sigma_r = 0.0126 N` a sample: no detection test sees it, and nothing is blamed, no
    /// axis given up (`docs/fdi.md`: what a slow regression on `l'` would need). Also the
    /// nominal run: nothing at all.
    #[test]
    fn val_damping_loss_in_hold_is_quiet() {
        for (label, failure) in
            [("damping loss 90 %", Some(Failure::degraded(3, FailureKind::DampingLoss, ONSET_S, 0.9, None))), ("nominal", None)]
        {
            let s = run_case(None, failure);
            println!("{label}: detections {:?}, sensors {:?}", s.faults.detections, s.faults.sensor_detections);
            quiet_elsewhere(label, &s, None).unwrap();
        }
    }

    /// The passive-law losses in the same hold: a lost actuator within 20 ms (the
    /// detection chain plus an isolation round, as fractured and stuck), a stiffness loss
    /// of 50 % within the `Offset` bound of the sensor matrix; nothing else blamed.
    #[test]
    fn val_passive_law_losses_in_hold() {
        let scn = scenario("nominal-fault-aware.toml");
        let p = fdi_params::<f64>(&scn.config, scn.fault_aware.dither_n);
        let slow_s = (12.0 + 2.0 * p.isolation_window_ticks as f64 + f64::from(p.isolation.slow_window_ticks)) / p.sample_rate_hz;
        for (failure, bound_s) in [
            (Failure::new(3, FailureKind::ActuatorLost, ONSET_S), 0.020),
            (Failure::degraded(3, FailureKind::StiffnessLoss, ONSET_S, 0.5, None), slow_s),
        ] {
            let s = run_case(None, Some(failure));
            let label = failure.kind.name();
            println!("{label}: detections {:?}, false alarms {:?}", s.faults.detections, s.faults.false_alarms);
            let ok = s.faults.detections.len() == 1
                && s.faults.detections[0].strut == 3
                && s.faults.detections[0].kind == label
                && s.faults.detections[0].latency_ms <= bound_s * 1e3
                && s.faults.false_alarms.is_empty()
                && s.faults.sensor_detections.is_empty()
                && s.faults.unit_false_alarms.is_empty();
            assert!(ok, "{label}: {:?}", s.faults);
        }
    }
}
