//! One step of the flight software on the host, per tick kind: a monitor-only tick (1 kHz:
//! estimator, and for the fault-aware controller the strut monitor) and an attitude tick
//! (1 kHz work plus the 100 Hz attitude law and CMG steering), for the baseline and the
//! fault-aware controller, nominal and degraded (strut 1 fractured and confirmed), in
//! f64 and f32.
//!
//! The controllers run over a stream of frames (a slowly turning bus, struts at rest
//! carrying the dither's reaction; in the degraded case strut 1's load cell reads zero
//! from the start, so the fracture is confirmed within the warm-up). Only the ticks of
//! the kind measured are timed (`iter_custom`), each around its own call.
//!
//! Run: `cargo bench -p vip-tests --bench fsw_step -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use fsw_sim::fsw::fault_params::fault_aware_params;
use fsw_sim::fsw::fsw_params::fsw_params;
use nalgebra::{RealField, UnitQuaternion};
use vip_fsw::{BaselineController, FaultAwareController, SensorFrame};

fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Frame `i` of the stream (struts at rest carrying the dither's reaction; strut 1's load
/// cell reading zero if `fractured`).
struct Stream<T> {
    p: vip_fsw::FaultAwareParams<T>,
    l0: Vec<f64>,
    k: f64,
    fractured: bool,
}

impl<T: RealField + Copy> Stream<T> {
    fn new(fractured: bool) -> Self {
        let cfg = vip_tests::reference();
        let p = fault_aware_params::<T>(&cfg, 0.5).unwrap();
        let l0 = cfg.struts.iter().map(|s| cfg.natural_length_m(s)).collect();
        Self { p, l0, k: cfg.struts[0].params.stiffness_n_m, fractured }
    }

    fn frame(&self, i: u64) -> SensorFrame<T> {
        let t = i as f64 * 1e-3;
        let q = UnitQuaternion::from_euler_angles(1e-4 * t, -2e-4, 3e-4).into_inner();
        let u = self.p.fdi.excitation_command(i.saturating_sub(1));
        let mut f = SensorFrame::<T> {
            tick: i,
            time_s: c(t),
            star_q_inertial_from_bus: [q.w, q.i, q.j, q.k].map(c::<T>),
            star_fresh: i.is_multiple_of(100),
            omega_bus_rad_s: [1e-4, -2e-5, 3e-5].map(c::<T>),
            bus_gyro_fresh: true,
            omega_up_rad_s: [1e-4, -2e-5, 3e-5].map(c::<T>),
            up_gyro_fresh: true,
            n_struts: 6,
            struts_fresh: true,
            gimbal_angle_rad: [0.1, -0.2, 0.05, 0.3].map(c::<T>),
            ..SensorFrame::default()
        };
        let stretch = |j: usize| if self.fractured && j == 0 { 1e-5 * (t * 3.0).sin() } else { 0.0 };
        vip_tests::fill_struts(&mut f, &self.l0, self.k, &u, stretch, self.fractured.then_some(0));
        f
    }
}

/// Ticks run before timing (the estimator's first fix; a fracture confirmed).
const WARM_TICKS: u64 = 2_000;

/// Steps `step` from tick 0 on, timing the `iters` ticks of the kind asked for (attitude
/// ticks: `tick % 10 == 0`) after the warm-up.
fn timed<T: RealField + Copy>(stream: &Stream<T>, mut step: impl FnMut(&SensorFrame<T>), attitude: bool, iters: u64) -> Duration {
    let mut total = Duration::ZERO;
    let (mut done, mut i) = (0u64, 0u64);
    while done < iters {
        let f = stream.frame(i);
        if i >= WARM_TICKS && i.is_multiple_of(10) == attitude {
            let t0 = Instant::now();
            step(black_box(&f));
            total += t0.elapsed();
            done += 1;
        } else {
            step(&f);
        }
        i += 1;
    }
    total
}

fn bench_type<T: RealField + Copy>(c: &mut Criterion, name: &str) {
    let cfg = vip_tests::reference();
    for (kind, attitude) in [("monitor tick", false), ("attitude tick", true)] {
        let stream = Stream::<T>::new(false);
        c.bench_function(&format!("{name} baseline, {kind}"), |b| {
            b.iter_custom(|iters| {
                let mut ctl = BaselineController::new(&fsw_params::<T>(&cfg)).unwrap();
                timed(&stream, |f| _ = black_box(ctl.step(f)), attitude, iters)
            })
        });
        for (state, fractured) in [("nominal", false), ("degraded", true)] {
            let stream = Stream::<T>::new(fractured);
            c.bench_function(&format!("{name} fault-aware {state}, {kind}"), |b| {
                b.iter_custom(|iters| {
                    let mut ctl = FaultAwareController::<T, 64>::new(&stream.p).unwrap();
                    let d = timed(&stream, |f| _ = black_box(ctl.step(f)), attitude, iters);
                    assert_eq!(ctl.telemetry().confirmed[0].is_some(), fractured, "the stream's state");
                    d
                })
            });
        }
    }
}

fn benches(c: &mut Criterion) {
    bench_type::<f64>(c, "f64");
    bench_type::<f32>(c, "f32");
}

criterion_group!(fsw, benches);
criterion_main!(fsw);
