//! Software in the loop: the plant and the flight software in two processes, linked
//! by iceoryx2 shared memory (`docs/sil.md`).
//!
//! ```text
//!   mod.rs      the `sil`, `node` and `sil-bench` commands; messages <-> vip-fsw types; handshake
//!   plant.rs    the plant's side: an `FswLink` over iceoryx2 (lockstep or real time),
//!               the node child process, link-fault detection, timing figures
//!   node.rs     the flight-software node; fault injection for tests
//!   link.rs     the iceoryx2 services of one run (per-run prefix), spin-then-block waits
//!   bench.rs    `sil-bench`: iceoryx2 against a Unix-domain socket
//! ```
//!
//! The plant runs [`crate::sim::run_with`], the very loop of the single-process run,
//! with [`plant::IoxLink`] as its flight software; so a lockstep run's outputs are
//! those of `fsw-sim run`, bit for bit.

pub mod bench;
pub mod link;
pub mod node;
pub mod plant;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use nalgebra::{Quaternion, UnitQuaternion};
use vip_fsw::{ActuatorCommand, Mode, SensorFrame};
use vip_msgs::{CommandMsg, Handshake, PROTOCOL_VERSION, SensorMsg, valid};

use crate::scenario::Scenario;

// The messages carry every slot the flight software has.
const _: () = assert!(vip_msgs::MAX_STRUTS == vip_fsw::consts::MAX_STRUTS && vip_msgs::NUM_CMGS == vip_fsw::consts::NUM_CMGS);

/// Timeouts and waits of the link.
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    /// Lockstep: how long the plant waits for a reply before it probes the node; the
    /// probe gets as long again. Real time: how long without any reply is a hang.
    pub reply_timeout: Duration,
    /// How long each side polls before it blocks on the event.
    pub spin: Duration,
    /// How long the plant waits for the node's handshake.
    pub connect_timeout: Duration,
}

impl Default for Timing {
    fn default() -> Self {
        Self { reply_timeout: Duration::from_millis(500), spin: Duration::from_micros(50), connect_timeout: Duration::from_secs(20) }
    }
}

/// Where the node comes from.
#[derive(Debug, Clone)]
pub enum NodeSpec {
    /// The plant starts `exe node ...` as its child, with these extra arguments.
    Child {
        /// The `fsw-sim` executable.
        exe: PathBuf,
        /// Extra arguments (fault injection in tests).
        args: Vec<String>,
    },
    /// Started by hand; the plant prints the command and waits.
    External,
}

/// Options of `fsw-sim sil`.
#[derive(Debug, Clone)]
pub struct SilOptions {
    /// Real-time pacing instead of lockstep.
    pub realtime: bool,
    /// Real time: the node must answer within this after the frame's release.
    pub deadline: Duration,
    /// Timeouts and waits.
    pub timing: Timing,
    /// The node.
    pub node: NodeSpec,
    /// Run tag (default: a fresh one).
    pub tag: Option<String>,
}

/// The configuration hash both sides compare: FNV-1a 64 over the configuration
/// file's bytes, then the controller's name, the base and attitude rates and the
/// scenario's fault-aware settings.
pub fn config_hash(scn: &Scenario) -> anyhow::Result<u64> {
    let bytes = std::fs::read(&scn.config_path).with_context(|| format!("reading {}", scn.config_path.display()))?;
    let c = &scn.config.controller;
    let mut h = vip_msgs::fnv1a64(vip_msgs::FNV_OFFSET, &bytes);
    h = vip_msgs::fnv1a64(h, scn.controller.name().as_bytes());
    h = vip_msgs::fnv1a64(h, &c.fdi_rate_hz.to_le_bytes());
    h = vip_msgs::fnv1a64(h, &c.rate_hz.to_le_bytes());
    // The controller's own settings, every field (Debug prints floats round-trip exact).
    h = vip_msgs::fnv1a64(h, format!("{:?}", scn.fault_aware).as_bytes());
    Ok(h)
}

/// This side's handshake for `scn`.
pub fn handshake(scn: &Scenario, role: u32, realtime: bool) -> anyhow::Result<Handshake> {
    Ok(Handshake {
        protocol_version: PROTOCOL_VERSION,
        role,
        config_hash: config_hash(scn)?,
        base_rate_hz: scn.config.controller.fdi_rate_hz,
        attitude_rate_hz: scn.config.controller.rate_hz,
        n_ticks: scn.n_steps() / scn.steps_per_fsw_tick() + 1,
        pid: std::process::id(),
        n_struts: u8::try_from(scn.config.n_struts()).unwrap_or(u8::MAX),
        realtime: u8::from(realtime),
        _pad: [0; 2],
    })
}

/// Why `theirs` is refused by a side that sent `mine`, if it is.
pub fn handshake_mismatch(mine: &Handshake, theirs: &Handshake) -> Option<String> {
    if theirs.protocol_version != mine.protocol_version {
        return Some(format!("protocol version {} against {} here", theirs.protocol_version, mine.protocol_version));
    }
    if theirs.config_hash != mine.config_hash {
        return Some(format!(
            "configuration hash {:016x} against {:016x} here (a different configuration file, controller or rate)",
            theirs.config_hash, mine.config_hash
        ));
    }
    if theirs.base_rate_hz != mine.base_rate_hz || theirs.attitude_rate_hz != mine.attitude_rate_hz {
        return Some(format!(
            "rates {} / {} Hz against {} / {} Hz here",
            theirs.base_rate_hz, theirs.attitude_rate_hz, mine.base_rate_hz, mine.attitude_rate_hz
        ));
    }
    if theirs.n_ticks != mine.n_ticks || theirs.n_struts != mine.n_struts {
        return Some(format!(
            "{} ticks, {} struts against {} ticks, {} struts here",
            theirs.n_ticks, theirs.n_struts, mine.n_ticks, mine.n_struts
        ));
    }
    None
}

/// A sensor frame and the target attitude as the wire message.
pub fn frame_to_msg(f: &SensorFrame<f64>, target: &UnitQuaternion<f64>, seq: u64, kind: u32) -> SensorMsg {
    let q = target.as_ref();
    let flag = |b: bool, bit: u32| if b { bit } else { 0 };
    SensorMsg {
        seq,
        tick: f.tick,
        kind,
        valid: flag(f.star_fresh, valid::STAR)
            | flag(f.bus_gyro_fresh, valid::BUS_GYRO)
            | flag(f.up_gyro_fresh, valid::UP_GYRO)
            | flag(f.struts_fresh, valid::STRUTS),
        time_s: f.time_s,
        star_q_inertial_from_bus: f.star_q_inertial_from_bus,
        omega_bus_rad_s: f.omega_bus_rad_s,
        omega_up_rad_s: f.omega_up_rad_s,
        strut_length_m: f.strut_length_m,
        strut_force_n: f.strut_force_n,
        gimbal_angle_rad: f.gimbal_angle_rad,
        gimbal_rate_rad_s: f.gimbal_rate_rad_s,
        target_q_inertial_from_target: [q.w, q.i, q.j, q.k],
        n_struts: f.n_struts,
        _pad: [0; 7],
    }
}

/// The wire message as the sensor frame and target attitude it carries.
pub fn msg_to_frame(m: &SensorMsg) -> (SensorFrame<f64>, UnitQuaternion<f64>) {
    let [w, i, j, k] = m.target_q_inertial_from_target;
    let frame = SensorFrame {
        tick: m.tick,
        time_s: m.time_s,
        star_q_inertial_from_bus: m.star_q_inertial_from_bus,
        star_fresh: m.valid & valid::STAR != 0,
        omega_bus_rad_s: m.omega_bus_rad_s,
        bus_gyro_fresh: m.valid & valid::BUS_GYRO != 0,
        omega_up_rad_s: m.omega_up_rad_s,
        up_gyro_fresh: m.valid & valid::UP_GYRO != 0,
        strut_length_m: m.strut_length_m,
        strut_force_n: m.strut_force_n,
        n_struts: m.n_struts,
        struts_fresh: m.valid & valid::STRUTS != 0,
        gimbal_angle_rad: m.gimbal_angle_rad,
        gimbal_rate_rad_s: m.gimbal_rate_rad_s,
    };
    // The plant sent a unit quaternion; renormalising would change its last bits.
    (frame, UnitQuaternion::new_unchecked(Quaternion::new(w, i, j, k)))
}

/// A command as the wire message.
pub fn command_to_msg(c: &ActuatorCommand<f64>) -> CommandMsg {
    CommandMsg {
        tick: c.tick,
        gimbal_rate_cmd_rad_s: c.gimbal_rate_cmd_rad_s,
        strut_force_cmd_n: c.strut_force_cmd_n,
        torque_cmd_up_nm: c.torque_cmd_up_nm,
        singularity_measure: c.singularity_measure,
        mode: c.mode as u8,
        _pad: [0; 7],
    }
}

/// The wire message as a command (an unknown mode number reads as standby).
pub fn msg_to_command(m: &CommandMsg) -> ActuatorCommand<f64> {
    ActuatorCommand {
        tick: m.tick,
        gimbal_rate_cmd_rad_s: m.gimbal_rate_cmd_rad_s,
        strut_force_cmd_n: m.strut_force_cmd_n,
        mode: Mode::from_code(m.mode).unwrap_or(Mode::Standby),
        torque_cmd_up_nm: m.torque_cmd_up_nm,
        singularity_measure: m.singularity_measure,
    }
}

/// `fsw-sim sil`: runs the scenario with the flight software in a node process, writes
/// the outputs of `fsw-sim run` plus `sil.json` (and, in real time, the timing figures
/// in `summary.json` and the report).
pub fn sil(scenario: &Path, out: Option<&Path>, opts: &SilOptions) -> anyhow::Result<()> {
    let scn = crate::scenario::load_scenario(scenario)?;
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| Path::new("out").join(format!("{}-sil", scn.name)));
    let mut link = plant::IoxLink::connect(&scn, scenario, opts)?;
    // Until the run ends, the directory says it is incomplete (even if this process is
    // killed): no summary.json of an earlier run, and a sil.json saying so.
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let _ = std::fs::remove_file(dir.join("summary.json"));
    std::fs::write(dir.join("sil.json"), "{ \"complete\": false, \"state\": \"running, or the plant was killed\" }\n")
        .with_context(|| format!("writing {}", dir.join("sil.json").display()))?;
    let mode = if opts.realtime { "real time" } else { "lockstep" };
    eprintln!("sil: {} ({mode}), flight software in {}", scn.name, link.peer_description());
    let result = crate::sim::run_with(&scn, Some(&dir), &mut link, |_| {});
    let result = match result {
        Ok(r) => r,
        Err(e) => {
            link.abort();
            return Err(e);
        }
    };
    let s = &result.summary;
    // The run's outputs are complete once the loop is; a node that then fails to stop
    // cleanly is reported in sil.json and by the exit status.
    let stop_error = if s.error.is_none() {
        link.stop().err()
    } else {
        link.abort();
        None
    };
    let mut stats = link.stats_json(s.error.is_none());
    if let Some(e) = &stop_error {
        stats["stop_error"] = serde_json::Value::String(format!("{e:#}"));
    }
    let path = dir.join("sil.json");
    let mut f = std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
    serde_json::to_writer_pretty(&mut f, &stats)?;
    writeln!(f)?;
    crate::report::write_report(&dir)?;
    append_report(&dir, &link.report_section())?;
    let mut o = std::io::stdout().lock();
    writeln!(o, "{}", s.verdict)?;
    writeln!(o, "{}", link.one_line())?;
    writeln!(o, "outputs in {}", dir.display())?;
    if let Some(e) = stop_error {
        return Err(e.context("the run is complete, but the node did not stop cleanly"));
    }
    if let Some(e) = &s.error {
        anyhow::bail!(
            "the run stopped at t = {:.3} s: {e} (partial outputs in {}, marked \"complete\": false)",
            s.sim_time_s,
            dir.display()
        );
    }
    Ok(())
}

fn append_report(dir: &Path, section: &str) -> anyhow::Result<()> {
    let path = dir.join("report.md");
    let mut f = std::fs::OpenOptions::new().append(true).open(&path).with_context(|| format!("opening {}", path.display()))?;
    f.write_all(section.as_bytes())?;
    Ok(())
}

/// Arguments of `fsw-sim sil`.
#[derive(Debug, Clone, clap::Args)]
pub struct SilArgs {
    /// Scenario file (e.g. scenarios/nominal.toml).
    pub scenario: PathBuf,
    /// Output directory (default: `out/<scenario name>-sil`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Pace the plant at the base tick rate against the monotonic clock (default: lockstep).
    #[arg(long)]
    pub realtime: bool,
    /// `child`: the plant starts the node; `external`: it prints the command and waits for
    /// a node started by hand (`fsw-sim node ...`).
    #[arg(long, value_parser = ["child", "external"], default_value = "child")]
    pub node: String,
    /// Real time: the node must answer within this after each frame's release, us.
    #[arg(long, default_value_t = 500)]
    pub deadline_us: u64,
    /// Reply timeout, ms: lockstep probes the node after it and gives the probe as long
    /// again; real time calls twice it without any reply a hang.
    #[arg(long, default_value_t = 500)]
    pub timeout_ms: u64,
    /// How long either side polls before it blocks, us.
    #[arg(long, default_value_t = 50)]
    pub spin_us: u64,
    /// How long to wait for the node's handshake, s (default 20 for a child, 600 for an external node).
    #[arg(long)]
    pub connect_timeout_s: Option<u64>,
    /// The run's link tag (default: a fresh one).
    #[arg(long, hide = true)]
    pub tag: Option<String>,
    /// An extra argument for the child node (tests: `--node-arg=--inject --node-arg=drop:5`).
    #[arg(long = "node-arg", hide = true, allow_hyphen_values = true)]
    pub node_args: Vec<String>,
    /// The node executable (default: this one).
    #[arg(long, hide = true)]
    pub node_exe: Option<PathBuf>,
}

/// Arguments of `fsw-sim node`.
#[derive(Debug, Clone, clap::Args)]
pub struct NodeArgs {
    /// The scenario the plant runs (its configuration and controller).
    pub scenario: PathBuf,
    /// The link tag the plant printed.
    #[arg(long)]
    pub link: String,
    /// How long to poll for the next frame before blocking, us.
    #[arg(long, default_value_t = 50)]
    pub spin_us: u64,
    /// Started by the plant: exit when the parent process goes.
    #[arg(long, hide = true)]
    pub child: bool,
    /// Fault injection for tests: drop:K, dup:K, reorder:K, hang:K, die:K, bad-version, bad-hash.
    #[arg(long, hide = true)]
    pub inject: Option<node::Inject>,
}

/// `fsw-sim sil` from its arguments.
pub fn sil_command(a: &SilArgs) -> anyhow::Result<()> {
    let external = a.node == "external";
    let node = if external {
        NodeSpec::External
    } else {
        let exe = match &a.node_exe {
            Some(p) => p.clone(),
            None => std::env::current_exe().context("locating this executable to start the node")?,
        };
        NodeSpec::Child { exe, args: a.node_args.iter().cloned().chain(["--spin-us".to_string(), a.spin_us.to_string()]).collect() }
    };
    let timing = Timing {
        reply_timeout: Duration::from_millis(a.timeout_ms.max(1)),
        spin: Duration::from_micros(a.spin_us),
        connect_timeout: Duration::from_secs(a.connect_timeout_s.unwrap_or(if external { 600 } else { 20 })),
    };
    let opts = SilOptions { realtime: a.realtime, deadline: Duration::from_micros(a.deadline_us.max(1)), timing, node, tag: a.tag.clone() };
    sil(&a.scenario, a.out.as_deref(), &opts)
}

/// `fsw-sim node` from its arguments.
pub fn node_command(a: &NodeArgs) -> anyhow::Result<()> {
    let opts = node::NodeOptions { tag: a.link.clone(), child: a.child, inject: a.inject, spin: Duration::from_micros(a.spin_us) };
    node::run(&a.scenario, &opts)
}
