//! Processor in the loop (`fsw-sim pil`, `docs/embedding.md`): the flight software in
//! `f32` on the Cortex-M4F under QEMU, in the closed loop with the plant, against the same
//! scenario run in one process with the `f64` flight software (`fsw-sim run`).
//!
//! For the nominal (baseline controller), fractured (eq. 2 and captive), stuck and dead
//! length-encoder scenarios of `firmware/pil/`:
//! - the same verdict (its text with every number masked), stability and lost axes;
//! - the pointing figures within [`POINTING_TOL_DEG`] (why that bound: there);
//! - the same detections and sensor detections, at the same tick, and the same false alarms;
//! - the same mode on every tick (the mode of each tick's command);
//! - the board's timing: every tick counted, no deadline missed, the worst tick under
//!   `firmware/budget.toml`'s aim (or its `[aims_missed]` ceiling while it is missed), reported.
//!
//! And the link's faults: QEMU killed mid-run is detected within 1 s with a non-zero exit
//! and partial outputs marked incomplete; a frame corrupted either way and a hung board
//! are each reported.
//!
//! These need `qemu-system-arm` and build the firmware (`cargo build --release` in
//! `firmware/`), so they run when `VIP_PIL=1` is set (`.ci/run` sets it in a step of its
//! own, after `firmware/run` has installed QEMU); without it each test says it did not
//! run. Any failure to start the board with `VIP_PIL=1` fails the test.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use fsw_sim::link::pil::{PilInject, PilLink, PilOptions, TargetFigures};
use fsw_sim::link::{FswLink, InProcess};
use fsw_sim::run::summary::Summary;
use nalgebra::UnitQuaternion;
use vip_fsw::{ActuatorCommand, SensorFrame};

/// Largest difference allowed between a pointing figure (deg) of the board's loop and
/// the host's. The board computes in `f32`: its attitude estimate is quantised at one
/// unit in the last place of a unit quaternion's component, 2^-24 rad = 3.4e-6 deg, and
/// the commands differ from the host's by about that relative amount (firmware/run:
/// < 1e-6 rad/s of gimbal rate). In a stable loop those differences stay of that order
/// instead of growing: 1e-5 deg is three such quanta (the fractured run measured 1.2e-8 deg).
const POINTING_TOL_DEG: f64 = 1e-5;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

/// Whether the PIL tests run; says so when they do not.
fn enabled(test: &str) -> bool {
    let on = std::env::var("VIP_PIL").is_ok_and(|v| v == "1");
    if !on {
        eprintln!("{test}: NOT RUN (set VIP_PIL=1; it needs qemu-system-arm: .ci/run runs it)");
    }
    on
}

/// The firmware, built once per test process.
fn elf() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            let fw = workspace_root().join("firmware");
            let st = Command::new("cargo")
                .args(["build", "--release", "-q", "--bin", "vip-pil"])
                .current_dir(&fw)
                .env("CARGO_TARGET_DIR", fw.join("target"))
                .stdin(Stdio::null())
                .status()
                .expect("cargo");
            assert!(st.success(), "building the PIL firmware failed");
            fw.join("target/thumbv7em-none-eabihf/release/vip-pil")
        })
        .clone()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vip-pil-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn options(dir: &Path, inject: Option<PilInject>) -> PilOptions {
    PilOptions {
        elf: elf(),
        qemu: PathBuf::from("qemu-system-arm"),
        // Generous: a loaded 2-core machine; a healthy tick answers in tens of ms.
        reply_timeout: Duration::from_secs(5),
        connect_timeout: Duration::from_secs(30),
        core_clock_hz: 168e6,
        cycles_per_instruction: 2.0,
        qemu_log: dir.join("qemu.log"),
        inject,
        board_socket: None,
    }
}

/// A link that records each tick's mode and strut health.
struct Tap<L> {
    inner: L,
    modes: Vec<u8>,
    health: Vec<[u8; 8]>,
}

impl<L: FswLink> FswLink for Tap<L> {
    fn exchange(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>> {
        let c = self.inner.exchange(frame, target)?;
        self.modes.push(c.mode as u8);
        self.health.push(self.inner.telemetry().map_or([0; 8], |t| t.strut_health));
        Ok(c)
    }
    fn telemetry(&self) -> Option<&vip_msgs::TelemetryMsg> {
        self.inner.telemetry()
    }
    fn target_summary(&self) -> Option<TargetFigures> {
        self.inner.target_summary()
    }
}

struct Run {
    summary: Summary,
    modes: Vec<u8>,
    health: Vec<[u8; 8]>,
}

fn run_host(path: &Path) -> Run {
    let prepared = fsw_sim::run::prepare::load(path).unwrap();
    let mut tap = Tap { inner: InProcess::new(prepared.scenario()).unwrap(), modes: vec![], health: vec![] };
    let r = fsw_sim::run::run_with(&prepared, None, &mut tap, |_| {}).unwrap();
    Run { summary: r.summary, modes: tap.modes, health: tap.health }
}

fn run_board(path: &Path, dir: &Path) -> (Run, f64) {
    let prepared = fsw_sim::run::prepare::load(path).unwrap();
    let link = PilLink::start(prepared.scenario(), options(dir, None)).unwrap();
    let mut tap = Tap { inner: link, modes: vec![], health: vec![] };
    let t0 = Instant::now();
    let r = fsw_sim::run::run_with(&prepared, None, &mut tap, |_| {}).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    tap.inner.stop().unwrap();
    (Run { summary: r.summary, modes: tap.modes, health: tap.health }, wall)
}

/// The verdict with every number masked (the figures are compared with a tolerance).
fn masked(v: &str) -> String {
    let mut out = String::new();
    let mut in_num = false;
    for ch in v.chars() {
        let numeric = ch.is_ascii_digit() || (in_num && (ch == '.' || ch == 'e'));
        if numeric {
            if !in_num {
                out.push('#');
            }
        } else {
            out.push(ch);
        }
        in_num = numeric;
    }
    out
}

/// The worst tick's limit in firmware/budget.toml: its `[aims_missed]` ceiling while the
/// aim is missed, otherwise the `[aims]` aim itself (30 000 instructions).
fn worst_tick_ceiling() -> u32 {
    let text = std::fs::read_to_string(workspace_root().join("firmware/budget.toml")).unwrap();
    let (mut section, mut aim, mut missed) = ("", None, None);
    for line in text.lines() {
        let line = line.split('#').next().unwrap().trim();
        if line.starts_with('[') {
            section = line;
        } else if let Some(v) = line.strip_prefix("worst_tick_instructions") {
            let v: u32 = v.trim_start_matches([' ', '=']).replace('_', "").parse().unwrap();
            match section {
                "[aims]" => aim = Some(v),
                "[aims_missed]" => missed = Some(v),
                _ => {}
            }
        }
    }
    missed.or(aim).expect("firmware/budget.toml has no [aims] worst_tick_instructions")
}

fn compare(name: &str) {
    let path = workspace_root().join(format!("firmware/pil/{name}.toml"));
    let dir = temp(name);
    let host = run_host(&path);
    let (board, wall) = run_board(&path, &dir);
    let (h, b) = (&host.summary, &board.summary);
    assert!(h.complete && b.complete, "{name}: {:?} {:?}", h.error, b.error);
    assert_eq!(masked(&b.verdict), masked(&h.verdict), "{name}: verdicts\n board: {}\n host:  {}", b.verdict, h.verdict);
    assert_eq!(b.figures.stable, h.figures.stable, "{name}");
    let figs = [
        ("pointing_error_rms_deg", b.figures.pointing_error_rms_deg, h.figures.pointing_error_rms_deg),
        ("pointing_error_max_deg", b.figures.pointing_error_max_deg, h.figures.pointing_error_max_deg),
        ("final_attitude_error_deg", b.figures.final_attitude_error_deg, h.figures.final_attitude_error_deg),
    ];
    for (what, x, y) in figs {
        assert!((x - y).abs() <= POINTING_TOL_DEG, "{name}: {what} board {x} host {y} (differ by {:.2e} deg)", (x - y).abs());
        eprintln!("{name}: {what} board {x:.9} host {y:.9}, difference {:.2e} deg", (x - y).abs());
    }
    let ser = |v: &dyn erased::Ser| v.json();
    assert_eq!(ser(&b.faults.detections), ser(&h.faults.detections), "{name}: detections");
    assert_eq!(ser(&b.faults.sensor_detections), ser(&h.faults.sensor_detections), "{name}: sensor detections");
    assert_eq!(ser(&b.faults.false_alarms), ser(&h.faults.false_alarms), "{name}: false alarms");
    assert_eq!(
        ser(&b.faults.lost_axes.iter().map(|a| a.strut).collect::<Vec<_>>()),
        ser(&h.faults.lost_axes.iter().map(|a| a.strut).collect::<Vec<_>>()),
        "{name}: lost axes"
    );
    assert_eq!(board.modes.len(), host.modes.len(), "{name}");
    let first_mode_diff = board.modes.iter().zip(&host.modes).position(|(a, b)| a != b);
    assert_eq!(first_mode_diff, None, "{name}: the mode differs first at tick {first_mode_diff:?}");
    let first_health_diff = board.health.iter().zip(&host.health).position(|(a, b)| a != b);
    assert_eq!(first_health_diff, None, "{name}: the strut health differs first at tick {first_health_diff:?}");
    let t = b.target.as_ref().expect("target figures");
    assert_eq!(t.ticks as usize, board.modes.len());
    assert_eq!(t.deadline_misses, 0, "{name}: {t:?}");
    let ceiling = worst_tick_ceiling();
    assert!(
        t.worst_tick_instructions > 0 && t.worst_tick_instructions < ceiling,
        "{name}: worst tick {} (ceiling {ceiling})",
        t.worst_tick_instructions
    );
    eprintln!(
        "{name}: {} ticks on the board in {wall:.1} s ({:.1} ms per tick); worst tick {} instructions (tick {}, {}), {:.1} % of the deadline; {}",
        t.ticks,
        1e3 * wall / t.ticks as f64,
        t.worst_tick_instructions,
        t.worst_tick,
        t.worst_tick_kind,
        100.0 * t.worst_tick_fraction_of_deadline,
        if t.worst_tick_instructions >= 30_000 { "the 30 000-instruction aim is missed" } else { "under the 30 000 aim" }
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// JSON text of a serialisable value (the fault figures compare as their summary text).
mod erased {
    pub trait Ser {
        fn json(&self) -> String;
    }
    impl<T: serde::Serialize> Ser for T {
        fn json(&self) -> String {
            serde_json::to_string(self).unwrap()
        }
    }
}

#[test]
fn pil_nominal_baseline_matches_the_host() {
    if enabled("pil_nominal_baseline_matches_the_host") {
        compare("nominal");
    }
}

#[test]
fn pil_fractured_eq2_matches_the_host() {
    if enabled("pil_fractured_eq2_matches_the_host") {
        compare("fractured-eq2");
    }
}

#[test]
fn pil_fractured_captive_matches_the_host() {
    if enabled("pil_fractured_captive_matches_the_host") {
        compare("fractured-captive");
    }
}

#[test]
fn pil_stuck_matches_the_host() {
    if enabled("pil_stuck_matches_the_host") {
        compare("stuck");
    }
}

#[test]
fn pil_dead_length_encoder_matches_the_host() {
    if enabled("pil_dead_length_encoder_matches_the_host") {
        compare("sensor-length-dead");
    }
}

fn cli() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fsw-sim"));
    c.current_dir(workspace_root()).stdin(Stdio::null());
    c
}

/// `summary.json` of a run directory.
fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn pil_qemu_killed_mid_run_is_detected_within_a_second() {
    if !enabled("pil_qemu_killed_mid_run_is_detected_within_a_second") {
        return;
    }
    use std::io::{BufRead, BufReader};
    let dir = temp("killed");
    let elf = elf();
    let mut child = cli()
        .args(["pil", "firmware/pil/fractured-eq2.toml", "--out"])
        .arg(&dir)
        .arg("--elf")
        .arg(&elf)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The plant names QEMU's pid once the board has answered the hello.
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    let pid: u32 =
        line.split("(pid ").nth(1).and_then(|r| r.split(')').next()).and_then(|p| p.parse().ok()).unwrap_or_else(|| panic!("{line}"));
    // Let it run some ticks, then kill QEMU from outside, as a crash would.
    std::thread::sleep(Duration::from_secs(3));
    let killed = Instant::now();
    assert!(Command::new("kill").args(["-KILL", &pid.to_string()]).status().unwrap().success());
    let st = child.wait().unwrap();
    let latency = killed.elapsed();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    eprintln!("QEMU killed: the plant exited {st} after {:.0} ms: {}", latency.as_secs_f64() * 1e3, rest.trim());
    assert!(!st.success());
    assert!(latency < Duration::from_secs(1), "detected after {latency:?}");
    assert!(rest.contains("QEMU exited") || rest.contains("closed"), "{rest}");
    let s = summary(&dir);
    assert_eq!(s["complete"], false, "{s}");
    assert!(s["error"].as_str().unwrap().contains("tick"), "{s}");
    let pil: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("pil.json")).unwrap()).unwrap();
    assert_eq!(pil["complete"], false);
    // The ticks done before the kill are in the per-tick file and the summary.
    let ticks = std::fs::read_to_string(dir.join("target_ticks.csv")).unwrap().lines().count() - 1;
    assert!(ticks > 0 && ticks as u64 == s["target"]["ticks"].as_u64().unwrap(), "{ticks}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs the nominal scenario with an injected link fault; returns the error text.
fn faulted(inject: &str) -> (String, serde_json::Value) {
    let dir = temp(&inject.replace(':', "-"));
    let elf = elf();
    let out = cli()
        .args(["pil", "firmware/pil/nominal.toml", "--timeout-ms", "1000", "--inject", inject, "--out"])
        .arg(&dir)
        .arg("--elf")
        .arg(&elf)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{inject}: {err}");
    let s = summary(&dir);
    assert_eq!(s["complete"], false, "{inject}: {s}");
    let pil: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("pil.json")).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (err, pil)
}

#[test]
fn pil_link_faults_are_each_reported() {
    if !enabled("pil_link_faults_are_each_reported") {
        return;
    }
    let (e, _) = faulted("corrupt-frame:100");
    assert!(e.contains("tick 100") && e.contains("refused a frame that failed its CRC"), "{e}");
    let (e, _) = faulted("corrupt-reply:100");
    assert!(e.contains("tick 100") && e.contains("corrupt frame from the board") && e.contains("CRC"), "{e}");
    let (e, pil) = faulted("stop:100");
    assert!(e.contains("tick 100") && e.contains("the board hangs"), "{e}");
    // Called a hang after the reply timeout (1 s), not long after.
    let latency = pil["detection_latency_s"].as_f64().unwrap();
    assert!((1.0..3.0).contains(&latency), "{latency}");
    let (e, _) = faulted("kill:100");
    assert!(e.contains("tick 100") && e.contains("QEMU exited"), "{e}");
}

#[test]
fn pil_refuses_a_scenario_whose_parameters_differ() {
    if !enabled("pil_refuses_a_scenario_whose_parameters_differ") {
        return;
    }
    // The same scenario with another dither: another parameter table than the board's.
    let dir = temp("dither");
    let text = std::fs::read_to_string(workspace_root().join("firmware/pil/fractured-eq2.toml")).unwrap();
    let scn = dir.join("dither.toml");
    let config = workspace_root().join("config/vip-reference.toml");
    std::fs::write(
        &scn,
        text.replace("\"../../config/vip-reference.toml\"", &format!("{:?}", config.display().to_string()))
            + "\n[fault_aware]\ndither = 0.3\n",
    )
    .unwrap();
    let out = cli().arg("pil").arg(&scn).arg("--out").arg(dir.join("out")).arg("--elf").arg(elf()).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("the board refused the scenario") && err.contains("parameter table"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
