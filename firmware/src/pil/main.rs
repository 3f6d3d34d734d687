//! Processor-in-the-loop firmware (`vip-pil`): the flight software of `vip-fsw` in `f32`
//! on the Cortex-M4F, in the closed loop with the plant on the host (`fsw-sim pil`),
//! over UART0 ([`uart`]) with the framing of `vip_msgs::serial`.
//!
//! ```text
//!   host                                  board (this binary)
//!     HELLO (params hash, controller) -->   compares the hash with its own table's
//!                                     <--   HELLO_ACK (accepted, its hash, count resolution)
//!     TICK k (SensorMsg, f64)         -->   to f32, target if changed, step (counted)
//!                                     <--   REPLY k (command, telemetry, instructions)
//!     STOP                            -->
//!                                     <--   STOP_ACK; semihosting exit 0
//! ```
//!
//! A frame that fails its CRC, whose length is damaged, that is out of sequence or not
//! expected is answered with a NAK (the host stops the run on it). The controller is
//! the one the hello names: the fault-aware controller or the baseline, both built from
//! the one parameter table [`params`] (the baseline from its `base` part). The step is
//! bracketed by SysTick readings ([`cycles`]); receiving, converting and answering are
//! outside the count.
//!
//! Shares `cycles.rs`, `params.rs` and `stack.rs` with the stream-replay firmware
//! (`src/main.rs`), which stays as it is.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

#[path = "../cycles.rs"]
mod cycles;
#[path = "../params.rs"]
mod params;
mod uart;
// The no-panic proof covers this binary too (`firmware/no-panic`).
#[cfg(feature = "panic-never")]
#[path = "../panic_never.rs"]
mod panic_never;

use cortex_m_rt::entry;
use cortex_m_semihosting::debug::{self, EXIT_FAILURE, EXIT_SUCCESS};
use cortex_m_semihosting::hprintln;
use nalgebra::{Quaternion, UnitQuaternion};
#[cfg(all(feature = "panic-halt", not(feature = "panic-never")))]
use panic_halt as _;
#[cfg(not(any(feature = "panic-halt", feature = "panic-never")))]
use panic_semihosting as _;
use vip_fsw::consts::EVENT_LOG_CAPACITY;
use vip_fsw::events::Event;
use vip_fsw::{ActuatorCommand, BaselineController, FaultAwareController, SensorFrame, StrutDecision};
use vip_msgs::bytemuck;
use vip_msgs::serial::{self, Decoder, PilHello, PilHelloAck, PilNak, PilReply, kind, nak, tick_kind};
use vip_msgs::{CommandMsg, EVENT_CAPACITY, EventEntry, SensorMsg, TelemetryMsg, health, valid};

use cycles::Clock;
use uart::Uart;

/// The hash of the parameter table this firmware is built with (the hello compares it).
const PARAMS_HASH: u64 = serial::params_table_hash(include_bytes!("../params.rs"));

/// The controller the hello asked for.
#[allow(clippy::large_enum_variant)] // one value for the whole run, on the stack
enum Fsw {
    FaultAware(FaultAwareController<f32, EVENT_LOG_CAPACITY>),
    Baseline(BaselineController<f32>),
}

#[entry]
fn main() -> ! {
    let ok = run();
    debug::exit(if ok { EXIT_SUCCESS } else { EXIT_FAILURE });
    #[allow(clippy::empty_loop)]
    loop {}
}

/// The board's end of the link: frames out, counted by sequence number.
struct Link {
    uart: Uart,
    tx_seq: u32,
    buf: [u8; serial::MAX_FRAME],
    refused: u32,
}

impl Link {
    fn send(&mut self, k: u8, payload: &[u8]) {
        if let Ok(n) = serial::encode(k, self.tx_seq, payload, &mut self.buf) {
            let Link { uart, buf, .. } = self;
            uart.write_all(buf.get(..n).unwrap_or(&[]));
            self.tx_seq = self.tx_seq.wrapping_add(1);
        }
    }

    fn nak(&mut self, reason: u32, expected_seq: u32, seq: u32) {
        self.refused = self.refused.saturating_add(1);
        let m = PilNak { reason, expected_seq, seq, refused: self.refused };
        self.send(kind::NAK, bytemuck::bytes_of(&m));
    }
}

/// What a received frame asks next (one at a time, on the stack: no boxing wanted).
#[allow(clippy::large_enum_variant)]
enum Request {
    Hello(PilHello),
    Tick(SensorMsg),
    Stop,
}

#[inline(never)]
fn run() -> bool {
    let Some(cp) = cortex_m::Peripherals::take() else { return false };
    let Some(uart) = Uart::take() else { return false };
    let clock = Clock::start(cp.SYST);
    let t0 = clock.now();
    let t1 = clock.now();
    let overhead = Clock::instructions(t0, t1);
    let mut link = Link { uart, tx_seq: 0, buf: [0; serial::MAX_FRAME], refused: 0 };
    let mut dec = Decoder::new();
    let mut rx_seq: u32 = 0;
    let mut fsw: Option<Fsw> = None;
    let mut target = [1.0f64, 0.0, 0.0, 0.0];
    loop {
        let byte = link.uart.read_byte();
        dec.push(byte);
        while let Some(r) = dec.decode() {
            let req = match r {
                Err(serial::SerialError::Length { .. }) => {
                    link.nak(nak::LENGTH, rx_seq, 0);
                    continue;
                }
                Err(_) => {
                    link.nak(nak::CRC, rx_seq, 0);
                    continue;
                }
                Ok(f) => {
                    if f.seq != rx_seq {
                        let s = f.seq;
                        link.nak(nak::SEQUENCE, rx_seq, s);
                        continue;
                    }
                    let (k, seq) = (f.kind, f.seq);
                    let req = match k {
                        kind::HELLO => read_pod::<PilHello>(f.payload).map(Request::Hello),
                        kind::TICK => read_pod::<SensorMsg>(f.payload).map(Request::Tick),
                        kind::STOP if f.payload.is_empty() => Some(Request::Stop),
                        _ => None,
                    };
                    rx_seq = rx_seq.wrapping_add(1);
                    match req {
                        Some(r) => r,
                        None => {
                            link.nak(nak::UNEXPECTED, rx_seq, seq);
                            continue;
                        }
                    }
                }
            };
            match req {
                Request::Hello(h) => {
                    let accepted = h.protocol_version == serial::PIL_PROTOCOL_VERSION && h.params_hash == PARAMS_HASH;
                    fsw = if accepted { make(h.controller) } else { None };
                    let ack = PilHelloAck {
                        protocol_version: serial::PIL_PROTOCOL_VERSION,
                        accepted: u32::from(fsw.is_some()),
                        params_hash: PARAMS_HASH,
                        instructions_resolution: cycles::INSTRUCTIONS_PER_COUNT,
                        instructions_overhead: overhead,
                    };
                    link.send(kind::HELLO_ACK, bytemuck::bytes_of(&ack));
                    if fsw.is_none() {
                        hprintln!(
                            "pil: hello refused (protocol {}, parameter table {:016x}, this board's {:016x})",
                            h.protocol_version,
                            h.params_hash,
                            PARAMS_HASH
                        );
                    }
                }
                Request::Tick(m) => match &mut fsw {
                    Some(fsw) => {
                        let reply = tick(fsw, &m, &mut target, &clock);
                        link.send(kind::REPLY, bytemuck::bytes_of(&reply));
                    }
                    None => link.nak(nak::UNEXPECTED, rx_seq, rx_seq.wrapping_sub(1)),
                },
                Request::Stop => {
                    link.send(kind::STOP_ACK, &[]);
                    return link.refused == 0;
                }
            }
        }
    }
}

/// A payload as the plain-data type `T`, if it has `T`'s size.
fn read_pod<T: bytemuck::Pod>(payload: &[u8]) -> Option<T> {
    (payload.len() == core::mem::size_of::<T>()).then(|| bytemuck::pod_read_unaligned(payload))
}

/// The controller the hello names, from the parameter table.
#[inline(never)]
fn make(controller: u8) -> Option<Fsw> {
    let p = params::params();
    match controller {
        serial::controller::FAULT_AWARE => FaultAwareController::new(&p).ok().map(Fsw::FaultAware),
        serial::controller::BASELINE => BaselineController::new(&p.base).ok().map(Fsw::Baseline),
        _ => None,
    }
}

/// One base tick, out of line so that the SysTick readings bracket exactly the step.
#[inline(never)]
fn step(fsw: &mut Fsw, frame: &SensorFrame<f32>) -> ActuatorCommand<f32> {
    match fsw {
        Fsw::FaultAware(c) => c.step(frame),
        Fsw::Baseline(c) => c.step(frame),
    }
}

/// Confirmed struts as a bit mask (none for the baseline).
fn confirmed(fsw: &Fsw) -> u8 {
    let Fsw::FaultAware(c) = fsw else { return 0 };
    c.telemetry().confirmed.iter().enumerate().take(8).fold(0u8, |m, (i, k)| if k.is_some() { m | (1 << i) } else { m })
}

fn f32s<const N: usize>(a: &[f64; N]) -> [f32; N] {
    a.map(|x| x as f32)
}

fn f64s<const N: usize>(a: &[f32; N]) -> [f64; N] {
    a.map(f64::from)
}

/// The strut health code of a decision (as the host's `health_code`).
fn health_code(d: StrutDecision) -> u8 {
    match d {
        StrutDecision::Healthy => health::HEALTHY,
        StrutDecision::SensorFault => health::SENSOR_FAULT,
        StrutDecision::Suspect => health::SUSPECT,
        StrutDecision::Fractured => health::FRACTURED,
        StrutDecision::Stuck => health::STUCK,
        StrutDecision::ActuatorLost => health::ACTUATOR_LOST,
        StrutDecision::StiffnessLoss => health::STIFFNESS_LOSS,
        StrutDecision::DampingLoss => health::DAMPING_LOSS,
    }
}

/// A tick: the frame in `f32`, the target if it changed (before the step, as on the
/// host), the counted step, the reply.
#[inline(never)]
fn tick(fsw: &mut Fsw, m: &SensorMsg, target: &mut [f64; 4], clock: &Clock) -> PilReply {
    let frame = SensorFrame {
        tick: m.tick,
        time_s: m.time_s as f32,
        star_q_inertial_from_bus: f32s(&m.star_q_inertial_from_bus),
        star_fresh: m.valid & valid::STAR != 0,
        omega_bus_rad_s: f32s(&m.omega_bus_rad_s),
        bus_gyro_fresh: m.valid & valid::BUS_GYRO != 0,
        omega_up_rad_s: f32s(&m.omega_up_rad_s),
        up_gyro_fresh: m.valid & valid::UP_GYRO != 0,
        strut_length_m: f32s(&m.strut_length_m),
        strut_force_n: f32s(&m.strut_force_n),
        n_struts: m.n_struts,
        struts_fresh: m.valid & valid::STRUTS != 0,
        gimbal_angle_rad: f32s(&m.gimbal_angle_rad),
        gimbal_rate_rad_s: f32s(&m.gimbal_rate_rad_s),
    };
    if m.target_q_inertial_from_target != *target {
        *target = m.target_q_inertial_from_target;
        let [w, i, j, k] = f32s(target);
        let q = UnitQuaternion::new_normalize(Quaternion::new(w, i, j, k));
        match fsw {
            Fsw::FaultAware(c) => c.set_target(q),
            Fsw::Baseline(c) => c.set_target(q),
        }
    }
    let before = confirmed(fsw);
    let t0 = clock.now();
    let cmd = step(fsw, &frame);
    let t1 = clock.now();
    let instructions = Clock::instructions(t0, t1);
    let after = confirmed(fsw);
    let kind = if after != before {
        tick_kind::RECONFIGURE
    } else if m.tick.is_multiple_of(10) {
        tick_kind::ATTITUDE
    } else {
        tick_kind::MONITOR
    };
    let mut telemetry = TelemetryMsg { tick: m.tick, mode: cmd.mode as u8, ..TelemetryMsg::default() };
    if let Fsw::FaultAware(c) = fsw {
        for (slot, d) in telemetry.strut_health.iter_mut().zip(c.fdi().decisions()) {
            *slot = health_code(d);
        }
        let mut buf = [Event::<f32>::blank(); EVENT_CAPACITY];
        let n = c.drain_events(&mut buf);
        for e in buf.iter().take(n) {
            let entry = EventEntry {
                tick: e.tick,
                values: f64s(&e.values),
                code: u16::from(e.code.code()),
                severity: e.severity as u8,
                strut: e.strut,
                _pad: [0; 4],
            };
            let _ = telemetry.push_event(entry);
        }
    }
    let command = CommandMsg {
        tick: cmd.tick,
        gimbal_rate_cmd_rad_s: f64s(&cmd.gimbal_rate_cmd_rad_s),
        strut_force_cmd_n: f64s(&cmd.strut_force_cmd_n),
        torque_cmd_up_nm: f64s(&cmd.torque_cmd_up_nm),
        singularity_measure: f64::from(cmd.singularity_measure),
        mode: cmd.mode as u8,
        _pad: [0; 7],
    };
    PilReply { command, telemetry, instructions, tick_kind: kind, _pad: [0; 3] }
}
