//! The strut FDI allocates nothing: `StrutFdi::step` over 20 000 base ticks (healthy
//! samples, a fracture, sensor faults, stale and out-of-order frames, so every path
//! runs) and `EventLog` push (past full, overwriting) and drain, in f64 and f32,
//! counted by a global allocator (the pattern of `fsw_alloc.rs`; this file is its own
//! test binary).

// GlobalAlloc is an unsafe trait: the counting allocator must be an `unsafe impl` whose
// methods forward to `System`. That is the only unsafe code here.
#![allow(unsafe_code)]

use std::hint::black_box;

use nalgebra::RealField;
use vip_fsw::SensorFrame;
use vip_fsw::consts::{EVENT_LOG_CAPACITY, MAX_STRUTS};
use vip_fsw::events::{Event, EventCode, EventLog, Severity};
use vip_fsw::fdi::{FdiParams, StrutDecision, StrutFdi};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocs_during;

fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Frame `k`: struts obeying the law under the dither, strut 1 fractured from tick
/// 15 000; NaNs every 997th tick, stale every 1 009th, a repeated tick every 1 511th.
fn frame<T: RealField + Copy>(p: &FdiParams<f64>, k: u64) -> (SensorFrame<T>, [T; MAX_STRUTS]) {
    let u = p.excitation_command(k);
    let mut fr = SensorFrame::<T> {
        tick: if k.is_multiple_of(1511) { k.saturating_sub(1) } else { k },
        time_s: c(k as f64 * 1e-3),
        n_struts: p.n_struts,
        struts_fresh: !k.is_multiple_of(1009),
        ..SensorFrame::default()
    };
    for (i, (s, ui)) in p.struts.iter().zip(u.iter()).enumerate().take(usize::from(p.n_struts)) {
        // Deterministic pseudo-noise at the sensor levels.
        let n = ((k * 7919 + i as u64 * 104_729) % 1000) as f64 / 1000.0 - 0.5;
        fr.strut_length_m[i] = c(s.natural_length_m + 1e-7 * n);
        let f = if i == 0 && k >= 15_000 { 0.0 } else { s.stiffness_n_m * 1e-7 * n - ui };
        fr.strut_force_n[i] = c(f + 0.01 * n);
    }
    if k.is_multiple_of(997) {
        fr.strut_length_m[2] = T::zero() / T::zero();
    }
    (fr, u.map(c::<T>))
}

fn fdi_allocates_nothing<T: RealField + Copy>() {
    const STEPS: u64 = 20_000;
    let cfg = vip_tests::reference();
    let p64: FdiParams<f64> = fsw_sim::fsw::fdi_params::fdi_params(&cfg, 0.5);
    let p: FdiParams<T> = fsw_sim::fsw::fdi_params::fdi_params(&cfg, 0.5);
    let frames: Vec<(SensorFrame<T>, [T; MAX_STRUTS])> = (0..STEPS).map(|k| frame::<T>(&p64, k)).collect();
    let mut fdi = StrutFdi::new(&p).expect("valid parameters");
    let mut log = EventLog::<T, EVENT_LOG_CAPACITY>::new();
    let mut out = [Event::<T>::blank(); 4];
    let (drained, n) = allocs_during(|| {
        let mut drained = 0usize;
        for (fr, u) in &frames {
            fdi.step(black_box(fr), black_box(u), &mut log);
            // Drain a few events every 64th tick, as a telemetry frame would.
            if fr.tick.is_multiple_of(64) {
                drained += log.drain(&mut out);
            }
            black_box(fdi.excitation_command(fr.tick));
        }
        drained
    });
    let t = fdi.telemetry();
    println!(
        "{}: {STEPS} steps, {} samples, {} events pushed, {drained} drained, {} overwritten, {n} allocations",
        std::any::type_name::<T>(),
        t.samples,
        log.pushed(),
        log.overwritten()
    );
    assert_eq!(n, 0, "StrutFdi::step / EventLog allocated {n} times");
    assert_eq!(fdi.decisions()[0], StrutDecision::Fractured, "the fault path ran");
    assert!(t.ticks_out_of_order > 0 && t.stale_ticks > 0, "the frame paths ran");
    assert!(log.pushed() > 0 && drained > 0);
}

#[test]
fn fdi_step_allocates_nothing_f64() {
    fdi_allocates_nothing::<f64>();
}

#[test]
fn fdi_step_allocates_nothing_f32() {
    fdi_allocates_nothing::<f32>();
}

#[test]
fn event_log_push_drain_allocate_nothing() {
    let mut log = EventLog::<f64, EVENT_LOG_CAPACITY>::new();
    let mut out = [Event::blank(); 5];
    let ((), n) = allocs_during(|| {
        for k in 0..10_000u64 {
            black_box(log.push(Event::new(k, Severity::Warning, EventCode::SensorFault, 1, [k as f64, 0.0])));
            if k.is_multiple_of(7) {
                black_box(log.drain(&mut out));
            }
        }
    });
    assert_eq!(n, 0);
    assert!(log.overwritten() > 0, "the log ran full");
}

/// The detector works: a `vec!` is counted.
#[test]
fn positive_control_vec_counts() {
    let (v, n) = allocs_during(|| black_box(vec![1.0f64; 16]));
    assert_eq!(v.len(), 16);
    assert_eq!(n, 1);
}
