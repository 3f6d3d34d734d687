//! The FDI across lost frames (module docs: gaps), in f64 and f32: a lost frame costs
//! its own residual, not the windows; the blind time counts the residuals missing; a
//! fracture is isolated through one frame lost in every ten.

use super::*;
use crate::consts::EVENT_LOG_CAPACITY;

fn params<T: RealField + Copy>() -> FdiParams<T> {
    let strut = StrutFdiParams {
        stiffness_n_m: c(1.0e5),
        damping_n_s_m: c(200.0),
        natural_length_m: c(0.92),
        stroke_limit_m: c(0.01),
        actuator_force_limit_n: c(1000.0),
    };
    let mut p = FdiParams::suggested(6, [strut; MAX_STRUTS], c(1000.0), c(1.0e-7), c(0.01));
    p.dither = DitherParams { amplitude_n: c(0.5), period_ticks: 4 };
    p.stiffness_tolerance = c(0.1);
    p.damping_tolerance = c(0.1);
    p
}

/// Struts obeying the law with a small sway, plus the sensor noise; strut index 2's load
/// cell reads noise only from `fracture` on.
fn frame<T: RealField + Copy>(tick: u64, u: &[T; MAX_STRUTS], fracture: Option<u64>, noise: &mut Noise) -> SensorFrame<T> {
    let t = tick as f64 * 1e-3;
    let mut fr = SensorFrame::<T> { tick, time_s: c(t), n_struts: 6, struts_fresh: true, ..SensorFrame::default() };
    let slots = fr.strut_length_m.iter_mut().zip(fr.strut_force_n.iter_mut()).zip(u.iter());
    for (i, ((l, f), ui)) in slots.enumerate().take(6) {
        let ph = i as f64;
        let (x, rate) = (2e-6 * (6.0 * t + ph).sin(), 12e-6 * (6.0 * t + ph).cos());
        let ui: f64 = nalgebra::try_convert(*ui).unwrap();
        *l = c(0.92 + x + 1e-7 * noise.gauss());
        let law = 1e5 * x + 200.0 * rate - ui;
        *f = c(if fracture.is_some_and(|k| i == 2 && tick >= k) { 0.0 } else { law } + 0.01 * noise.gauss());
    }
    fr
}

/// Steps ticks `from..to`, skipping those `lost` says; returns the FDI.
fn run<T: RealField + Copy>(
    fdi: &mut StrutFdi<T>,
    log: &mut EventLog<T, EVENT_LOG_CAPACITY>,
    ticks: core::ops::Range<u64>,
    lost: impl Fn(u64) -> bool,
    fracture: Option<u64>,
    noise: &mut Noise,
) {
    for tick in ticks {
        // Every tick draws its noise, so a run with losses sees the same readings.
        let u = fdi.dither_command(tick);
        let fr = frame(tick, &u, fracture, noise);
        if !lost(tick) {
            fdi.step(&fr, &u, log);
        }
    }
}

fn one_lost_frame_costs_one_residual<T: RealField + Copy>() {
    let mut fdi = StrutFdi::new(&params::<T>()).unwrap();
    let mut log = EventLog::<T, EVENT_LOG_CAPACITY>::new();
    let mut noise = Noise(11);
    run(&mut fdi, &mut log, 0..100, |_| false, None, &mut noise);
    assert_eq!(fdi.telemetry().max_blind_ticks, 0, "every frame present: a residual every tick");
    let e_before = fdi.report(0).unwrap().energy;
    assert!(e_before > T::zero(), "the window is full");
    // Tick 100 lost: frame 101 completes centres 98 and 99; centre 100 has no sample.
    run(&mut fdi, &mut log, 101..102, |_| false, None, &mut noise);
    assert_eq!(fdi.telemetry().gaps, 1);
    assert_eq!(fdi.telemetry().blind_ticks, 0, "centres 98 and 99 both made at tick 101");
    assert_eq!(fdi.monitors[0].last_residual, Some(99));
    run(&mut fdi, &mut log, 102..103, |_| false, None, &mut noise);
    assert_eq!(fdi.telemetry().blind_ticks, 1, "centre 100 is missing");
    run(&mut fdi, &mut log, 103..104, |_| false, None, &mut noise);
    assert_eq!(fdi.telemetry().blind_ticks, 0);
    assert_eq!(fdi.telemetry().max_blind_ticks, 1);
    // The window was not restarted: the test ran on the tick after the gap.
    let r = fdi.report(0).unwrap();
    assert!(r.energy > T::zero() && r.energy != e_before);
    assert_eq!(fdi.monitors[0].res.newest(2).map(|s| s.tick).collect::<heapless::Vec<u64, 2>>(), [99, 101]);
    assert!(log.is_empty());
}

fn one_in_ten_lost_no_false_alarm_fracture_found<T: RealField + Copy>() {
    let mut fdi = StrutFdi::new(&params::<T>()).unwrap();
    let mut log = EventLog::<T, EVENT_LOG_CAPACITY>::new();
    let mut noise = Noise(0x5eed);
    let lost = |t: u64| t % 10 == 7;
    run(&mut fdi, &mut log, 0..20_000, lost, None, &mut noise);
    assert!(log.is_empty(), "{:?}", log.iter().next());
    let t = *fdi.telemetry();
    assert_eq!(t.gaps, 2000);
    assert_eq!(t.max_blind_ticks, 1, "one residual missing per lost frame");
    // Strut index 2 fractures at tick 20 003, in twin runs with and without the losses
    // (the same readings). Latency bound (module docs): each lost frame within the
    // detection and isolation chain adds at most 2 ticks to the latency without loss.
    let latency = |lost: &dyn Fn(u64) -> bool| {
        let mut fdi = StrutFdi::new(&params::<T>()).unwrap();
        let mut log = EventLog::<T, EVENT_LOG_CAPACITY>::new();
        let mut noise = Noise(0x5eed);
        run(&mut fdi, &mut log, 0..20_040, lost, Some(20_003), &mut noise);
        let r = fdi.report(2).unwrap();
        assert_eq!(r.decision, StrutDecision::Fractured);
        assert_eq!(fdi.decisions().iter().filter(|d| **d != StrutDecision::Healthy).count(), 1);
        r.isolated_tick.unwrap() - 20_003
    };
    let full = latency(&|_| false);
    let with_loss = latency(&lost);
    let lost_in_chain = (20_003..20_003 + with_loss + 1).filter(|t| lost(*t)).count() as u64;
    assert!(with_loss <= full + 2 * lost_in_chain, "{with_loss} vs {full} + 2 x {lost_in_chain}");
}

fn long_gap_drops_old_residuals<T: RealField + Copy>() {
    let mut fdi = StrutFdi::new(&params::<T>()).unwrap();
    let mut log = EventLog::<T, EVENT_LOG_CAPACITY>::new();
    let mut noise = Noise(3);
    run(&mut fdi, &mut log, 0..100, |_| false, None, &mut noise);
    // 40 frames lost (more than 2 W = 24 ticks): the old residuals no longer make a window.
    run(&mut fdi, &mut log, 140..141, |_| false, None, &mut noise);
    // The last residual was centre 97 (made at tick 99); tick 140 expects centre 138 and
    // has too few samples for it: 41 residuals missing.
    assert_eq!(fdi.telemetry().blind_ticks, 41);
    let e = fdi.report(0).unwrap().energy;
    run(&mut fdi, &mut log, 141..150, |_| false, None, &mut noise);
    assert_eq!(fdi.report(0).unwrap().energy, e, "no test until W residuals within 2 W ticks");
    run(&mut fdi, &mut log, 150..160, |_| false, None, &mut noise);
    assert!(fdi.report(0).unwrap().energy != e, "tests again");
    assert!(fdi.telemetry().max_blind_ticks >= 40);
    assert!(log.is_empty());
}

#[test]
fn gaps_f64() {
    one_lost_frame_costs_one_residual::<f64>();
    one_in_ten_lost_no_false_alarm_fracture_found::<f64>();
    long_gap_drops_old_residuals::<f64>();
}

#[test]
fn gaps_f32() {
    one_lost_frame_costs_one_residual::<f32>();
    one_in_ten_lost_no_false_alarm_fracture_found::<f32>();
    long_gap_drops_old_residuals::<f32>();
}
