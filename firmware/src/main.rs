//! Firmware for the Cortex-M4F (QEMU `mps2-an386`): the fault-aware flight software of
//! `vip-fsw` in `f32`, built from the host-generated parameter table ([`params`]),
//! stepped over recorded streams of base ticks ([`stream`]: nominal, strut 1 fractured,
//! strut 1 stuck, written by `fsw-sim record` from closed-loop runs of the host's `f64`
//! flight software), checking every command against the host's.
//!
//! Per tick it prints one line `i KIND INSTRUCTIONS` (`m` monitor only, `a` with the
//! attitude step, `r` the tick whose step confirms a failure and reconfigures), per
//! stream one `agree ...` line, then the stack high-water mark, and exits with
//! `EXIT_SUCCESS` if every stream agreed with the host (`firmware/run` turns this into
//! the figures and checks them against `budget.toml`). Integers only: no float
//! formatting is linked (errors are printed as the bits of an `f64`).
//!
//! The controller is a local of [`run`], the frame that lives for the whole program,
//! constructed straight into its place (no copy, no `static mut`, no `unsafe`); the
//! stack figure includes it (`docs/embedding.md`, "Memory").
#![no_std]
#![no_main]
#![deny(unsafe_code)]

mod cycles;
#[cfg(feature = "panic-never")]
mod panic_never;
mod params;
mod stack;
mod stream;

use cortex_m_rt::entry;
use cortex_m_semihosting::debug::{self, EXIT_FAILURE, EXIT_SUCCESS};
#[cfg(all(feature = "panic-halt", not(feature = "panic-never")))]
use panic_halt as _;
#[cfg(not(any(feature = "panic-halt", feature = "panic-never")))]
use panic_semihosting as _;
use vip_fsw::consts::EVENT_LOG_CAPACITY;
use vip_fsw::events::Event;
use vip_fsw::{ActuatorCommand, FaultAwareController, FaultKind, SensorFrame};

use cycles::Clock;

/// The controller as the firmware runs it: `f32`, the flight software's event-log
/// capacity (the same as the host's, so both overwrite alike).
type Fsw = FaultAwareController<f32, EVENT_LOG_CAPACITY>;

/// The streams (NUL-terminated paths relative to the emulator's working directory,
/// `firmware/`), written by `firmware/run`.
const STREAMS: [(&str, &str); 3] = [
    ("nominal", "target/streams/nominal.bin\0"),
    ("fractured-strut-1", "target/streams/fractured-strut-1.bin\0"),
    ("stuck-strut-1", "target/streams/stuck-strut-1.bin\0"),
];

/// Largest allowed difference of a gimbal-rate command from the host's, rad/s
/// (`docs/embedding.md`, "Agreement with the host": 7e-7 of the 1.5 rad/s gimbal-rate
/// limit, 20 times the largest difference measured).
const GIMBAL_RATE_TOLERANCE_RAD_S: f64 = 1.0e-6;
/// Largest allowed difference of a strut-force (dither) command from the host's, N
/// (4e-6 of the 0.25 N dither amplitude).
const STRUT_FORCE_TOLERANCE_N: f64 = 1.0e-6;

/// The line printer: `hprintln!`, or nothing with the `quiet` feature.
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
    match painted.high_water_bytes() {
        Some(b) => say!("stack {}", b),
        None => say!("stack-exhausted {}", painted.capacity_bytes()),
    }
    say!("{}", if ok { "PASS" } else { "FAIL" });
    debug::exit(if ok { EXIT_SUCCESS } else { EXIT_FAILURE });
    #[allow(clippy::empty_loop)]
    loop {}
}

#[inline(never)]
fn run() -> bool {
    let Some(cp) = cortex_m::Peripherals::take() else { return false };
    let clock = Clock::start(cp.SYST);
    #[cfg(feature = "panic-control")]
    say!("control {}", panic_never::control());
    say!("controller {} bytes", core::mem::size_of::<Fsw>());
    // Calibration: two readings with nothing between.
    let t0 = clock.now();
    let t1 = clock.now();
    say!("overhead {}", Clock::instructions(t0, t1));
    say!("tolerance gimbal_bits {} strut_bits {}", GIMBAL_RATE_TOLERANCE_RAD_S.to_bits(), STRUT_FORCE_TOLERANCE_N.to_bits());
    let mut ok = true;
    for (name, path) in STREAMS {
        // A fresh controller per stream, constructed straight into this local (the
        // call's result place): no second copy of it on the stack (see `make`).
        let mut fsw = make();
        ok &= match &mut fsw {
            Ok(fsw) => check(name, path, fsw, &clock),
            Err(_) => {
                say!("parameters refused");
                false
            }
        };
    }
    ok
}

/// The controller from the parameter table. Out of line, so that the parameters and
/// the constructor's temporaries live in this frame only, and the result is written
/// into the caller's local directly.
#[inline(never)]
fn make() -> Result<Fsw, vip_fsw::FaultAwareError> {
    let p = params::params();
    Fsw::new(&p)
}

/// One base tick, kept out of line so that the SysTick readings bracket exactly the step.
#[inline(never)]
fn step(fsw: &mut Fsw, frame: &SensorFrame<f32>) -> ActuatorCommand<f32> {
    fsw.step(frame)
}

/// Confirmed struts and the fractured ones among them, as bit masks.
fn confirmed(fsw: &Fsw) -> (u8, u8) {
    let (mut all, mut fractured) = (0u8, 0u8);
    for (i, c) in fsw.telemetry().confirmed.iter().enumerate().take(8) {
        if let Some(k) = c {
            all |= 1 << i;
            if *k == FaultKind::Fractured {
                fractured |= 1 << i;
            }
        }
    }
    (all, fractured)
}

fn abs(x: f64) -> f64 {
    if x < 0.0 { -x } else { x }
}

/// Steps a fresh controller over one stream; true if every tick agreed with the host.
#[inline(never)]
fn check(name: &str, path: &str, fsw: &mut Fsw, clock: &Clock) -> bool {
    let mut s = match stream::Stream::open(path) {
        Ok(s) => s,
        Err(e) => {
            say!("stream {} {}: {}", name, path.trim_end_matches('\0'), e);
            return false;
        }
    };
    let mut rec = stream::Record::default();
    let mut events = [Event::<f32>::blank(); 4];
    let mut n_events = 0u32;
    let (mut gimbal_err, mut strut_err) = (0.0f64, 0.0f64);
    let (mut mode_differ, mut confirm_differ, mut not_finite, mut n) = (0u32, 0u32, 0u32, 0u32);
    let (mut host_confirm, mut fw_confirm) = (None, None);
    let n_struts = usize::from(s.n_struts);
    while s.next(&mut rec) {
        let before = confirmed(fsw).0;
        let t0 = clock.now();
        let cmd = step(fsw, &rec.frame);
        let t1 = clock.now();
        let (after, fractured) = confirmed(fsw);
        // What a telemetry task does after the step (outside the measured window).
        while fsw.drain_events(&mut events) > 0 {
            n_events += 1;
        }
        let kind = if after != before {
            "r"
        } else if rec.frame.tick % 10 == 0 {
            "a"
        } else {
            "m"
        };
        say!("i {} {}", kind, Clock::instructions(t0, t1));
        let r = &rec.reference;
        for (a, b) in cmd.gimbal_rate_cmd_rad_s.iter().zip(r.gimbal_rate_cmd_rad_s.iter()) {
            gimbal_err = gimbal_err.max(abs(f64::from(*a) - *b));
        }
        for (a, b) in cmd.strut_force_cmd_n.iter().zip(r.strut_force_cmd_n.iter()).take(n_struts) {
            strut_err = strut_err.max(abs(f64::from(*a) - f64::from(*b)));
        }
        if r.mode != Some(cmd.mode) {
            mode_differ += 1;
        }
        if (after, fractured) != (r.confirmed, r.fractured) {
            confirm_differ += 1;
        }
        if after != 0 && fw_confirm.is_none() {
            fw_confirm = Some(rec.frame.tick);
        }
        if r.confirmed != 0 && host_confirm.is_none() {
            host_confirm = Some(rec.frame.tick);
        }
        if !cmd.is_finite() {
            not_finite += 1;
        }
        n += 1;
    }
    let complete = n == s.count;
    say!(
        "agree {} ticks {} gimbal_err_bits {} strut_err_bits {} mode_differ {} confirm_differ {} host_confirm {} fw_confirm {} not_finite {} event_batches {}",
        name,
        n,
        gimbal_err.to_bits(),
        strut_err.to_bits(),
        mode_differ,
        confirm_differ,
        host_confirm.map_or(-1, |t| t as i64),
        fw_confirm.map_or(-1, |t| t as i64),
        not_finite,
        n_events
    );
    complete
        && n > 0
        && gimbal_err <= GIMBAL_RATE_TOLERANCE_RAD_S
        && strut_err <= STRUT_FORCE_TOLERANCE_N
        && mode_differ == 0
        && confirm_differ == 0
        && not_finite == 0
}
