//! `fsw-sim sil-bench`: the link's speed, iceoryx2 against a Unix-domain socket
//! carrying the same messages (the byte images of the `vip-msgs` types), each between
//! this process and a peer process it starts (`sil-bench --peer ...`).
//!
//! Three measurements per transport:
//! - lockstep with the plant stepping: the scenario run through [`crate::run::run_with`],
//!   the peer running the flight software; ticks per second;
//! - lockstep ping-pong: frame out, reply back, nothing else; round trips per second;
//! - real time: frames released at the base rate against the monotonic clock, the peer
//!   echoing; the round trip of each (median, p99, max) and the deadline misses.
//!
//! Waits: `spin-then-block` polls for `--spin-us`, then blocks (iceoryx2: on the event;
//! socket: in `read`); in real time the peer blocks until shortly before the next frame
//! is due and polls from then. `block` blocks at once (what a plain socket user writes).

use std::io::{ErrorKind, Read, Write};
use std::marker::PhantomData;
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context, anyhow, bail};
use iceoryx2::prelude::ZeroCopySend;
use nalgebra::UnitQuaternion;
use vip_fsw::{ActuatorCommand, SensorFrame};
use vip_msgs::bytemuck::{self, Pod};
use vip_msgs::{Handshake, ReplyMsg, SensorMsg, TelemetryMsg, frame_kind, reply_kind};

use crate::link::FswLink;
use crate::link::iceoryx::node::{GUARD, SPIN_AFTER};
use crate::link::iceoryx::services::{self as link, Endpoint, NodeEndpoint, PlantEndpoint, SLICE, Side, Wait};
use crate::link::messages::{command_to_msg, frame_to_msg, msg_to_command, msg_to_frame};
use crate::link::timing::{Percentiles, percentiles_us};

/// Arguments of `fsw-sim sil-bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// Scenario of the lockstep runs with the plant stepping.
    #[arg(default_value = "scenarios/nominal.toml")]
    pub scenario: PathBuf,
    /// Round trips of the ping-pong.
    #[arg(long, default_value_t = 100_000)]
    pub round_trips: u64,
    /// Ticks of the real-time measurement (at the scenario's base rate).
    #[arg(long, default_value_t = 10_000)]
    pub realtime_ticks: u64,
    /// Polling time before blocking, us.
    #[arg(long, default_value_t = 50)]
    pub spin_us: u64,
    /// Real time: deadline after each release, us.
    #[arg(long, default_value_t = 500)]
    pub deadline_us: u64,
    /// Run only this part: `lockstep`, `ping-pong` or `realtime`.
    #[arg(long, value_parser = ["lockstep", "ping-pong", "realtime"])]
    pub only: Option<String>,
    /// Internal: run as the peer over `iox` or `uds`.
    #[arg(long, hide = true)]
    pub peer: Option<String>,
    /// Internal: the peer's iceoryx2 link tag.
    #[arg(long, hide = true)]
    pub link: Option<String>,
    /// Internal: the peer's socket path.
    #[arg(long, hide = true)]
    pub socket: Option<PathBuf>,
    /// Internal: the peer runs the scenario's flight software (else it echoes).
    #[arg(long, hide = true)]
    pub fsw: bool,
    /// Internal: the peer expects a frame every this many us (0: lockstep).
    #[arg(long, hide = true, default_value_t = 0)]
    pub period_us: u64,
}

/// One end of a transport: send one message type, receive the other.
trait Wire<Tx, Rx> {
    fn send(&mut self, m: &Tx) -> anyhow::Result<()>;
    fn recv(&mut self, plan: Wait) -> anyhow::Result<Option<Rx>>;
}

impl<Tx: std::fmt::Debug + Copy + ZeroCopySend + 'static, Rx: std::fmt::Debug + Copy + ZeroCopySend + 'static> Wire<Tx, Rx>
    for Endpoint<Tx, Rx>
{
    fn send(&mut self, m: &Tx) -> anyhow::Result<()> {
        Endpoint::send(self, *m)
    }

    fn recv(&mut self, plan: Wait) -> anyhow::Result<Option<Rx>> {
        self.wait(plan, || Ok(()))
    }
}

/// A stream socket carrying fixed-size messages as their bytes.
struct Uds<Tx, Rx> {
    s: UnixStream,
    nonblocking: bool,
    buf: Vec<u8>,
    have: usize,
    _types: PhantomData<(Tx, Rx)>,
}

impl<Tx, Rx: Pod> Uds<Tx, Rx> {
    fn new(s: UnixStream) -> Self {
        Self { s, nonblocking: false, buf: vec![0; size_of::<Rx>()], have: 0, _types: PhantomData }
    }

    fn mode(&mut self, nonblocking: bool) -> std::io::Result<()> {
        if self.nonblocking != nonblocking {
            self.s.set_nonblocking(nonblocking)?;
            self.nonblocking = nonblocking;
        }
        Ok(())
    }
}

impl<Tx: Pod, Rx: Pod> Wire<Tx, Rx> for Uds<Tx, Rx> {
    fn send(&mut self, m: &Tx) -> anyhow::Result<()> {
        self.mode(false)?;
        self.s.write_all(bytemuck::bytes_of(m)).context("socket write")?;
        Ok(())
    }

    fn recv(&mut self, plan: Wait) -> anyhow::Result<Option<Rx>> {
        let need = self.buf.len();
        loop {
            let now = Instant::now();
            let sleeping = plan.sleep_until.is_some_and(|s| now < s);
            let yield_cpu = plan.yield_cpu;
            if sleeping {
                // As `Endpoint::wait`: socket timeouts are rounded up to the kernel's tick.
                std::thread::sleep(plan.sleep_until.map_or(Duration::ZERO, |s| s - now).min(SLICE));
                continue;
            }
            let r = if now < plan.spin_until {
                self.mode(true)?;
                self.s.read(&mut self.buf[self.have..need])
            } else {
                if now >= plan.deadline {
                    return Ok(None);
                }
                self.mode(false)?;
                self.s.set_read_timeout(Some((plan.deadline - now).clamp(Duration::from_micros(1), SLICE)))?;
                self.s.read(&mut self.buf[self.have..need])
            };
            match r {
                Ok(0) => bail!("socket closed by the peer"),
                Ok(n) => self.have += n,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => {
                    if yield_cpu {
                        std::thread::yield_now()
                    } else {
                        core::hint::spin_loop()
                    }
                }
                Err(e) => return Err(e).context("socket read"),
            }
            if self.have == need {
                self.have = 0;
                return Ok(Some(bytemuck::pod_read_unaligned(&self.buf)));
            }
        }
    }
}

/// The peer process; killed and reaped when dropped.
struct PeerGuard(Child);

impl Drop for PeerGuard {
    fn drop(&mut self) {
        if matches!(self.0.try_wait(), Ok(None)) {
            let _ = self.0.kill();
        }
        let _ = self.0.wait();
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Transport {
    Iox,
    Uds,
}

/// How the measuring side waits for replies and the peer for frames.
#[derive(Clone, Copy)]
struct Strategy {
    name: &'static str,
    spin: Duration,
}

/// The plant side of one transport, and its peer.
struct Setup {
    wire: Box<dyn Wire<SensorMsg, ReplyMsg>>,
    peer: PeerGuard,
    _sweep: Option<link::PrefixSweep>,
    _socket: Option<PathBuf>,
}

impl Drop for Setup {
    fn drop(&mut self) {
        if let Some(p) = &self._socket {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn start(t: Transport, scenario: Option<&Path>, spin: Duration, period_us: u64) -> anyhow::Result<Setup> {
    let exe = std::env::current_exe().context("locating this executable")?;
    let tag = link::new_tag();
    let mut cmd = Command::new(exe);
    cmd.arg("sil-bench").arg("--spin-us").arg(spin.as_micros().to_string()).arg("--period-us").arg(period_us.to_string());
    if let Some(s) = scenario {
        cmd.arg(s).arg("--fsw");
    }
    cmd.stdin(Stdio::null());
    match t {
        Transport::Iox => {
            let sweep = link::PrefixSweep::new(&tag)?;
            let ep = PlantEndpoint::new(&tag, Side::Plant, Duration::ZERO)?;
            let peer = PeerGuard(cmd.arg("--peer").arg("iox").arg("--link").arg(&tag).spawn()?);
            ep.receive_hello(Duration::from_secs(20), || Ok(()))?.ok_or_else(|| anyhow!("the iceoryx2 peer did not start"))?;
            Ok(Setup { wire: Box::new(ep), peer, _sweep: Some(sweep), _socket: None })
        }
        Transport::Uds => {
            let path = std::env::temp_dir().join(format!("vip-bench-{tag}.sock"));
            let listener = UnixListener::bind(&path).with_context(|| format!("binding {}", path.display()))?;
            let peer = PeerGuard(cmd.arg("--peer").arg("uds").arg("--socket").arg(&path).spawn()?);
            listener.set_nonblocking(true)?;
            let until = Instant::now() + Duration::from_secs(20);
            let stream = loop {
                match listener.accept() {
                    Ok((s, _)) => break s,
                    Err(e) if e.kind() == ErrorKind::WouldBlock && Instant::now() < until => std::thread::sleep(Duration::from_millis(2)),
                    Err(e) => return Err(e).context("waiting for the socket peer"),
                }
            };
            stream.set_nonblocking(false)?;
            Ok(Setup { wire: Box::new(Uds::<SensorMsg, ReplyMsg>::new(stream)), peer, _sweep: None, _socket: Some(path) })
        }
    }
}

impl Setup {
    fn stop(mut self) -> anyhow::Result<()> {
        let stop = SensorMsg { kind: frame_kind::STOP, ..SensorMsg::default() };
        self.wire.send(&stop)?;
        let _ = self.wire.recv(Wait::spin_then_block(Duration::ZERO, Duration::from_secs(2)))?;
        let until = Instant::now() + Duration::from_secs(2);
        while matches!(self.peer.0.try_wait(), Ok(None)) && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(1));
        }
        Ok(())
    }
}

/// Round-trip figures, us.
struct Figures {
    per_s: f64,
    median: f64,
    p99: f64,
    max: f64,
    misses: u64,
}

fn figures(mut rtt_ns: Vec<u64>, wall_s: f64, count: u64, misses: u64) -> Figures {
    let none = Percentiles { median: f64::NAN, p99: f64::NAN, max: f64::NAN };
    let p = percentiles_us(&mut rtt_ns).unwrap_or(none);
    Figures { per_s: count as f64 / wall_s.max(1e-12), median: p.median, p99: p.p99, max: p.max, misses }
}

const TIMEOUT: Duration = Duration::from_secs(2);

fn ping_pong(w: &mut dyn Wire<SensorMsg, ReplyMsg>, n: u64, spin: Duration) -> anyhow::Result<Figures> {
    let warm = 1000;
    let mut rtt = Vec::with_capacity(n as usize);
    let mut started = Instant::now();
    for k in 0..warm + n {
        if k == warm {
            started = Instant::now();
        }
        let t = Instant::now();
        w.send(&SensorMsg { seq: k, tick: k, ..SensorMsg::default() })?;
        let r = w.recv(Wait::spin_then_block(spin, TIMEOUT))?.ok_or_else(|| anyhow!("no reply to round trip {k}"))?;
        if r.frame_seq != k {
            bail!("reply to frame {} for frame {k}", r.frame_seq);
        }
        if k >= warm {
            rtt.push(t.elapsed().as_nanos() as u64);
        }
    }
    Ok(figures(rtt, started.elapsed().as_secs_f64(), n, 0))
}

fn paced(w: &mut dyn Wire<SensorMsg, ReplyMsg>, n: u64, period: Duration, deadline: Duration) -> anyhow::Result<Figures> {
    let warm = 200;
    let mut rtt = Vec::with_capacity(n as usize);
    let mut misses = 0;
    let t0 = Instant::now() + Duration::from_millis(2);
    let mut expect = 0;
    for k in 0..warm + n {
        let release = t0 + period * (k as u32);
        loop {
            let now = Instant::now();
            if now >= release {
                break;
            }
            if release - now > Duration::from_micros(300) {
                std::thread::sleep(release - now - Duration::from_micros(200));
            } else {
                std::thread::yield_now();
            }
        }
        let t = Instant::now();
        w.send(&SensorMsg { seq: k, tick: k, ..SensorMsg::default() })?;
        let due = release + deadline;
        loop {
            let plan = Wait { sleep_until: None, spin_until: due, deadline: due, yield_cpu: true };
            match w.recv(plan)? {
                Some(r) if r.frame_seq == k => {
                    expect = k + 1;
                    if k >= warm {
                        rtt.push(t.elapsed().as_nanos() as u64);
                    }
                    break;
                }
                // A late reply to an earlier frame.
                Some(r) if r.frame_seq < k && r.frame_seq >= expect => expect = r.frame_seq + 1,
                Some(r) => bail!("reply to frame {} while waiting for {k}", r.frame_seq),
                None => {
                    if k >= warm {
                        misses += 1;
                    }
                    break;
                }
            }
        }
    }
    Ok(figures(rtt, (n as f64) * period.as_secs_f64(), n, misses))
}

/// The flight software over the socket, for the lockstep run with the plant.
struct UdsFsw<'a> {
    w: &'a mut dyn Wire<SensorMsg, ReplyMsg>,
    seq: u64,
    spin: Duration,
    rtt_ns: Vec<u64>,
}

impl FswLink for UdsFsw<'_> {
    fn exchange(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>> {
        let seq = self.seq;
        self.seq += 1;
        let t = Instant::now();
        self.w.send(&frame_to_msg(frame, target, seq, frame_kind::TICK))?;
        let r = self.w.recv(Wait::spin_then_block(self.spin, TIMEOUT))?.ok_or_else(|| anyhow!("no reply to tick {}", frame.tick))?;
        if r.frame_seq != seq {
            bail!("reply to frame {} for frame {seq}", r.frame_seq);
        }
        self.rtt_ns.push(t.elapsed().as_nanos() as u64);
        Ok(msg_to_command(&r.command))
    }
}

/// `fsw-sim sil-bench` (or its peer).
pub fn bench_command(a: &BenchArgs) -> anyhow::Result<()> {
    if let Some(p) = &a.peer {
        return peer(a, p);
    }
    let scn = crate::input::scenario::load_scenario(&a.scenario)?;
    let n_ticks = scn.n_steps() / scn.steps_per_fsw_tick() + 1;
    let period = Duration::from_secs_f64(1.0 / scn.config.controller.fdi_rate_hz);
    let deadline = Duration::from_micros(a.deadline_us);
    let strategies =
        [Strategy { name: "spin-then-block", spin: Duration::from_micros(a.spin_us) }, Strategy { name: "block", spin: Duration::ZERO }];
    println!(
        "sil-bench: {} ({n_ticks} ticks), {} ping-pong round trips, {} real-time ticks at {} Hz (deadline {} us), spin {} us",
        scn.name, a.round_trips, a.realtime_ticks, scn.config.controller.fdi_rate_hz, a.deadline_us, a.spin_us
    );

    let part = |p: &str| a.only.as_deref().is_none_or(|o| o == p);
    if part("lockstep") {
        lockstep(a, &scn, n_ticks, &strategies)?;
    }
    if part("ping-pong") {
        ping_pongs(a, &strategies)?;
    }
    if part("realtime") {
        realtimes(a, period, deadline, &strategies)?;
    }
    Ok(())
}

fn lockstep(a: &BenchArgs, scn: &crate::input::scenario::Scenario, n_ticks: u64, strategies: &[Strategy]) -> anyhow::Result<()> {
    // The plant and flight software in one process, the reference.
    let started = Instant::now();
    crate::run::run(scn, None, |_| {})?;
    let single = n_ticks as f64 / started.elapsed().as_secs_f64();
    println!("\nlockstep with the plant stepping ({} ticks):\n", n_ticks);
    println!("| transport | wait | ticks/s | round trip median [us] | p99 [us] | max [us] |");
    println!("|---|---|---|---|---|---|");
    println!("| none (one process, `fsw-sim run`) | - | {single:.0} | - | - | - |");
    for t in [Transport::Iox, Transport::Uds] {
        for st in strategies {
            let mut setup = start(t, Some(&a.scenario), st.spin, 0)?;
            let started = Instant::now();
            let f = {
                let mut link = UdsFsw { w: setup.wire.as_mut(), seq: 0, spin: st.spin, rtt_ns: Vec::with_capacity(n_ticks as usize) };
                let r = crate::run::run_with(scn, None, &mut link, |_| {})?;
                if let Some(e) = r.summary.error {
                    bail!("lockstep run over {}: {e}", name(t));
                }
                figures(link.rtt_ns, started.elapsed().as_secs_f64(), n_ticks, 0)
            };
            setup.stop()?;
            println!("| {} | {} | {:.0} | {:.2} | {:.2} | {:.1} |", name(t), st.name, f.per_s, f.median, f.p99, f.max);
        }
    }

    Ok(())
}

fn ping_pongs(a: &BenchArgs, strategies: &[Strategy]) -> anyhow::Result<()> {
    println!("\nlockstep ping-pong, no plant ({} round trips after 1000 warm-up):\n", a.round_trips);
    println!("| transport | wait | round trips/s | median [us] | p99 [us] | max [us] |");
    println!("|---|---|---|---|---|---|");
    for t in [Transport::Iox, Transport::Uds] {
        for st in strategies {
            let mut setup = start(t, None, st.spin, 0)?;
            let f = ping_pong(setup.wire.as_mut(), a.round_trips, st.spin)?;
            setup.stop()?;
            println!("| {} | {} | {:.0} | {:.2} | {:.2} | {:.1} |", name(t), st.name, f.per_s, f.median, f.p99, f.max);
        }
    }

    Ok(())
}

fn realtimes(a: &BenchArgs, period: Duration, deadline: Duration, strategies: &[Strategy]) -> anyhow::Result<()> {
    println!(
        "\nreal time, paced at {} us ({} ticks after 200 warm-up, deadline {} us):\n",
        period.as_micros(),
        a.realtime_ticks,
        a.deadline_us
    );
    println!("| transport | wait | median [us] | p99 [us] | max [us] | deadline misses |");
    println!("|---|---|---|---|---|---|");
    for t in [Transport::Iox, Transport::Uds] {
        for st in strategies {
            let mut setup = start(t, None, st.spin, period.as_micros() as u64)?;
            let f = paced(setup.wire.as_mut(), a.realtime_ticks, period, deadline)?;
            setup.stop()?;
            println!("| {} | {} | {:.2} | {:.2} | {:.1} | {} |", name(t), st.name, f.median, f.p99, f.max, f.misses);
        }
    }
    Ok(())
}

fn name(t: Transport) -> &'static str {
    match t {
        Transport::Iox => "iceoryx2",
        Transport::Uds => "Unix socket",
    }
}

/// The peer: answers frames until a stop, echoing or running the flight software.
fn peer(a: &BenchArgs, transport: &str) -> anyhow::Result<()> {
    let parent = std::os::unix::process::parent_id();
    let mut fsw = if a.fsw {
        let scn = crate::input::scenario::load_scenario(&a.scenario)?;
        Some((crate::fsw::controllers::controller(scn.controller, &scn.config, &scn.fault_aware)?, UnitQuaternion::identity()))
    } else {
        None
    };
    let mut w: Box<dyn Wire<ReplyMsg, SensorMsg>> = match transport {
        "iox" => {
            let tag = a.link.as_deref().ok_or_else(|| anyhow!("--peer iox needs --link"))?;
            let ep = NodeEndpoint::new(tag, Side::Node, Duration::from_secs(20))?;
            ep.send_hello(Handshake::default())?;
            Box::new(ep)
        }
        "uds" => {
            let path = a.socket.as_deref().ok_or_else(|| anyhow!("--peer uds needs --socket"))?;
            Box::new(Uds::<ReplyMsg, SensorMsg>::new(UnixStream::connect(path).with_context(|| format!("connecting {}", path.display()))?))
        }
        other => bail!("--peer {other}: expected iox or uds"),
    };
    let spin = Duration::from_micros(a.spin_us);
    let period = Duration::from_micros(a.period_us);
    let mut schedule = link::Schedule::new(period);
    let mut next_tick = 0;
    let mut seq = 0;
    loop {
        let now = Instant::now();
        // As the node waits (`node.rs`).
        let plan = match schedule.due(next_tick) {
            Some(due) if !period.is_zero() && !spin.is_zero() => Wait {
                sleep_until: Some(due.checked_sub(GUARD).unwrap_or(due)),
                spin_until: due + SPIN_AFTER,
                deadline: now + Duration::from_secs(1),
                yield_cpu: true,
            },
            _ => Wait::spin_then_block(spin, Duration::from_secs(1)),
        };
        let Some(m) = w.recv(plan)? else {
            if std::os::unix::process::parent_id() != parent {
                bail!("the benchmark is gone");
            }
            continue;
        };
        schedule.seen(m.tick, Instant::now());
        next_tick = m.tick + 1;
        let mut r = ReplyMsg { seq, frame_seq: m.seq, replies_sent: seq + 1, kind: reply_kind::COMMAND, ..ReplyMsg::default() };
        seq += 1;
        if m.kind == frame_kind::STOP {
            r.kind = reply_kind::STOP_ACK;
            w.send(&r)?;
            return Ok(());
        }
        if let Some((ctl, target)) = fsw.as_mut() {
            let (frame, q) = msg_to_frame(&m);
            if q != *target {
                *target = q;
                ctl.set_target(q);
            }
            let cmd = ctl.step(&frame);
            r.command = command_to_msg(&cmd);
            r.telemetry = TelemetryMsg { tick: m.tick, mode: cmd.mode as u8, ..TelemetryMsg::default() };
            ctl.telemetry(&mut r.telemetry);
        } else {
            r.command.tick = m.tick;
        }
        w.send(&r)?;
    }
}
