//! One RK4 step (`Plant::step`, h = 0.5 ms) of the plant on the reference platform
//! (`config/vip-reference.toml`, six struts), for both strut models, nominal and with
//! strut 1 failed.
//!
//! Each plant starts from a disturbed state (the up platform 1 mm and 1 mrad off its
//! reference pose along the diagonal), so no strut force or rate is trivially zero. A
//! failure is scheduled at t = 0 and applied by one step before measuring, so the
//! measured steps are the steady ones (stuck: Baumgarte-stabilised constraint solve;
//! fractured: five struts), not the onset. Criterion's figure is the time of one step;
//! the plant restarts from the same state every 1000 steps, so every sample measures
//! the same stretch of trajectory.
//!
//! Run: `cargo bench -p vip-tests --bench plant_step -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{UnitQuaternion, Vector3};
use vip_model::{Failure, FailureKind, Inputs, Plant, StrutModel, VipConfig};

/// Integration step, s.
const H: f64 = 5e-4;

/// Steps after which the measured plant is restarted from its initial state (0.5 s of
/// simulated time, so the disturbance never decays to subnormal numbers).
const RESTART_EVERY: u64 = 1000;

fn reference_config() -> VipConfig {
    let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../config/vip-reference.toml"));
    match fsw_sim::input::config::load_config(path) {
        Ok(cfg) => cfg,
        Err(e) => panic!("{}: {e}", path.display()),
    }
}

/// A plant in the disturbed initial state, `failure` applied (one step taken).
fn plant(cfg: &VipConfig, model: StrutModel, failure: Option<FailureKind>) -> Plant {
    let mut plant = Plant::new(cfg, model, H);
    let mut state = *plant.state();
    let d = Vector3::new(1.0, 1.0, 1.0) / 3f64.sqrt();
    state.up.position_m += d * 1e-3;
    state.up.attitude = UnitQuaternion::from_scaled_axis(d * 1e-3).into_inner();
    plant.set_state(state);
    if let Some(kind) = failure {
        if let Err(e) = plant.schedule(Failure::new(1, kind, 0.0)) {
            panic!("schedule: {e}");
        }
        if let Err(e) = plant.step(H, &Inputs::default()) {
            panic!("onset step: {e}");
        }
    }
    plant
}

fn bench_plant_step(c: &mut Criterion) {
    let cfg = reference_config();
    let inputs = Inputs::default();
    let mut group = c.benchmark_group("plant_step");
    let cases = [
        ("massless/nominal", StrutModel::Massless, None),
        ("massless/stuck", StrutModel::Massless, Some(FailureKind::Stuck)),
        ("massless/fractured", StrutModel::Massless, Some(FailureKind::Fractured)),
        ("two-piece/nominal", StrutModel::TwoPiece, None),
        ("two-piece/stuck", StrutModel::TwoPiece, Some(FailureKind::Stuck)),
    ];
    for (name, model, failure) in cases {
        let start = plant(&cfg, model, failure);
        // Time per single step; the plant is restarted from `start` (untimed) every
        // `RESTART_EVERY` steps.
        group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                let mut left = iters;
                while left > 0 {
                    let n = left.min(RESTART_EVERY);
                    let mut p = start.clone();
                    let t0 = Instant::now();
                    for _ in 0..n {
                        if let Err(e) = p.step(H, black_box(&inputs)) {
                            panic!("step: {e}");
                        }
                    }
                    total += t0.elapsed();
                    black_box(p.state());
                    left -= n;
                }
                total
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench_plant_step);
criterion_main!(benches);
