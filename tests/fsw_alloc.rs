//! The flight software's step allocates nothing: `BaselineController::step` and
//! `FaultAwareController::step` (strut monitor, reconfiguration, event log; a fracture
//! confirmed on the way so the degraded law runs too) over 10 000 base ticks (1 000
//! attitude-loop ticks, 100 star-tracker samples, with invalid inputs mixed in), in f64
//! and f32, counted by a global allocator.
//!
//! The counter is thread-local (other test threads allocating do not count) and read
//! with `try_with` (no panic during thread teardown). This file is its own test binary,
//! so the allocator affects nothing else. A positive control proves the counter sees a
//! `vec!`.

// GlobalAlloc is an unsafe trait: the counting allocator must be an `unsafe impl` whose
// methods forward to `System`. That is the only unsafe code here.
#![allow(unsafe_code)]

use std::hint::black_box;

use fsw_sim::fsw::fsw_params::fsw_params;
use nalgebra::{RealField, UnitQuaternion};
use vip_fsw::{BaselineController, FaultAwareController, Mode, SensorFrame};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocs_during;

fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

/// Frame `k` of a slowly turning bus, gimbals moving; every 997th frame carries NaNs.
fn frame<T: RealField + Copy>(k: u64) -> SensorFrame<T> {
    let t = k as f64 * 1e-3;
    let q = UnitQuaternion::from_euler_angles(0.3 + 1e-3 * t, -0.2, 1.0).into_inner();
    let w = [1e-3 * (0.2 * t).cos(), -5e-4, 2e-4].map(c::<T>);
    let mut fr = SensorFrame::<T> {
        tick: k,
        time_s: c(t),
        star_q_inertial_from_bus: [q.w, q.i, q.j, q.k].map(c::<T>),
        star_fresh: k.is_multiple_of(100),
        omega_bus_rad_s: w,
        bus_gyro_fresh: true,
        omega_up_rad_s: w,
        up_gyro_fresh: true,
        n_struts: 6,
        struts_fresh: true,
        gimbal_angle_rad: [0.1 * t.sin(), -0.2, 0.05 * t, 0.3].map(c::<T>),
        ..SensorFrame::default()
    };
    if k.is_multiple_of(997) {
        fr.omega_bus_rad_s = [T::zero() / T::zero(); 3];
        fr.gimbal_angle_rad = [T::zero() / T::zero(); 4];
    }
    fr
}

fn step_allocates_nothing<T: RealField + Copy>() {
    const STEPS: u64 = 10_000;
    let p = fsw_params::<T>(&vip_tests::reference());
    // Frames are built outside the measured region (the test's own math may allocate).
    let frames: Vec<SensorFrame<T>> = (0..STEPS).map(frame::<T>).collect();
    let mut ctl = BaselineController::new(&p).expect("valid parameters");
    let (baseline_cmds, n) = allocs_during(|| {
        let mut baseline = 0u64;
        for fr in &frames {
            let cmd = ctl.step(black_box(fr));
            if black_box(cmd).mode == Mode::Baseline {
                baseline += 1;
            }
        }
        baseline
    });
    let t = ctl.telemetry();
    println!(
        "{}: {STEPS} steps, {} attitude updates, {baseline_cmds} commands in baseline mode, {n} allocations",
        std::any::type_name::<T>(),
        t.attitude_updates
    );
    assert_eq!(n, 0, "BaselineController::step allocated {n} times in {STEPS} calls");
    assert_eq!(t.steps, STEPS);
    assert_eq!(t.attitude_updates, STEPS / 10, "the attitude loop ran on its ticks");
    assert!(baseline_cmds > STEPS - 20, "the loop did work: {baseline_cmds}");
    assert!(t.invalid_gimbal_angles > 0 && ctl.estimator_telemetry().gyro_rejected > 0, "invalid inputs were exercised");
}

#[test]
fn step_allocates_nothing_f64() {
    step_allocates_nothing::<f64>();
}

#[test]
fn step_allocates_nothing_f32() {
    step_allocates_nothing::<f32>();
}

/// The fault-aware controller over the same frames, with the strut load cell of strut 1
/// reading zero from tick 3000 while its length moves (a fracture): it must be confirmed
/// and the degraded law run, all without allocating. Commands are submitted on the way
/// (`FaultAwareController::submit`, also measured): a parameter-table load at tick 4000,
/// safe mode at 6000 (its law runs), the exit to Degraded at 6500, an FDI reset of
/// strut 1 at 7000 (the frames still read the fracture, so it is confirmed again).
///
/// These frames are not a plant: the gimbals do not follow the commands and the target
/// is not the frames' attitude, which would trip two safe conditions (the CMG monitor
/// finds every gimbal at fault; the lost axis's error is 46 deg). The test is about
/// allocations, so those two bounds are set out of reach here.
fn fault_aware_step_allocates_nothing<T: RealField + Copy>() {
    use vip_fsw::commands::Command;
    const STEPS: u64 = 10_000;
    let cfg = vip_tests::reference();
    let mut p = fsw_sim::fsw::fault_params::fault_aware_params::<T>(&cfg, 0.5).expect("parameters");
    p.modes.min_cmgs = 0;
    p.modes.lost_axis_limit_rad = c(10.0);
    let mut table = p.boot_table();
    table.id = 1;
    let words = table.to_words();
    let mut script: Vec<(u64, Command)> = vec![
        (4000, Command::table_begin(1)),
        (4000, Command::table_write(0, &words[..4])),
        (4000, Command::table_write(4, &words[4..8])),
        (4000, Command::table_write(8, &words[8..12])),
        (4000, Command::table_write(12, &words[12..])),
        (4000, Command::table_commit(table.crc())),
        (6000, Command::safe()),
        (6500, Command::exit_safe(Mode::Degraded)),
        (7000, Command::fdi_reset(1)),
    ];
    script.reverse();
    let l0: Vec<f64> = cfg.struts.iter().map(|s| cfg.natural_length_m(s)).collect();
    let k = cfg.struts[0].params.stiffness_n_m;
    let frames: Vec<SensorFrame<T>> = (0..STEPS)
        .map(|i| {
            let mut f = frame::<T>(i);
            // Struts at rest at their natural length carrying the dither's reaction
            // (healthy: f = k x - u with x = 0, so f = -u), strut 1 fractured from 3000.
            let u = p.fdi.excitation_command(i.saturating_sub(1));
            let broken = i >= 3000;
            let stretch = |j: usize| if j == 0 && broken { 1e-4 * ((i as f64) * 1e-2).sin() } else { 0.0 };
            vip_tests::fill_struts(&mut f, &l0, k, &u, stretch, broken.then_some(0));
            f
        })
        .collect();
    let mut ctl = FaultAwareController::<T, 64>::new(&p).expect("valid parameters");
    let mut events = [vip_fsw::Event::<T>::blank(); 8];
    let (degraded, n) = allocs_during(|| {
        let mut degraded = 0u64;
        for fr in &frames {
            while script.last().is_some_and(|(t, _)| *t == fr.tick) {
                if let Some((t, c)) = script.pop() {
                    assert_eq!(ctl.submit(black_box(c.at(t)), t), Ok(()));
                }
            }
            let cmd = ctl.step(black_box(fr));
            assert!(cmd.is_finite());
            if black_box(cmd).mode == Mode::Degraded {
                degraded += 1;
            }
            black_box(ctl.drain_events(&mut events));
        }
        degraded
    });
    println!("{}: {STEPS} fault-aware steps, {degraded} in degraded mode, {n} allocations", std::any::type_name::<T>());
    assert_eq!(n, 0, "FaultAwareController::step allocated {n} times in {STEPS} calls");
    assert_eq!(ctl.telemetry().confirmed[0], Some(vip_fsw::FaultKind::Fractured), "the fracture was confirmed");
    let t = ctl.telemetry();
    assert_eq!((t.commands.accepted, t.commands.executed, t.commands.rejected), (9, 9, 0), "{:?}", t.commands);
    assert_eq!(t.table_id, 1);
    assert_eq!(t.safe_ticks, 500, "safe mode ran from 6000 to 6500");
    assert!(
        degraded > STEPS / 2,
        "the degraded law ran: {degraded} (mode {:?}, safe cause {:?}, CMG findings {:?}, lost-axis error {:?})",
        ctl.mode(),
        ctl.telemetry().safe_cause,
        ctl.cmg_fdi().findings(),
        ctl.telemetry().lost_axis_error_rad
    );
}

#[test]
fn fault_aware_step_allocates_nothing_f64() {
    fault_aware_step_allocates_nothing::<f64>();
}

#[test]
fn fault_aware_step_allocates_nothing_f32() {
    fault_aware_step_allocates_nothing::<f32>();
}

/// The detector works: a `vec!` is counted.
#[test]
fn positive_control_vec_counts() {
    let (v, n) = allocs_during(|| black_box(vec![1.0f64; 16]));
    assert_eq!(v.len(), 16);
    assert_eq!(n, 1);
}
