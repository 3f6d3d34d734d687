//! Validation of the strut FDI against the plant model: `vip_model::Plant` with the CMG
//! cluster (gimbals held still, rotor imbalance on) and the seeded sensor suite (noise
//! on), sampled into `SensorFrame`s at the 1 kHz base tick as the closed-loop simulator
//! does, the FDI stepped on every frame with the actuator force acting at the sample.
//!
//! Expected results come from the requirement, not from this implementation: every
//! single-strut failure (6 x 2 on the reference platform, 8 x 2 on the octostrut) is
//! isolated, with the right strut and kind, within 20 ms of an onset that falls between
//! ticks (0.5123 s), and no other strut is flagged; a nominal run raises no event.
//!
//! `cargo test --release -p vip-tests --test val_fdi -- --nocapture` prints the latencies;
//! `-- --ignored` adds the one-hour nominal run.

use std::time::Instant;

use fsw_sim::run::sensor_frame;
use nalgebra::RealField;
use vip_fsw::SensorFrame;
use vip_fsw::consts::{EVENT_LOG_CAPACITY, MAX_STRUTS};
use vip_fsw::events::{Event, EventCode, EventLog};
use vip_fsw::fdi::{FdiParams, StrutDecision, StrutFdi};
use vip_model::cmg::{CmgCluster, CmgState};
use vip_model::sensors::SensorSuite;
use vip_model::{Failure, FailureKind, Inputs, Plant, StrutModel, VipConfig};

const H: f64 = 0.0005;
const ONSET_S: f64 = 0.5123;
const LATENCY_LIMIT_S: f64 = 0.020;

/// What a run saw.
struct Outcome {
    events: Vec<Event<f64>>,
    decisions: [StrutDecision; MAX_STRUTS],
    isolated_tick: [Option<u64>; MAX_STRUTS],
    /// Largest energy and |matched| statistics of any strut before any detection.
    max_energy: f64,
    max_matched: f64,
    /// Bus rate, bus frame, rad/s, at each tick (for the dither's cost).
    bus_rate: Vec<[f64; 3]>,
}

/// Runs `cfg` for `duration_s` with `failure`, noise and imbalance on, gimbals at rest,
/// the FDI's dither of `dither_n` through the strut actuators.
fn run(cfg: &VipConfig, failure: Option<Failure>, duration_s: f64, dither_n: f64, seed: u64, keep_rates: bool) -> Outcome {
    let params: FdiParams<f64> = fsw_sim::fsw::fdi_params::fdi_params(cfg, dither_n);
    run_with(cfg, &params, failure, duration_s, seed, keep_rates)
}

fn run_with(cfg: &VipConfig, params: &FdiParams<f64>, failure: Option<Failure>, duration_s: f64, seed: u64, keep: bool) -> Outcome {
    let mut plant = Plant::new(cfg, StrutModel::Massless, H);
    if let Some(f) = failure {
        plant.schedule(f).expect("failure schedules");
    }
    let cluster = CmgCluster::new(&cfg.cmg, true);
    let mut gimbals = CmgState::default();
    let mut sensors = SensorSuite::new(&cfg.sensors, seed, true).expect("sensors");
    let mut fdi = StrutFdi::new(params).expect("valid FDI parameters");
    let mut log = EventLog::<f64, EVENT_LOG_CAPACITY>::new();
    let mut out = Outcome {
        events: Vec::new(),
        decisions: [StrutDecision::Healthy; MAX_STRUTS],
        isolated_tick: [None; MAX_STRUTS],
        max_energy: 0.0,
        max_matched: 0.0,
        bus_rate: Vec::new(),
    };
    let per_tick = (1.0 / (cfg.controller.fdi_rate_hz * H)).round() as u64;
    let ticks = (duration_s * cfg.controller.fdi_rate_hz).round() as u64;
    let mut drained = [Event::blank(); EVENT_LOG_CAPACITY];
    let rest = [0.0; 4];
    for tick in 0..=ticks {
        let t = tick as f64 * cfg.controller.fdi_rate_hz.recip();
        // The dither command of this tick acts from this instant to the next (zero-order hold).
        let u = fdi.excitation_command(tick);
        let (force_up_n, torque_up_nm) = cluster.loads_up(&cluster.rotor_phasors(t), &gimbals, &[0.0; 4], &plant.state().up);
        let inputs = Inputs { force_up_n, torque_up_nm, strut_actuator_n: u, ..Inputs::default() };
        let eval = plant.evaluate(&inputs).expect("evaluates");
        let m = sensors.sample(tick, t, plant.state(), &eval, &gimbals);
        let m = sensor_frame(m);
        fdi.step(&m, &u, &mut log);
        let n = log.drain(&mut drained);
        out.events.extend_from_slice(&drained[..n]);
        if out.events.is_empty() {
            for i in 0..cfg.n_struts() {
                let r = fdi.report(i).expect("strut");
                out.max_energy = out.max_energy.max(r.energy);
                out.max_matched = out.max_matched.max(r.matched.abs());
            }
        }
        if keep {
            out.bus_rate.push(plant.state().bus.omega_rad_s.into());
        }
        if tick == ticks {
            break;
        }
        for _ in 0..per_tick {
            plant
                .step_coupled(H, &mut gimbals, |t, x, g| {
                    let (force_up_n, torque_up_nm) = cluster.loads_up(&cluster.rotor_phasors(t), g, &[0.0; 4], &x.up);
                    (Inputs { force_up_n, torque_up_nm, strut_actuator_n: u, ..Inputs::default() }, cluster.rate(g, &rest))
                })
                .expect("steps");
        }
    }
    out.decisions = fdi.decisions();
    for (i, slot) in out.isolated_tick.iter_mut().enumerate().take(cfg.n_struts()) {
        *slot = fdi.report(i).and_then(|r| r.isolated_tick);
    }
    out
}

fn expected(kind: FailureKind) -> StrutDecision {
    match kind {
        FailureKind::Fractured | FailureKind::FracturedCaptive => StrutDecision::Fractured,
        FailureKind::Stuck => StrutDecision::Stuck,
        other => panic!("the FDI has no name for {other} (issue 13)"),
    }
}

/// Every single-strut failure of `cfg`: strut and kind isolated within 20 ms, nothing
/// else flagged. Returns the worst latency per kind, s.
fn every_single_failure(name: &str, cfg: &VipConfig, dither_n: f64) -> [f64; 2] {
    let mut worst = [0.0f64; 2];
    let mut failures = Vec::new();
    for (k, kind) in [FailureKind::Fractured, FailureKind::Stuck].into_iter().enumerate() {
        for strut in 1..=cfg.n_struts() as u8 {
            let o = run(cfg, Some(Failure::new(strut, kind, ONSET_S)), ONSET_S + 0.05, dither_n, 7 + u64::from(strut), false);
            let i = usize::from(strut - 1);
            let latency = o.isolated_tick[i].map(|t| t as f64 * 1e-3 - ONSET_S);
            let others: Vec<usize> = (0..cfg.n_struts()).filter(|&j| j != i && o.decisions[j] != StrutDecision::Healthy).collect();
            let early = o.events.iter().any(|e| (e.tick as f64) * 1e-3 < ONSET_S);
            println!(
                "{name} {:>9} strut {strut}: decision {:?}, latency {}, others flagged {others:?}, events {}",
                kind.name(),
                o.decisions[i],
                latency.map_or("-".into(), |l| format!("{:.1} ms", l * 1e3)),
                o.events.len()
            );
            let ok =
                o.decisions[i] == expected(kind) && latency.is_some_and(|l| l > 0.0 && l <= LATENCY_LIMIT_S) && others.is_empty() && !early;
            if !ok {
                failures.push(format!("{} strut {strut}", kind.name()));
            }
            worst[k] = worst[k].max(latency.unwrap_or(f64::INFINITY));
        }
    }
    println!("{name}: worst latency fractured {:.1} ms, stuck {:.1} ms", worst[0] * 1e3, worst[1] * 1e3);
    assert!(failures.is_empty(), "{name}: not isolated correctly within 20 ms: {failures:?}");
    worst
}

#[test]
fn val_every_single_failure_reference() {
    every_single_failure("reference", &vip_tests::reference(), fsw_sim::fsw::fdi_params::SUGGESTED_DITHER_AMPLITUDE_N);
}

#[test]
fn val_every_single_failure_octostrut() {
    every_single_failure("octostrut", &vip_tests::octostrut(), fsw_sim::fsw::fdi_params::SUGGESTED_DITHER_AMPLITUDE_N);
}

fn nominal(name: &str, cfg: &VipConfig, duration_s: f64, dither_n: f64) {
    let started = Instant::now();
    let o = run(cfg, None, duration_s, dither_n, 42, false);
    let p: FdiParams<f64> = fsw_sim::fsw::fdi_params::fdi_params(cfg, dither_n);
    println!(
        "{name}, {duration_s} s nominal, dither {dither_n} N: {} events, max energy {:.1} (threshold {:.1}), max |z| {:.2} (threshold {:.2}), {:.1} s wall",
        o.events.len(),
        o.max_energy,
        p.energy_threshold,
        o.max_matched,
        p.matched_threshold,
        started.elapsed().as_secs_f64()
    );
    for e in &o.events {
        println!("  {}", fsw_sim::fsw::fdi_params::EventText { event: e, base_rate_hz: 1000.0 });
    }
    assert!(o.events.is_empty(), "{name}: false alarms in a nominal run");
    assert_eq!(o.decisions, [StrutDecision::Healthy; MAX_STRUTS]);
}

#[test]
fn val_no_false_alarm_60_s() {
    for (name, cfg) in [("reference", vip_tests::reference()), ("octostrut", vip_tests::octostrut())] {
        nominal(name, &cfg, 60.0, fsw_sim::fsw::fdi_params::SUGGESTED_DITHER_AMPLITUDE_N);
        nominal(name, &cfg, 60.0, 0.0);
    }
}

/// One hour, both configurations, with and without dither (release mode, about a
/// minute per configuration and dither setting).
#[test]
#[ignore]
fn val_no_false_alarm_one_hour() {
    for (name, cfg) in [("reference", vip_tests::reference()), ("octostrut", vip_tests::octostrut())] {
        nominal(name, &cfg, 3600.0, fsw_sim::fsw::fdi_params::SUGGESTED_DITHER_AMPLITUDE_N);
        nominal(name, &cfg, 3600.0, 0.0);
    }
}

/// Without dither on a quiet platform (gimbals still, only the rotor imbalance) a
/// failed strut carries almost no signal: this records what a passive detector sees.
/// Not a requirement; it documents why the dither exists.
#[test]
fn passive_detector_on_a_quiet_platform() {
    let cfg = vip_tests::reference();
    for kind in [FailureKind::Fractured, FailureKind::Stuck] {
        let o = run(&cfg, Some(Failure::new(1, kind, ONSET_S)), ONSET_S + 0.5, 0.0, 3, false);
        println!("no dither, strut 1 {}: decision {:?} after 500 ms, events {}", kind.name(), o.decisions[0], o.events.len());
        assert!(o.decisions.iter().enumerate().all(|(j, d)| j == 0 || *d == StrutDecision::Healthy), "no other strut flagged");
    }
}

/// The dither's cost: bus rate jitter at the dither frequency, from the plant.
#[test]
fn dither_cost_bus_rate_jitter() {
    let cfg = vip_tests::reference();
    let rms = |a: f64| {
        let o = run(&cfg, None, 2.0, a, 11, true);
        // The last second, mean removed, each axis.
        let tail = &o.bus_rate[o.bus_rate.len() / 2..];
        let mut worst = 0.0f64;
        for axis in 0..3 {
            let mean = tail.iter().map(|w| w[axis]).sum::<f64>() / tail.len() as f64;
            let var = tail.iter().map(|w| (w[axis] - mean).powi(2)).sum::<f64>() / tail.len() as f64;
            worst = worst.max(var.sqrt());
        }
        worst
    };
    let (off, on) = (rms(0.0), rms(fsw_sim::fsw::fdi_params::SUGGESTED_DITHER_AMPLITUDE_N));
    println!("bus rate jitter (rms, worst axis, 1..2 s): no dither {off:.3e} rad/s, dither {on:.3e} rad/s");
    assert!(on.is_finite() && off.is_finite());
}

/// The same detector in f32 (the onboard float) on the reference platform: strut 1
/// fractured and stuck, within 20 ms.
#[test]
fn val_f32_detector() {
    let cfg = vip_tests::reference();
    let p64: FdiParams<f64> = fsw_sim::fsw::fdi_params::fdi_params(&cfg, fsw_sim::fsw::fdi_params::SUGGESTED_DITHER_AMPLITUDE_N);
    let p32: FdiParams<f32> = fsw_sim::fsw::fdi_params::fdi_params(&cfg, fsw_sim::fsw::fdi_params::SUGGESTED_DITHER_AMPLITUDE_N);
    for kind in [FailureKind::Fractured, FailureKind::Stuck] {
        let o = run_f32(&cfg, &p32, &p64, Failure::new(2, kind, ONSET_S));
        println!("f32 strut 2 {}: {:?} at {:?}", kind.name(), o.0, o.1);
        assert_eq!(o.0[1], expected(kind));
        assert!(o.1.is_some_and(|t| t as f64 * 1e-3 - ONSET_S <= LATENCY_LIMIT_S));
        assert_eq!(o.0.iter().filter(|d| **d != StrutDecision::Healthy).count(), 1);
    }
}

/// `run` with an f32 FDI alongside (the f64 one gives the dither; both agree on it).
fn run_f32(cfg: &VipConfig, p32: &FdiParams<f32>, p64: &FdiParams<f64>, f: Failure) -> ([StrutDecision; MAX_STRUTS], Option<u64>) {
    let mut plant = Plant::new(cfg, StrutModel::Massless, H);
    plant.schedule(f).expect("schedules");
    let cluster = CmgCluster::new(&cfg.cmg, true);
    let mut gimbals = CmgState::default();
    let mut sensors = SensorSuite::new(&cfg.sensors, 5, true).expect("sensors");
    let mut fdi = StrutFdi::new(p32).expect("valid");
    let excite64 = StrutFdi::new(p64).expect("valid");
    let mut log = EventLog::<f32, EVENT_LOG_CAPACITY>::new();
    let rest = [0.0; 4];
    for tick in 0..=((ONSET_S + 0.05) * 1000.0) as u64 {
        let t = tick as f64 * 1e-3;
        let u = excite64.excitation_command(tick);
        let (force_up_n, torque_up_nm) = cluster.loads_up(&cluster.rotor_phasors(t), &gimbals, &[0.0; 4], &plant.state().up);
        let eval = plant.evaluate(&Inputs { force_up_n, torque_up_nm, strut_actuator_n: u, ..Inputs::default() }).expect("evaluates");
        let fr = sensor_frame(sensors.sample(tick, t, plant.state(), &eval, &gimbals));
        let fr32 = SensorFrame::<f32> {
            tick: fr.tick,
            time_s: fr.time_s as f32,
            strut_length_m: fr.strut_length_m.map(|x| x as f32),
            strut_force_n: fr.strut_force_n.map(|x| x as f32),
            n_struts: fr.n_struts,
            struts_fresh: fr.struts_fresh,
            ..SensorFrame::default()
        };
        fdi.step(&fr32, &u.map(|x| x as f32), &mut log);
        let _ = log.drain(&mut [Event::blank(); 4]);
        for _ in 0..2 {
            plant
                .step_coupled(H, &mut gimbals, |t, x, g| {
                    let (force_up_n, torque_up_nm) = cluster.loads_up(&cluster.rotor_phasors(t), g, &[0.0; 4], &x.up);
                    (Inputs { force_up_n, torque_up_nm, strut_actuator_n: u, ..Inputs::default() }, cluster.rate(g, &rest))
                })
                .expect("steps");
        }
    }
    let i = usize::from(f.strut - 1);
    (fdi.decisions(), fdi.report(i).and_then(|r| r.isolated_tick))
}

/// Arbitrary frames (NaN, inf, huge, stale, out-of-order and repeated ticks, wrong strut
/// counts, arbitrary actuator forces) never panic and give bounded decisions and a
/// bounded log, in f64 and f32.
#[test]
fn property_arbitrary_frames_never_panic() {
    fn go<T: RealField + Copy>(cfg: &VipConfig) {
        let p: FdiParams<T> = fsw_sim::fsw::fdi_params::fdi_params(cfg, 0.5);
        let mut fdi = StrutFdi::new(&p).expect("valid");
        let mut log = EventLog::<T, 8>::new();
        let mut rng = vip_model::rng::Rng::for_stream(2024, 77);
        let specials = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, -1e300, 0.0, 1e-300, 0.92, 1.0e4];
        let mut tick = 0u64;
        let pick = |rng: &mut vip_model::rng::Rng, normal: f64, spread: f64| {
            let r = rng.uniform();
            if r < 0.1 {
                specials[(rng.uniform() * specials.len() as f64) as usize % specials.len()]
            } else {
                normal + spread * rng.gaussian()
            }
        };
        for _ in 0..200_000 {
            let r = rng.uniform();
            tick = if r < 0.02 {
                tick.saturating_sub((rng.uniform() * 10.0) as u64)
            } else if r < 0.04 {
                tick + (rng.uniform() * 100.0) as u64
            } else if r < 0.041 {
                u64::MAX - (rng.uniform() * 3.0) as u64
            } else {
                tick.wrapping_add(1)
            };
            let mut fr = SensorFrame::<T> {
                tick,
                n_struts: if rng.uniform() < 0.01 { (rng.uniform() * 12.0) as u8 } else { cfg.n_struts() as u8 },
                struts_fresh: rng.uniform() > 0.05,
                ..SensorFrame::default()
            };
            let mut u = [T::zero(); MAX_STRUTS];
            let slots = fr.strut_length_m.iter_mut().zip(fr.strut_force_n.iter_mut()).zip(u.iter_mut());
            for (i, ((l, f), ui)) in slots.enumerate() {
                let l0 = cfg.struts.get(i).map_or(0.9, |s| cfg.natural_length_m(s));
                *l = nalgebra::convert(pick(&mut rng, l0, 1e-4));
                *f = nalgebra::convert(pick(&mut rng, 0.0, 1.0));
                *ui = nalgebra::convert(pick(&mut rng, 0.0, 1.0));
            }
            fdi.step(&fr, &u, &mut log);
            let mut out = [Event::blank(); 3];
            let _ = log.drain(&mut out);
            assert!(log.len() <= 8);
            for i in 0..cfg.n_struts() {
                let rep = fdi.report(i).expect("strut");
                assert!((rep.decision as u8) <= StrutDecision::SensorFault as u8);
                assert!(rep.energy.is_finite() && rep.matched.is_finite(), "statistics stay finite");
            }
            if tick == u64::MAX {
                tick = 0;
                fdi = StrutFdi::new(&p).expect("valid");
            }
        }
        let t = fdi.telemetry();
        println!("{}: {t:?}, {} events pushed, {} overwritten", std::any::type_name::<T>(), log.pushed(), log.overwritten());
        assert!(t.frames > 0);
    }
    for cfg in [vip_tests::reference(), vip_tests::octostrut()] {
        go::<f64>(&cfg);
        go::<f32>(&cfg);
    }
}

#[test]
fn event_log_drop_and_sensor_fault_counts_in_a_run() {
    // Sanity of the log on a real run with a fault: the events are FaultDetected then
    // FaultIsolated for the failed strut only.
    let cfg = vip_tests::reference();
    let o = run(&cfg, Some(Failure::new(4, FailureKind::Stuck, ONSET_S)), ONSET_S + 0.05, 0.5, 1, false);
    let codes: Vec<EventCode> = o.events.iter().map(|e| e.code).collect();
    assert_eq!(codes, [EventCode::FaultDetected, EventCode::FaultIsolated]);
    assert!(o.events.iter().all(|e| e.strut == 4));
}
