//! The frequency-domain study on the reference configuration: `fsw-sim analyse` whole
//! (13 linearisations for the modes with the bus held and free, 13 margins analyses with
//! their end-stop regimes, 24 Bode diagrams of 400 points, 12 loop plots; all figures
//! written as PNG and SVG, report.md), and its parts: one margins analysis, one Bode
//! diagram.
//!
//! Run: `cargo bench -p vip-tests --bench analyse -- --warm-up-time 1 --measurement-time 5`

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use fsw_sim::analysis::linear::{self, Input, Output};
use fsw_sim::analysis::margins::{self, MarginOptions};
use fsw_sim::analysis::options::{BusMode, LinearOptions};
use fsw_sim::analysis::study::study;
use fsw_sim::fsw::fsw_params::fsw_params;
use fsw_sim::input::failures::FailureSpec;
use fsw_sim::output::study::write_study;
use vip_model::{FailureKind, StrutModel};
use vip_tests::reference;

fn bench(c: &mut Criterion) {
    let cfg = reference();
    let params = fsw_params(&cfg);
    let out = std::env::temp_dir().join(format!("vip-analyse-bench-{}", std::process::id()));
    let analyse = |model: StrutModel| {
        let s = study(&cfg, &params, model).unwrap();
        write_study(&s, &cfg, "vip-reference.toml", &out).unwrap();
        s
    };
    let mut g = c.benchmark_group("analyse");
    g.sample_size(10);
    g.bench_function("whole study, massless", |b| b.iter(|| black_box(analyse(StrutModel::Massless))));
    g.bench_function("whole study, two-piece", |b| b.iter(|| black_box(analyse(StrutModel::TwoPiece))));
    g.finish();
    let fractured = [FailureSpec::new(1, FailureKind::Fractured)];
    c.bench_function("margins fractured:1 (both regimes)", |b| {
        b.iter(|| black_box(margins::margins(&cfg, &params, &fractured, &MarginOptions::default()).unwrap()))
    });
    c.bench_function("bode torque-y to bus-torque-y, 200 points", |b| {
        let freqs = linear::log_space(0.01, 1000.0, 200);
        b.iter(|| {
            let ss = linear::state_space(&cfg, &[], &LinearOptions::new(StrutModel::Massless, BusMode::Free)).unwrap();
            black_box(linear::bode(&ss, Input::Torque(1), Output::BusTorque(1), &freqs).unwrap())
        })
    });
    let _ = std::fs::remove_dir_all(&out);
}

criterion_group!(benches, bench);
criterion_main!(benches);
