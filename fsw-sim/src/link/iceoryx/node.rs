//! The flight-software node: `fsw-sim node SCENARIO --link TAG`.
//!
//! Opens the run's link, exchanges handshakes (and refuses a plant that disagrees),
//! then answers every frame: a tick with the controller's command and telemetry, a
//! probe with the count of replies sent, a stop by exiting. The controller is the one
//! the scenario names ([`crate::run::controller`]). It exits when its plant is gone
//! (a child: its parent changed; external: the plant's process no longer exists).
//!
//! `--inject` (tests only) makes the node misbehave at one tick: drop, duplicate or
//! reorder its reply, hang, die, or announce a wrong protocol version or hash.

use std::path::Path;
use std::str::FromStr;
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow, bail};
use nalgebra::UnitQuaternion;
use vip_msgs::{ReplyMsg, TelemetryMsg, frame_kind, reply_kind, role};

use super::services::{self as link, NodeEndpoint, Side, Wait};
use crate::link::messages::{command_to_msg, handshake, handshake_mismatch, msg_to_frame};

/// A fault the node injects (tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Inject {
    /// The reply to tick K is lost (counted as sent, never delivered).
    Drop(u64),
    /// The reply to tick K is delivered twice.
    Dup(u64),
    /// After the reply to tick K, the previous reply is delivered again (arrives out of order).
    Reorder(u64),
    /// At tick K the node stops answering (alive, silent).
    Hang(u64),
    /// At tick K the node aborts.
    Die(u64),
    /// The handshake announces another protocol version.
    BadVersion,
    /// The handshake announces another configuration hash.
    BadHash,
}

impl FromStr for Inject {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let tick = |v: &str| v.parse::<u64>().map_err(|e| format!("--inject {s}: tick {v:?}: {e}"));
        match s.split_once(':') {
            Some(("drop", k)) => Ok(Inject::Drop(tick(k)?)),
            Some(("dup", k)) => Ok(Inject::Dup(tick(k)?)),
            Some(("reorder", k)) => Ok(Inject::Reorder(tick(k)?)),
            Some(("hang", k)) => Ok(Inject::Hang(tick(k)?)),
            Some(("die", k)) => Ok(Inject::Die(tick(k)?)),
            None if s == "bad-version" => Ok(Inject::BadVersion),
            None if s == "bad-hash" => Ok(Inject::BadHash),
            _ => Err(format!("--inject {s}: expected drop:K, dup:K, reorder:K, hang:K, die:K, bad-version or bad-hash")),
        }
    }
}

/// Options of `fsw-sim node`.
#[derive(Debug, Clone)]
pub struct NodeOptions {
    /// The run's link tag (printed by the plant).
    pub tag: String,
    /// Started by the plant (exit when the parent changes).
    pub child: bool,
    /// Fault to inject.
    pub inject: Option<Inject>,
    /// How long to poll for the next frame before blocking.
    pub spin: Duration,
}

/// Real time: sleep until this long before the next frame is due ([`link::Schedule`]),
/// then poll ...
pub const GUARD: Duration = Duration::from_micros(150);
/// ... until this long after it, then block again.
pub const SPIN_AFTER: Duration = Duration::from_micros(300);

/// Runs the node until the plant stops it.
pub fn run(scenario: &Path, opts: &NodeOptions) -> anyhow::Result<()> {
    link::check_tag(&opts.tag)?;
    let scn = crate::input::scenario::load_scenario(scenario)?;
    let parent = opts.child.then(std::os::unix::process::parent_id);
    // Dropped after the endpoint: the last one out (a plant that died) removes the run's files.
    let _sweep = link::PrefixSweep::new(&opts.tag)?;
    let ep = NodeEndpoint::new(&opts.tag, Side::Node, Duration::from_secs(if opts.child { 20 } else { 120 }))?;
    let mut mine = handshake(&scn, role::NODE, false)?;
    match opts.inject {
        Some(Inject::BadVersion) => mine.protocol_version += 1,
        Some(Inject::BadHash) => mine.config_hash ^= 0x5a5a,
        _ => {}
    }
    let mut alive = || plant_alive(parent, None);
    ep.send_hello(mine)?;
    let theirs =
        ep.receive_hello(Duration::from_secs(60), &mut alive)?.ok_or_else(|| anyhow!("no handshake from the plant within 60 s"))?;
    if theirs.role != role::PLANT {
        bail!("handshake refused: the peer says it is role {}, not the plant", theirs.role);
    }
    if let Some(why) = handshake_mismatch(&mine, &theirs) {
        bail!("handshake refused: the plant has {why}");
    }
    let realtime = theirs.realtime != 0;
    let period = Duration::from_secs_f64(1.0 / theirs.base_rate_hz);
    let plant_pid = (!opts.child).then_some(theirs.pid);
    let mut alive = || plant_alive(parent, plant_pid);

    let mut fsw =
        crate::fsw::controllers::controller(scn.controller, &scn.config, &scn.fault_aware).context("the node's flight software")?;
    let mut target = UnitQuaternion::identity();
    let (mut rx_seq, mut tx_seq, mut overwritten) = (0u64, 0u64, 0u64);
    let mut previous: Option<ReplyMsg> = None;
    let mut schedule = link::Schedule::new(period);
    let mut next_tick = 0;
    loop {
        let now = Instant::now();
        let plan = match schedule.due(next_tick) {
            Some(due) if realtime => Wait {
                sleep_until: Some(due.checked_sub(GUARD).unwrap_or(due)),
                spin_until: due + SPIN_AFTER,
                deadline: now + Duration::from_secs(1),
                yield_cpu: true,
            },
            _ => Wait::spin_then_block(opts.spin, Duration::from_secs(1)),
        };
        let Some(m) = ep.wait(plan, &mut alive)? else {
            continue;
        };
        if m.kind == frame_kind::TICK {
            schedule.seen(m.tick, Instant::now());
            next_tick = m.tick + 1;
        }
        // In real time a node that fell more than the buffer behind finds the oldest
        // frames overwritten: the plant already counted those ticks as deadline misses.
        if m.seq < rx_seq || (m.seq > rx_seq && !realtime) {
            let what = if m.seq < rx_seq { "repeated or out of order" } else { "frames lost" };
            bail!("frame seq {} (tick {}), expected {rx_seq}: {what}", m.seq, m.tick);
        }
        overwritten += m.seq - rx_seq;
        rx_seq = m.seq + 1;
        let mut reply = ReplyMsg { seq: tx_seq, frame_seq: m.seq, replies_sent: tx_seq + 1, ..ReplyMsg::default() };
        tx_seq += 1;
        match m.kind {
            frame_kind::TICK => {
                match opts.inject {
                    Some(Inject::Hang(k)) if k == m.tick => loop {
                        std::thread::sleep(Duration::from_millis(10));
                        alive()?;
                    },
                    Some(Inject::Die(k)) if k == m.tick => std::process::abort(),
                    _ => {}
                }
                let (frame, q) = msg_to_frame(&m);
                if q != target {
                    target = q;
                    fsw.set_target(q);
                }
                let cmd = fsw.step(&frame);
                let mut tel = TelemetryMsg { tick: m.tick, mode: cmd.mode as u8, ..TelemetryMsg::default() };
                fsw.telemetry(&mut tel);
                reply.kind = reply_kind::COMMAND;
                reply.command = command_to_msg(&cmd);
                reply.telemetry = tel;
                match opts.inject {
                    Some(Inject::Drop(k)) if k == m.tick => {}
                    Some(Inject::Dup(k)) if k == m.tick => {
                        ep.send(reply)?;
                        ep.send(reply)?;
                    }
                    Some(Inject::Reorder(k)) if k == m.tick => {
                        ep.send(reply)?;
                        if let Some(p) = previous {
                            ep.send(p)?;
                        }
                    }
                    _ => ep.send(reply)?,
                }
                previous = Some(reply);
            }
            frame_kind::PROBE => {
                reply.kind = reply_kind::PROBE_ACK;
                ep.send(reply)?;
            }
            frame_kind::STOP => {
                reply.kind = reply_kind::STOP_ACK;
                ep.send(reply)?;
                if overwritten > 0 {
                    eprintln!("node: {overwritten} frames were overwritten before the node read them (it fell behind)");
                }
                return Ok(());
            }
            k => bail!("frame seq {}: unknown kind {k}", m.seq),
        }
    }
}

/// An error if the plant is gone: the parent changed (a child node) or the plant's
/// process no longer exists (an external node).
fn plant_alive(parent: Option<u32>, plant_pid: Option<u32>) -> anyhow::Result<()> {
    if let Some(p) = parent
        && std::os::unix::process::parent_id() != p
    {
        bail!("the plant (pid {p}) is gone");
    }
    if let Some(p) = plant_pid
        && !Path::new("/proc").join(p.to_string()).exists()
    {
        bail!("the plant (pid {p}) is gone");
    }
    Ok(())
}
