//! The boundary between the plant and the flight software, [`FswLink`], and everything
//! behind it. `run::run_with` steps the plant and calls [`FswLink::exchange`] once per
//! base tick; what answers is one of these:
//!
//! ```text
//!   host.rs        HostFsw: one flight-software tick as every link hosts it
//!                  (target if changed, step, telemetry: tick, mode, strut health, events)
//!   in_process.rs  InProcess: HostFsw called directly (`fsw-sim run`)
//!   iceoryx/       the plant's IoxLink and the node process over iceoryx2 (`fsw-sim sil`)
//!   messages.rs    frame, command and handshake as the vip-msgs wire types, the configuration hash
//!   layout.rs      the messages' wire layout as data; the C header, Python mirrors, doc tables
//!   dictionary.rs  the ground dictionary (commands, messages, events, enumerations) as JSON
//!   wire.rs        Wire: a transport's one end (send one type, receive the other), Wait
//!   socket.rs      SocketWire: a Wire over a Unix-domain stream socket
//!   pil/           PilLink: the flight software on a Cortex-M4F under QEMU, over its UART
//!                  (`fsw-sim pil`; framing in vip_msgs::serial), the target's timing figures
//!   serve.rs       the node's loop over any Wire (the iceoryx2 node, the bench's peer)
//!   inject.rs      Injector: link faults (drop, dup, reorder, hang, die) around any Wire
//!   record.rs      Recorder: the firmware's stream recorded around any FswLink
//!   timing.rs      round-trip percentiles and the typed timing figures
//!   bench.rs       the link benchmark's measurements (ping-pong, paced, WireLink)
//!   child.rs       a child process killed and reaped on drop
//! ```
//!
//! Between processes (`docs/sil.md`), per run:
//!
//! ```text
//!   plant (IoxLink)                         node (serve + HostFsw)
//!     hello: Handshake          ------->
//!                               <-------    hello: Handshake (both compare: version, hash, rates)
//!     tick k: SensorMsg         ------->    HostFsw::step
//!                               <-------    ReplyMsg: command k, telemetry k
//!     (no reply in time) probe  ------->
//!                               <-------    probe ack: replies sent so far
//!     stop                      ------->
//!                               <-------    stop ack; the node exits
//! ```
//!
//! Nothing here runs the plant: the closed loop is `run`, which uses this module, and the
//! commands that compose the two are in `cli`.

pub mod bench;
pub mod child;
pub mod dictionary;
pub mod host;
pub mod iceoryx;
pub mod in_process;
pub mod inject;
pub mod layout;
pub mod messages;
pub mod pil;
pub mod record;
pub mod serve;
pub mod socket;
pub mod timing;
pub mod wire;

use nalgebra::UnitQuaternion;
use vip_fsw::{ActuatorCommand, Command, CommandCounters, Reject, SensorFrame};

pub use in_process::InProcess;

/// The flight software seen from the plant: per base tick, the sensor frame and the
/// ground's target attitude in, the command out. An error (a broken link) stops the
/// run; the outputs written so far are marked incomplete.
pub trait FswLink {
    /// The command for `frame` (tick `frame.tick`).
    fn exchange(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>>;

    /// Hands a ground command to the flight software at `now_tick`, before the exchange
    /// of that tick: `Ok` with the flight software's answer (accepted, or refused with
    /// its reason), an error if the link carries no commands (by default: only the
    /// in-process link does so far).
    fn submit(&mut self, cmd: Command, now_tick: u64) -> anyhow::Result<Result<(), Reject>> {
        let _ = (cmd, now_tick);
        anyhow::bail!("this flight-software link carries no commands")
    }

    /// The flight software's command counters, if the link reports them.
    fn command_counters(&self) -> Option<CommandCounters> {
        None
    }

    /// The flight software's telemetry of the last exchange (mode, strut health, new
    /// events), if the link carries it.
    fn telemetry(&self) -> Option<&vip_msgs::TelemetryMsg> {
        None
    }

    /// The link's timing for `summary.json` under `"realtime"` (none by default, so the
    /// summary stays that of the single-process run).
    fn realtime_summary(&self) -> Option<timing::TimingFigures> {
        None
    }

    /// The target's timing for `summary.json` under `"target"` (processor in the loop
    /// only: instructions per tick on the board, the worst tick, deadline misses).
    fn target_summary(&self) -> Option<pil::TargetFigures> {
        None
    }

    /// Whether the link takes the plant's truth of every tick ([`FswLink::truth`]); no by
    /// default, so a run without a tap computes nothing more.
    fn wants_truth(&self) -> bool {
        false
    }

    /// The plant's true state at the tick just exchanged (the SIL link's telemetry tap).
    fn truth(&mut self, _truth: &vip_msgs::TruthMsg) {}
}
