//! Example firmware for the Cortex-M4F (QEMU `mps2-an386`): the fault-aware flight
//! software of `vip-fsw` in `f32`, built from the host-generated parameter table
//! ([`params`]), stepped over a synthetic stream of base ticks ([`stream`]): a quiet
//! platform at rest, and strut 1 fracturing halfway. It counts the commands in each
//! mode, prints a short summary (integers only: no float formatting is linked) through
//! semihosting, measures the stack high-water mark ([`stack`]) and exits with
//! `EXIT_SUCCESS` if the fracture of strut 1, and only that, was confirmed.
//!
//! Build, run and measure: see `README.md`.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

mod params;
mod stack;
mod stream;

use cortex_m_rt::entry;
use cortex_m_semihosting::debug::{self, EXIT_FAILURE, EXIT_SUCCESS};
#[cfg(feature = "panic-halt")]
use panic_halt as _;
#[cfg(not(feature = "panic-halt"))]
use panic_semihosting as _;
use vip_fsw::events::Event;
use vip_fsw::{ActuatorCommand, FaultAwareController, FaultKind, Mode};

/// Event-log capacity (drained every tick, so a few suffice; the host uses 64).
const LOG: usize = 32;
/// Base ticks in the run (1 kHz: 4 s).
const TICKS: u64 = 4000;
/// The tick at which strut 1 fractures.
const FRACTURE_TICK: u64 = TICKS / 2;
/// The strut that fractures, 0-based index (strut 1).
const FRACTURED: usize = 0;

/// The summary line printer: `hprintln!`, or nothing with the `quiet` feature (the
/// branch is then constant-false and the printing code is not linked).
macro_rules! say {
    ($($t:tt)*) => {
        if cfg!(not(feature = "quiet")) {
            cortex_m_semihosting::hprintln!($($t)*);
        }
    };
}

#[entry]
fn main() -> ! {
    let painted = stack::paint();
    let ok = run();
    let high_water = painted.high_water_bytes();
    match high_water {
        Some(b) => say!("stack high-water: {} bytes", b),
        None => say!("stack high-water: more than {} bytes (painted region exhausted)", painted.capacity_bytes()),
    }
    debug::exit(if ok { EXIT_SUCCESS } else { EXIT_FAILURE });
    #[allow(clippy::empty_loop)]
    loop {}
}

/// Steps the controller over the stream; true if exactly strut 1's fracture was confirmed
/// after it happened, the controller ended degraded and every command was finite.
#[inline(never)]
fn run() -> bool {
    let p = params::params();
    let Ok(mut fsw) = FaultAwareController::<f32, LOG>::new(&p) else {
        say!("parameters refused");
        return false;
    };
    let mut stream = stream::Stream::new(&p, FRACTURED, FRACTURE_TICK);
    let mut cmd = ActuatorCommand::<f32>::default();
    // Commands per mode: standby, baseline, nominal, degraded.
    let (mut standby, mut baseline, mut nominal, mut degraded) = (0u32, 0u32, 0u32, 0u32);
    let mut not_finite = 0u32;
    let mut events = [Event::<f32>::blank(); 4];
    let mut n_events = 0u32;
    for _ in 0..TICKS {
        let frame = stream.next(&cmd);
        cmd = fsw.step(&frame);
        match cmd.mode {
            Mode::Standby => standby += 1,
            Mode::Baseline => baseline += 1,
            Mode::Nominal => nominal += 1,
            Mode::Degraded => degraded += 1,
        }
        if !cmd.is_finite() {
            not_finite += 1;
        }
        let n = fsw.drain_events(&mut events);
        for e in events.iter().take(n) {
            n_events += 1;
            say!("event tick {} code {} strut {}", e.tick, e.code.code(), e.strut);
        }
    }
    let t = fsw.telemetry();
    let confirmed_tick = t.confirmed_tick.first().copied().flatten().unwrap_or(0);
    say!("ticks {} fracture at {} confirmed at {}", TICKS, FRACTURE_TICK, confirmed_tick);
    say!("modes: standby {} baseline {} nominal {} degraded {}", standby, baseline, nominal, degraded);
    say!("events {} non-finite commands {} controller {} bytes", n_events, not_finite, core::mem::size_of_val(&fsw));
    let expected = |i: usize| if i == FRACTURED { Some(FaultKind::Fractured) } else { None };
    let only_strut_1 = t.confirmed.iter().enumerate().all(|(i, c)| *c == expected(i));
    let ok = only_strut_1 && confirmed_tick >= FRACTURE_TICK && cmd.mode == Mode::Degraded && not_finite == 0;
    say!("{}", if ok { "PASS: fracture of strut 1 confirmed" } else { "FAIL" });
    ok
}
