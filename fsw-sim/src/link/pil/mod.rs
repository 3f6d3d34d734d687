//! Processor in the loop: [`PilLink`], the flight software on a Cortex-M4F (the
//! firmware's `vip-pil` binary under QEMU `mps2-an386`, `-icount shift=0`) behind the
//! board's UART0, which QEMU attaches to a Unix-domain socket. Frames are those of
//! `vip_msgs::serial` (sync, length and its complement, sequence number, payload,
//! CRC-32); the exchange is lockstep, one tick's frame and its reply at a time.
//!
//! Link faults stop the run with an error (the outputs written so far are marked
//! incomplete), each named:
//!
//! ```text
//!   QEMU exits or is killed    the socket closes (end of file), or the process is seen gone
//!   the board hangs            no reply within the reply timeout (QEMU alive, silent)
//!   a corrupt frame            from the board: its CRC or length fails here;
//!                              to the board: it answers with a NAK (CRC, length)
//!   lost or repeated frames    a sequence number other than the next (either side)
//! ```
//!
//! Per tick the reply carries the instructions the step took on the board ([`TickCount`]);
//! [`TargetFigures`] is their distribution per tick kind, the worst tick of the run and
//! the deadline misses, written in `summary.json` under `"target"`. The deadline is the
//! base period at the configured core clock, `f_core / f_base` cycles, divided by the
//! cycles per instruction assumed (QEMU counts instructions, not cycles).
//!
//! [`PilInject`] injects link faults for tests on the host's side: corrupting a byte of
//! the frame to tick K or of the reply to it, killing QEMU (SIGKILL) or stopping it
//! (SIGSTOP: a hang) before tick K.

use std::io::{ErrorKind, Read, Write};
use std::os::unix::net::UnixStream;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::str::FromStr;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use nalgebra::UnitQuaternion;
use vip_fsw::{ActuatorCommand, SensorFrame};
use vip_msgs::bytemuck;
use vip_msgs::serial::{self, Decoder, PilHello, PilHelloAck, PilNak, PilReply, kind, nak};
use vip_msgs::{TelemetryMsg, frame_kind};

use crate::input::scenario::{ControllerKind, Scenario};
use crate::link::FswLink;
use crate::link::child::ChildGuard;
use crate::link::messages::{frame_to_msg, msg_to_command};

pub mod timing;
pub use timing::{KindFigures, TargetFigures, TickCount, kind_name, target_figures, write_counts};

/// How `fsw-sim pil` runs the board.
#[derive(Debug, Clone)]
pub struct PilOptions {
    /// The firmware ELF (`vip-pil`).
    pub elf: PathBuf,
    /// The emulator executable.
    pub qemu: PathBuf,
    /// Longest wait for a tick's reply before the board is called hung.
    pub reply_timeout: Duration,
    /// Longest wait for the emulator's socket and the board's hello.
    pub connect_timeout: Duration,
    /// The flight computer's core clock, Hz (the deadline's scale).
    pub core_clock_hz: f64,
    /// Cycles per instruction assumed for the deadline.
    pub cycles_per_instruction: f64,
    /// Where QEMU's own output (the board's semihosting lines) goes.
    pub qemu_log: PathBuf,
    /// A link fault to inject (tests).
    pub inject: Option<PilInject>,
    /// A board of one's own: connect to this Unix-domain socket (a bridge to its UART)
    /// instead of starting QEMU (`elf` and `qemu` unused).
    pub board_socket: Option<PathBuf>,
}

/// A link fault injected on the host's side (tests: `fsw-sim pil --inject ...`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PilInject {
    /// One byte of the frame to tick K flipped on its way to the board.
    CorruptFrame(u64),
    /// One byte of the reply to tick K flipped on its way to the host.
    CorruptReply(u64),
    /// QEMU killed (SIGKILL) before tick K is sent.
    Kill(u64),
    /// QEMU stopped (SIGSTOP) before tick K is sent: the board hangs.
    Stop(u64),
}

impl FromStr for PilInject {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let tick = |v: &str| v.parse::<u64>().map_err(|e| format!("--inject {s}: tick {v:?}: {e}"));
        match s.split_once(':') {
            Some(("corrupt-frame", k)) => Ok(Self::CorruptFrame(tick(k)?)),
            Some(("corrupt-reply", k)) => Ok(Self::CorruptReply(tick(k)?)),
            Some(("kill", k)) => Ok(Self::Kill(tick(k)?)),
            Some(("stop", k)) => Ok(Self::Stop(tick(k)?)),
            _ => Err(format!("--inject {s}: expected corrupt-frame:K, corrupt-reply:K, kill:K or stop:K")),
        }
    }
}

/// The board's hello answer as the host keeps it.
#[derive(Debug, Clone, Copy)]
struct BoardInfo {
    resolution: u32,
    overhead: u32,
}

/// The plant's end of the processor-in-the-loop link.
pub struct PilLink {
    /// QEMU, unless the board is one's own behind `board_socket`.
    qemu: Option<ChildGuard>,
    sock: UnixStream,
    socket_path: PathBuf,
    dec: Decoder,
    tx_seq: u32,
    rx_seq: u32,
    opts: PilOptions,
    base_rate_hz: f64,
    board: BoardInfo,
    telemetry: TelemetryMsg,
    counts: Vec<TickCount>,
    buf: Vec<u8>,
    /// When the last fault was injected (the detection latency is measured from it).
    injected_at: Option<Instant>,
    /// QEMU was stopped (SIGSTOP) by an injection: continue it before it is killed.
    stopped: bool,
    /// Seconds from an injected fault to its detection.
    pub detection_latency_s: Option<f64>,
}

/// The controller code of the hello.
fn controller_code(c: ControllerKind) -> u8 {
    match c {
        ControllerKind::Baseline => serial::controller::BASELINE,
        ControllerKind::FaultAware => serial::controller::FAULT_AWARE,
    }
}

/// The parameter-table hash `scn` needs on the board, or why no board table can run it.
pub fn required_params_hash(scn: &Scenario) -> anyhow::Result<u64> {
    if scn.controller == ControllerKind::FaultAware && !scn.fault_aware.sensor_noise {
        bail!(
            "{}: sensor_noise = false disables the strut monitor's flatline checks, which changes the flight-software parameters: \
             the board's table is built with them (run it with `fsw-sim run`)",
            scn.name
        );
    }
    crate::fsw::param_table::params_hash(&scn.config, scn.fault_aware.dither_n)
}

impl PilLink {
    /// Starts QEMU with the firmware, connects to its UART, and shakes hands: the board
    /// must run the parameter table the scenario needs.
    pub fn start(scn: &Scenario, opts: PilOptions) -> anyhow::Result<Self> {
        let want_hash = required_params_hash(scn)?;
        if let Some(path) = &opts.board_socket {
            let sock = UnixStream::connect(path).with_context(|| format!("connecting to the board's socket {}", path.display()))?;
            return Self::handshake(scn, opts.clone(), None, sock, path.clone(), want_hash);
        }
        if !opts.elf.is_file() {
            bail!("no firmware at {} (build it: cd firmware && cargo build --release)", opts.elf.display());
        }
        let socket_path = std::env::temp_dir().join(format!("vip-pil-{}-{}.sock", std::process::id(), unique()));
        let _ = std::fs::remove_file(&socket_path);
        let log = std::fs::File::create(&opts.qemu_log).with_context(|| format!("creating {}", opts.qemu_log.display()))?;
        let chardev = format!("socket,id=pil,path={},server=on,wait=off", socket_path.display());
        let child = Command::new(&opts.qemu)
            .args(["-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic", "-monitor", "none"])
            .args(["-semihosting-config", "enable=on,target=native", "-icount", "shift=0"])
            .args(["-chardev", &chardev, "-serial", "chardev:pil", "-kernel"])
            .arg(&opts.elf)
            .stdin(Stdio::null())
            .stdout(log.try_clone().context("QEMU log")?)
            .stderr(log)
            .spawn()
            .with_context(|| format!("starting {} (install it: apt-get install qemu-system-arm)", opts.qemu.display()))?;
        let mut qemu = ChildGuard(child);
        let until = Instant::now() + opts.connect_timeout;
        let sock = loop {
            match UnixStream::connect(&socket_path) {
                Ok(s) => break s,
                Err(e) => {
                    if let Ok(Some(st)) = qemu.0.try_wait() {
                        bail!("QEMU exited ({st}) before its UART socket opened; its output: {}", opts.qemu_log.display());
                    }
                    if Instant::now() > until {
                        return Err(e).context(format!("connecting to QEMU's UART at {}", socket_path.display()));
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
            }
        };
        Self::handshake(scn, opts, Some(qemu), sock, socket_path, want_hash)
    }

    fn handshake(
        scn: &Scenario,
        opts: PilOptions,
        qemu: Option<ChildGuard>,
        sock: UnixStream,
        socket_path: PathBuf,
        want_hash: u64,
    ) -> anyhow::Result<Self> {
        let mut link = Self {
            qemu,
            sock,
            socket_path,
            dec: Decoder::new(),
            tx_seq: 0,
            rx_seq: 0,
            base_rate_hz: scn.config.controller.fdi_rate_hz,
            board: BoardInfo { resolution: 0, overhead: 0 },
            telemetry: TelemetryMsg::default(),
            counts: Vec::with_capacity(usize::try_from(scn.n_steps() / scn.steps_per_fsw_tick().max(1) + 1).unwrap_or(0)),
            buf: vec![0; serial::MAX_FRAME],
            injected_at: None,
            stopped: false,
            detection_latency_s: None,
            opts,
        };
        let n_ticks = scn.n_steps() / scn.steps_per_fsw_tick().max(1) + 1;
        let hello = PilHello {
            protocol_version: serial::PIL_PROTOCOL_VERSION,
            n_ticks: u32::try_from(n_ticks).unwrap_or(u32::MAX),
            params_hash: want_hash,
            controller: controller_code(scn.controller),
            n_struts: u8::try_from(scn.config.n_struts()).unwrap_or(u8::MAX),
            _pad: [0; 6],
        };
        link.send(kind::HELLO, bytemuck::bytes_of(&hello), None)?;
        let timeout = link.opts.connect_timeout;
        let (k, payload) = link.receive(timeout, None)?;
        if k != kind::HELLO_ACK {
            bail!("the board answered the hello with a frame of kind {k}");
        }
        let ack: PilHelloAck = pod(&payload).context("the board's hello answer")?;
        if ack.accepted != 1 {
            bail!(
                "the board refused the scenario {}: its parameter table hashes to {:016x}, the scenario needs {:016x} \
                 (protocol {} here, {} on the board); the firmware is built for config/vip-reference.toml with a 0.25 N dither \
                 (regenerate firmware/src/params.rs with `fsw-sim param-table` for another configuration)",
                scn.name,
                ack.params_hash,
                want_hash,
                serial::PIL_PROTOCOL_VERSION,
                ack.protocol_version
            );
        }
        link.board = BoardInfo { resolution: ack.instructions_resolution, overhead: ack.instructions_overhead };
        Ok(link)
    }

    /// What runs the flight software, for messages.
    pub fn peer_description(&self) -> String {
        match &self.qemu {
            Some(q) => format!("QEMU mps2-an386 (pid {}), UART0 on {}", q.0.id(), self.socket_path.display()),
            None => format!("the board behind {}", self.socket_path.display()),
        }
    }

    /// The per-tick instruction counts so far.
    pub fn counts(&self) -> &[TickCount] {
        &self.counts
    }

    /// Ends the run: STOP, its acknowledgement, and QEMU's clean exit.
    pub fn stop(&mut self) -> anyhow::Result<()> {
        self.send(kind::STOP, &[], None)?;
        let (k, _) = self.receive(self.opts.reply_timeout, None)?;
        if k != kind::STOP_ACK {
            bail!("the board answered STOP with a frame of kind {k}");
        }
        let Some(qemu) = self.qemu.as_mut() else { return Ok(()) };
        let until = Instant::now() + Duration::from_secs(5);
        loop {
            if let Some(st) = qemu.0.try_wait().context("waiting for QEMU")? {
                if !st.success() {
                    bail!("QEMU exited with {st} after the run (the board reports frames refused)");
                }
                return Ok(());
            }
            if Instant::now() > until {
                bail!("QEMU did not exit within 5 s of the stop");
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn send(&mut self, k: u8, payload: &[u8], corrupt: Option<usize>) -> anyhow::Result<()> {
        let n = serial::encode(k, self.tx_seq, payload, &mut self.buf).context("framing")?;
        if let Some(at) = corrupt {
            // A byte inside the payload (past the header): the CRC must catch it.
            if let Some(b) = self.buf.get_mut(serial::HEADER_BYTES + at % payload.len().max(1)) {
                *b ^= 0x10;
            }
            self.injected_at = Some(Instant::now());
        }
        self.tx_seq = self.tx_seq.wrapping_add(1);
        let frame = self.buf.get(..n).context("frame length")?;
        self.sock.write_all(frame).map_err(|e| self.gone(anyhow::Error::new(e).context("writing to the board's UART")))?;
        Ok(())
    }

    /// The error for a link that broke: QEMU's exit status if it is gone.
    fn gone(&mut self, e: anyhow::Error) -> anyhow::Error {
        // Give a dying process a moment to be reaped, so the message names its end.
        for _ in 0..20 {
            if let Some(Ok(Some(st))) = self.qemu.as_mut().map(|q| q.0.try_wait()) {
                return e.context(format!("QEMU exited ({st})"));
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        e
    }

    fn mark_detected(&mut self) {
        if let Some(t) = self.injected_at.take() {
            self.detection_latency_s = Some(t.elapsed().as_secs_f64());
        }
    }

    /// The next frame from the board (kind and payload) within `timeout`; `corrupt`
    /// flips a byte of what arrives (tests). NAKs, bad frames, sequence gaps, QEMU's
    /// end and silence are errors.
    fn receive(&mut self, timeout: Duration, corrupt: Option<usize>) -> anyhow::Result<(u8, Vec<u8>)> {
        let r = self.receive_inner(timeout, corrupt);
        if r.is_err() {
            self.mark_detected();
        }
        r
    }

    fn receive_inner(&mut self, timeout: Duration, mut corrupt: Option<usize>) -> anyhow::Result<(u8, Vec<u8>)> {
        let until = Instant::now() + timeout;
        let mut chunk = [0u8; 1024];
        let mut received = 0usize;
        loop {
            if let Some(r) = self.dec.decode() {
                let f = r.map_err(|e| anyhow::anyhow!("a corrupt frame from the board: {e}"))?;
                if f.seq != self.rx_seq {
                    bail!("the board's frame has sequence number {}, expected {} (a frame lost or repeated)", f.seq, self.rx_seq);
                }
                self.rx_seq = self.rx_seq.wrapping_add(1);
                if f.kind == kind::NAK {
                    let n: PilNak = pod(f.payload).context("the board's NAK")?;
                    let why = match n.reason {
                        nak::CRC => "a frame that failed its CRC",
                        nak::LENGTH => "a frame with a damaged length",
                        nak::SEQUENCE => "a frame out of sequence",
                        nak::UNEXPECTED => "a frame not expected at this point",
                        _ => "a frame (unknown reason)",
                    };
                    bail!("the board refused {why} (it expected sequence number {}, {} frames refused)", n.expected_seq, n.refused);
                }
                return Ok((f.kind, f.payload.to_vec()));
            }
            let now = Instant::now();
            if now >= until {
                bail!("no answer from the board within {} ms (the board hangs; QEMU is still running)", timeout.as_millis());
            }
            let slice = (until - now).clamp(Duration::from_micros(100), Duration::from_millis(10));
            self.sock.set_read_timeout(Some(slice)).context("socket timeout")?;
            match self.sock.read(&mut chunk) {
                Ok(0) => return Err(self.gone(anyhow::anyhow!("the board's UART closed (end of file)"))),
                Ok(n) => {
                    for (i, &b) in chunk.iter().take(n).enumerate() {
                        let b = match corrupt {
                            // Past the reply's header, inside its payload.
                            Some(at) if received + i == serial::HEADER_BYTES + at => {
                                corrupt = None;
                                self.injected_at = Some(Instant::now());
                                b ^ 0x10
                            }
                            _ => b,
                        };
                        self.dec.push(b);
                    }
                    received += n;
                }
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => {
                    if let Some(Ok(Some(st))) = self.qemu.as_mut().map(|q| q.0.try_wait()) {
                        bail!("QEMU exited ({st}) while the board owed an answer");
                    }
                }
                Err(e) => return Err(self.gone(anyhow::Error::new(e).context("reading the board's UART"))),
            }
        }
    }

    /// The timing figures of the ticks so far.
    pub fn figures(&self) -> TargetFigures {
        target_figures(&self.counts, &self.opts, self.base_rate_hz, self.board.resolution, self.board.overhead)
    }
}

/// A process-unique number for the socket's name.
fn unique() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    N.fetch_add(1, Ordering::Relaxed)
}

fn pod<T: bytemuck::Pod>(payload: &[u8]) -> anyhow::Result<T> {
    if payload.len() != size_of::<T>() {
        bail!("payload of {} bytes, expected {}", payload.len(), size_of::<T>());
    }
    Ok(bytemuck::pod_read_unaligned(payload))
}

impl Drop for PilLink {
    fn drop(&mut self) {
        // A stopped emulator is continued, so that the kill that follows ends it at once.
        if let Some(q) = &self.qemu {
            if self.stopped {
                let _ = Command::new("kill").args(["-CONT", &q.0.id().to_string()]).status();
            }
            let _ = std::fs::remove_file(&self.socket_path);
        }
    }
}

impl FswLink for PilLink {
    fn exchange(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>> {
        let tick = frame.tick;
        let inject = self.opts.inject;
        let qemu = self.qemu.as_mut().filter(|_| inject.is_some());
        let pid = qemu.as_ref().map(|q| q.0.id().to_string()).unwrap_or_default();
        match (inject, qemu) {
            (Some(_), None) => bail!("link faults are injected into QEMU only"),
            (Some(PilInject::Kill(k)), Some(q)) if k == tick => {
                q.0.kill().context("killing QEMU (injected)")?;
                self.injected_at = Some(Instant::now());
            }
            (Some(PilInject::Stop(k)), Some(_)) if k == tick => {
                Command::new("kill").args(["-STOP", &pid]).status().context("stopping QEMU (injected)")?;
                self.stopped = true;
                self.injected_at = Some(Instant::now());
            }
            _ => {}
        }
        let msg = frame_to_msg(frame, target, u64::from(self.tx_seq), frame_kind::TICK);
        let corrupt_frame = matches!(inject, Some(PilInject::CorruptFrame(k)) if k == tick).then_some(40);
        let corrupt_reply = matches!(inject, Some(PilInject::CorruptReply(k)) if k == tick).then_some(40);
        if let Err(e) = self.send(kind::TICK, bytemuck::bytes_of(&msg), corrupt_frame) {
            self.mark_detected();
            return Err(e.context(format!("tick {tick}")));
        }
        let (k, payload) = self.receive(self.opts.reply_timeout, corrupt_reply).with_context(|| format!("tick {tick}"))?;
        if k != kind::REPLY {
            bail!("tick {tick}: the board answered with a frame of kind {k}");
        }
        let reply: PilReply = pod(&payload).context("the board's reply")?;
        if reply.command.tick != tick || reply.telemetry.tick != tick {
            bail!("tick {tick}: the board answered for tick {}", reply.command.tick);
        }
        self.telemetry = reply.telemetry;
        self.counts.push(TickCount { tick, kind: reply.tick_kind, instructions: reply.instructions });
        Ok(msg_to_command(&reply.command))
    }

    fn telemetry(&self) -> Option<&TelemetryMsg> {
        Some(&self.telemetry)
    }

    fn target_summary(&self) -> Option<TargetFigures> {
        Some(self.figures())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inject_parses() {
        assert_eq!("kill:12".parse::<PilInject>(), Ok(PilInject::Kill(12)));
        assert_eq!("corrupt-reply:3".parse::<PilInject>(), Ok(PilInject::CorruptReply(3)));
        assert!("drop:3".parse::<PilInject>().is_err());
    }
}
