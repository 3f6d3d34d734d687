//! # vip-msgs
//!
//! The messages between the plant and the flight software when they run in separate
//! processes (software in the loop): `no_std`, no heap, plain data.
//!
//! ```text
//!   plant  --Handshake-->   node      protocol version, configuration hash, rates
//!   plant  <--Handshake--   node
//!   plant  --SensorMsg-->   node      one per base tick (also PROBE and STOP)
//!   plant  <--ReplyMsg---   node      CommandMsg + TelemetryMsg, same tick
//! ```
//!
//! Every type is `#[repr(C)]`, `Copy`, fixed size, without pointers, with its padding
//! written out as `_pad` fields (so no byte on the wire is uninitialised). With the
//! `iceoryx2` feature each also derives iceoryx2's `ZeroCopySend` and pins its type name
//! (a changed layout gets a new name, `...V2`, and the services refuse to open).
//!
//! Numbers are `f64`: the link carries the host simulation's values bit for bit.
//! Sequence numbers (`seq`) count messages per direction from 0 and are checked by the
//! receiver: a gap is a lost message, a repeat a duplicate, a step back a reordering.
//!
//! [`stream`] holds the other plain-data format between the host and the flight
//! software: the recorded stream of sensor frames (in `f32`) and host commands that
//! `fsw-sim record` writes and the Cortex-M4F firmware reads.
#![no_std]
// The ZeroCopySend and Pod derives write `unsafe impl`s (the traits promise the type
// is plain data, which the `repr(C)`, pointer-free, padding-free fields guarantee; the
// Pod derive checks the absence of padding at compile time).
#![cfg_attr(not(any(feature = "iceoryx2", feature = "bytemuck")), deny(unsafe_code))]
#![cfg_attr(any(feature = "iceoryx2", feature = "bytemuck"), allow(unsafe_code))]
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]

pub mod serial;
pub mod stream;

#[cfg(feature = "bytemuck")]
pub use bytemuck;
#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::ZeroCopySend;

/// Version of the link protocol; both sides must agree (checked in the handshake).
///
/// 2: the configuration hash is a canonical serialisation (no language's debug text), and
/// the plant publishes a read-only telemetry tap ([`TruthMsg`] among it).
pub const PROTOCOL_VERSION: u32 = 2;
/// Strut slots in every message (the eight-strut platform; `n_struts` says how many are used).
pub const MAX_STRUTS: usize = 8;
/// Control moment gyros.
pub const NUM_CMGS: usize = 4;
/// Event entries one telemetry message carries (more in one tick are counted in `events_lost`).
pub const EVENT_CAPACITY: usize = 8;

/// `SensorMsg::valid` bits: which sensors produced a fresh sample this tick.
pub mod valid {
    /// Star tracker.
    pub const STAR: u32 = 1 << 0;
    /// Bus gyro.
    pub const BUS_GYRO: u32 = 1 << 1;
    /// Up-platform gyro.
    pub const UP_GYRO: u32 = 1 << 2;
    /// Strut length encoders and load cells.
    pub const STRUTS: u32 = 1 << 3;
}

/// What a [`SensorMsg`] asks of the node.
pub mod frame_kind {
    /// A base tick: step the flight software, reply with its command.
    pub const TICK: u32 = 0;
    /// No reply came in time: say what you have sent (a [`super::reply_kind::PROBE_ACK`]).
    pub const PROBE: u32 = 1;
    /// The run is over: acknowledge and exit.
    pub const STOP: u32 = 2;
}

/// What a [`ReplyMsg`] is.
pub mod reply_kind {
    /// The command of a tick.
    pub const COMMAND: u32 = 0;
    /// The answer to a probe (no command).
    pub const PROBE_ACK: u32 = 1;
    /// The answer to a stop.
    pub const STOP_ACK: u32 = 2;
}

/// Which side sent a [`Handshake`].
pub mod role {
    /// The plant process.
    pub const PLANT: u32 = 1;
    /// The flight-software node.
    pub const NODE: u32 = 2;
}

/// Health of a strut as the flight software sees it (`TelemetryMsg::strut_health`).
pub mod health {
    /// Healthy (or not monitored: the baseline controller reports every strut healthy).
    pub const HEALTHY: u8 = 0;
    /// A fault suspected, not yet confirmed.
    pub const SUSPECT: u8 = 1;
    /// Confirmed fractured.
    pub const FRACTURED: u8 = 2;
    /// Confirmed stuck.
    pub const STUCK: u8 = 3;
    /// Confirmed actuator lost (a passive spring and damper).
    pub const ACTUATOR_LOST: u8 = 4;
    /// Confirmed stiffness loss.
    pub const STIFFNESS_LOSS: u8 = 5;
    /// Confirmed damping loss.
    pub const DAMPING_LOSS: u8 = 6;
    /// Not judged: one of its sensors is isolated as faulty (the strut itself is taken as healthy).
    pub const SENSOR_FAULT: u8 = 7;
}

/// The sensor readings of one base tick, plus the ground's target attitude.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend), type_name("VipSensorMsgV1"))]
#[repr(C)]
pub struct SensorMsg {
    /// Link sequence number of this message (plant to node), from 0.
    pub seq: u64,
    /// Base-tick counter.
    pub tick: u64,
    /// [`frame_kind`].
    pub kind: u32,
    /// [`valid`] bits.
    pub valid: u32,
    /// Time of the samples, s.
    pub time_s: f64,
    /// Star tracker `q_inertial_from_bus`, `[w, x, y, z]`.
    pub star_q_inertial_from_bus: [f64; 4],
    /// Bus gyro, bus frame, rad/s.
    pub omega_bus_rad_s: [f64; 3],
    /// Up-platform gyro, up frame, rad/s.
    pub omega_up_rad_s: [f64; 3],
    /// Strut length encoders, m.
    pub strut_length_m: [f64; MAX_STRUTS],
    /// Strut load cells, N.
    pub strut_force_n: [f64; MAX_STRUTS],
    /// Gimbal angle encoders, rad.
    pub gimbal_angle_rad: [f64; NUM_CMGS],
    /// Gimbal rate sensors, rad/s.
    pub gimbal_rate_rad_s: [f64; NUM_CMGS],
    /// Ground command: the target attitude `q_inertial_from_target`, `[w, x, y, z]`.
    pub target_q_inertial_from_target: [f64; 4],
    /// Struts in use.
    pub n_struts: u8,
    /// Padding.
    pub _pad: [u8; 7],
}

/// The actuator commands of one base tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend), type_name("VipCommandMsgV1"))]
#[repr(C)]
pub struct CommandMsg {
    /// Tick of the frame this command answers.
    pub tick: u64,
    /// Gimbal rate commands, rad/s.
    pub gimbal_rate_cmd_rad_s: [f64; NUM_CMGS],
    /// Strut actuator force commands, N.
    pub strut_force_cmd_n: [f64; MAX_STRUTS],
    /// Torque the attitude law asked, up frame, N m.
    pub torque_cmd_up_nm: [f64; 3],
    /// Singularity measure of the CMG cluster.
    pub singularity_measure: f64,
    /// Controller mode (the flight software's `Mode` as a number).
    pub mode: u8,
    /// Padding.
    pub _pad: [u8; 7],
}

/// One entry of the flight software's event log.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend), type_name("VipEventEntryV1"))]
#[repr(C)]
pub struct EventEntry {
    /// Tick of the event.
    pub tick: u64,
    /// Event-specific values (e.g. a residual and its threshold).
    pub values: [f64; 2],
    /// Event code.
    pub code: u16,
    /// Severity: 0 info, 1 warning, 2 error.
    pub severity: u8,
    /// Strut concerned (1-based), 0 for none.
    pub strut: u8,
    /// Padding.
    pub _pad: [u8; 4],
}

/// Telemetry of one base tick: mode, strut health, the new events.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend), type_name("VipTelemetryMsgV1"))]
#[repr(C)]
pub struct TelemetryMsg {
    /// Base tick this telemetry describes (the tick of the frame answered).
    pub tick: u64,
    /// Events of this tick that did not fit in `events`.
    pub events_lost: u32,
    /// Controller mode.
    pub mode: u8,
    /// Entries of `events` in use.
    pub n_events: u8,
    /// Padding.
    pub _pad: [u8; 2],
    /// [`health`] per strut.
    pub strut_health: [u8; MAX_STRUTS],
    /// New events, the first `n_events` used.
    pub events: [EventEntry; EVENT_CAPACITY],
}

impl TelemetryMsg {
    /// The events in use.
    pub fn events(&self) -> &[EventEntry] {
        let n = usize::from(self.n_events).min(EVENT_CAPACITY);
        self.events.get(..n).unwrap_or(&[])
    }

    /// Appends an event; a full message counts it in `events_lost` and returns it back.
    pub fn push_event(&mut self, e: EventEntry) -> Result<(), EventEntry> {
        match self.events.get_mut(usize::from(self.n_events)) {
            Some(slot) => {
                *slot = e;
                self.n_events = self.n_events.saturating_add(1);
                Ok(())
            }
            None => {
                self.events_lost = self.events_lost.saturating_add(1);
                Err(e)
            }
        }
    }
}

/// The node's answer to one [`SensorMsg`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend), type_name("VipReplyMsgV1"))]
#[repr(C)]
pub struct ReplyMsg {
    /// Link sequence number of this message (node to plant), from 0.
    pub seq: u64,
    /// `seq` of the frame answered.
    pub frame_seq: u64,
    /// Replies the node has handed to the link so far, this one included (a probe's
    /// answer tells a reply lost on the way from one never sent).
    pub replies_sent: u64,
    /// [`reply_kind`].
    pub kind: u32,
    /// Padding.
    pub _pad: u32,
    /// The command (for [`reply_kind::COMMAND`]).
    pub command: CommandMsg,
    /// The tick's mode, strut health and new events (for [`reply_kind::COMMAND`]).
    pub telemetry: TelemetryMsg,
}

/// What each side announces before tick 0; the plant refuses a node that disagrees.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend), type_name("VipHandshakeV1"))]
#[repr(C)]
pub struct Handshake {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol_version: u32,
    /// [`role`] of the sender.
    pub role: u32,
    /// Configuration hash of what the sender loaded (FNV-1a 64, see [`fnv1a64`]).
    pub config_hash: u64,
    /// Base tick rate, Hz.
    pub base_rate_hz: f64,
    /// Attitude loop rate, Hz.
    pub attitude_rate_hz: f64,
    /// Base ticks the run will have.
    pub n_ticks: u64,
    /// Process id of the sender.
    pub pid: u32,
    /// Struts in use.
    pub n_struts: u8,
    /// 0 lockstep, 1 real time, [`REALTIME_BUSY`] real time busy-waiting (the node paces
    /// its waits by it; not compared).
    pub realtime: u8,
    /// Padding.
    pub _pad: [u8; 2],
}

/// The plant's true state at one base tick, for ground tools (the telemetry tap; the
/// flight software never sees it). Published after the tick's exchange.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend), type_name("VipTruthMsgV1"))]
#[repr(C)]
pub struct TruthMsg {
    /// Base-tick counter (the tick of the frame sent at this time).
    pub tick: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// True bus attitude `q_inertial_from_bus`, `[w, x, y, z]`.
    pub q_inertial_from_bus: [f64; 4],
    /// True bus angular rate, bus frame, rad/s.
    pub omega_bus_rad_s: [f64; 3],
    /// Attitude error: rotation vector of the rotation from the target to the bus, deg.
    pub attitude_error_deg: [f64; 3],
    /// Up-platform position minus its reference position, bus frame, m.
    pub up_offset_m: [f64; 3],
    /// Up-platform attitude relative to the bus, rotation vector, bus frame, rad.
    pub up_rotation_rad: [f64; 3],
    /// True strut lengths, m.
    pub strut_length_m: [f64; MAX_STRUTS],
    /// True strut axial forces (tension positive), N.
    pub strut_force_n: [f64; MAX_STRUTS],
    /// True gimbal angles, rad.
    pub gimbal_angle_rad: [f64; NUM_CMGS],
    /// True gimbal rates, rad/s.
    pub gimbal_rate_rad_s: [f64; NUM_CMGS],
    /// Torque the struts apply to the bus about its centre of mass, bus frame, N m.
    pub bus_torque_nm: [f64; 3],
    /// Struts in use.
    pub n_struts: u8,
    /// Padding.
    pub _pad: [u8; 7],
}

/// `Handshake::realtime` of a plant pacing in real time that busy-waits (the node should
/// too: poll without pause, never sleep; a core each).
pub const REALTIME_BUSY: u8 = 2;

/// FNV-1a 64-bit offset basis.
pub const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// Continues an FNV-1a 64 hash `h` over `bytes` (start from [`FNV_OFFSET`]). Stable
/// across builds and machines, so both sides compute the same configuration hash.
pub const fn fnv1a64(mut h: u64, bytes: &[u8]) -> u64 {
    let mut i = 0;
    while i < bytes.len() {
        // `i < len`: in bounds (a const fn cannot use iterators).
        #[allow(clippy::indexing_slicing)]
        let b = bytes[i];
        h ^= b as u64;
        h = h.wrapping_mul(FNV_PRIME);
        i += 1;
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_is_padding_free() {
        use core::mem::size_of;
        assert_eq!(size_of::<SensorMsg>(), 8 * 2 + 4 * 2 + 8 * (1 + 4 + 3 + 3 + 2 * MAX_STRUTS + 2 * NUM_CMGS + 4) + 8);
        assert_eq!(size_of::<EventEntry>(), 32);
        assert_eq!(size_of::<CommandMsg>(), 8 * (1 + NUM_CMGS + MAX_STRUTS + 3 + 1) + 8);
        assert_eq!(size_of::<TelemetryMsg>(), 16 + MAX_STRUTS + 32 * EVENT_CAPACITY);
        assert_eq!(size_of::<Handshake>(), 48);
        assert_eq!(size_of::<TruthMsg>(), 8 * (2 + 4 + 3 * 4 + 2 * MAX_STRUTS + 2 * NUM_CMGS + 3) + 8);
    }

    #[test]
    fn fnv_reference_values() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(fnv1a64(FNV_OFFSET, b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(FNV_OFFSET, b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(FNV_OFFSET, b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn full_event_log_is_counted() {
        let mut t = TelemetryMsg::default();
        for i in 0..EVENT_CAPACITY as u64 {
            assert!(t.push_event(EventEntry { tick: i, ..EventEntry::default() }).is_ok());
        }
        assert!(t.push_event(EventEntry::default()).is_err());
        assert_eq!((t.events().len(), t.events_lost), (EVENT_CAPACITY, 1));
    }
}
