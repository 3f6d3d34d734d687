//! `fsw-sim pil`: a scenario with the flight software on a Cortex-M4F under QEMU,
//! over the board's UART (processor in the loop, `link::pil`).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use serde::Serialize;

use crate::link::pil::{PilInject, PilLink, PilOptions, TargetFigures, write_counts};

/// Arguments of `fsw-sim pil`.
#[derive(Debug, Clone, clap::Args)]
pub struct PilArgs {
    /// Scenario file (its configuration must be the one the firmware's parameter table
    /// was generated from: config/vip-reference.toml, 0.25 N dither).
    pub scenario: PathBuf,
    /// Output directory (default: `out/<scenario name>-pil`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The firmware (default: firmware/target/thumbv7em-none-eabihf/release/vip-pil).
    #[arg(long)]
    pub elf: Option<PathBuf>,
    /// The emulator.
    #[arg(long, default_value = "qemu-system-arm")]
    pub qemu: PathBuf,
    /// The flight computer's core clock, MHz: the deadline is the base period at it.
    #[arg(long, default_value_t = 168.0)]
    pub core_clock_mhz: f64,
    /// Cycles per instruction the deadline assumes (QEMU counts instructions; a real
    /// M4 spends more cycles than instructions: docs/embedding.md).
    #[arg(long, default_value_t = 2.0)]
    pub cycles_per_instruction: f64,
    /// Longest wait for a tick's reply, ms, before the board is called hung.
    #[arg(long, default_value_t = 1000)]
    pub timeout_ms: u64,
    /// Longest wait for QEMU's socket and the board's hello, s.
    #[arg(long, default_value_t = 20)]
    pub connect_timeout_s: u64,
    /// A board of one's own: the Unix-domain socket that bridges to its UART (QEMU is
    /// not started; see docs/embedding.md, "The serial protocol").
    #[arg(long)]
    pub board_socket: Option<PathBuf>,
    /// Link fault injection for tests: corrupt-frame:K, corrupt-reply:K, kill:K, stop:K.
    #[arg(long, hide = true)]
    pub inject: Option<PilInject>,
}

/// `pil.json`: how the link went.
#[derive(Debug, Serialize)]
struct PilStats {
    complete: bool,
    board: String,
    ticks_exchanged: u64,
    wall_time_s: f64,
    wall_time_per_tick_us: f64,
    error: Option<String>,
    stop_error: Option<String>,
    /// Seconds from an injected link fault to the run's stop (tests).
    detection_latency_s: Option<f64>,
}

/// The firmware `fsw-sim pil` runs by default, relative to the workspace root.
pub const DEFAULT_ELF: &str = "firmware/target/thumbv7em-none-eabihf/release/vip-pil";

/// `fsw-sim pil` from its arguments.
pub fn pil_command(a: &PilArgs) -> anyhow::Result<()> {
    if !(a.core_clock_mhz > 0.0 && a.cycles_per_instruction > 0.0) {
        anyhow::bail!("--core-clock-mhz and --cycles-per-instruction must be positive");
    }
    let prepared = crate::run::prepare::load(&a.scenario)?;
    let scn = prepared.scenario();
    let dir = a.out.clone().unwrap_or_else(|| Path::new("out").join(format!("{}-pil", scn.name)));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    // Until the run ends, the directory says it is incomplete (even if this process is killed).
    let _ = std::fs::remove_file(dir.join("summary.json"));
    std::fs::write(dir.join("pil.json"), "{ \"complete\": false, \"state\": \"running, or the plant was killed\" }\n")
        .with_context(|| format!("writing {}", dir.join("pil.json").display()))?;
    let opts = PilOptions {
        elf: a.elf.clone().unwrap_or_else(|| PathBuf::from(DEFAULT_ELF)),
        qemu: a.qemu.clone(),
        reply_timeout: Duration::from_millis(a.timeout_ms.max(1)),
        connect_timeout: Duration::from_secs(a.connect_timeout_s.max(1)),
        core_clock_hz: a.core_clock_mhz * 1e6,
        cycles_per_instruction: a.cycles_per_instruction,
        qemu_log: dir.join("qemu.log"),
        inject: a.inject,
        board_socket: a.board_socket.clone(),
    };
    let mut link = PilLink::start(scn, opts)?;
    eprintln!("pil: {}, flight software on {}", scn.name, link.peer_description());
    let t0 = Instant::now();
    let result = crate::output::run_dir::run_with(&prepared, &dir, &mut link, |_| {});
    let wall = t0.elapsed().as_secs_f64();
    write_counts(&dir, link.counts())?;
    let result = result?;
    let s = &result.summary;
    let stop_error = if s.error.is_none() { link.stop().err() } else { None };
    let n = link.counts().len() as u64;
    let stats = PilStats {
        complete: s.error.is_none() && stop_error.is_none(),
        board: link.peer_description(),
        ticks_exchanged: n,
        wall_time_s: wall,
        wall_time_per_tick_us: wall / (n.max(1) as f64) * 1e6,
        error: s.error.clone(),
        stop_error: stop_error.as_ref().map(|e| format!("{e:#}")),
        detection_latency_s: link.detection_latency_s,
    };
    let path = dir.join("pil.json");
    let mut f = std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
    serde_json::to_writer_pretty(&mut f, &stats).with_context(|| format!("writing {}", path.display()))?;
    writeln!(f)?;
    crate::output::report::write_report(&dir)?;
    append_report(&dir, &report_section(&link.figures(), &stats))?;
    let mut o = std::io::stdout().lock();
    writeln!(o, "{}", s.verdict)?;
    writeln!(o, "{}", one_line(&link.figures()))?;
    writeln!(o, "outputs in {}", dir.display())?;
    if let Some(e) = stop_error {
        return Err(e.context("the run is complete, but the board did not stop cleanly"));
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

fn one_line(t: &TargetFigures) -> String {
    format!(
        "target: {} ticks, worst {} instructions (tick {}, {}), deadline {:.0} instructions ({} MHz, {} cycles/instruction), {} misses",
        t.ticks,
        t.worst_tick_instructions,
        t.worst_tick,
        t.worst_tick_kind,
        t.deadline_instructions,
        t.core_clock_hz / 1e6,
        t.cycles_per_instruction,
        t.deadline_misses
    )
}

fn report_section(t: &TargetFigures, st: &PilStats) -> String {
    let mut s = String::from("\n## Processor in the loop\n\n");
    s.push_str(&format!("{}\n\n", st.board));
    s.push_str("| tick kind | ticks | median [instr] | p99 [instr] | max [instr] |\n|---|---|---|---|---|\n");
    for (k, f) in &t.kinds {
        s.push_str(&format!("| {k} | {} | {} | {} | {} |\n", f.ticks, f.median, f.p99, f.max));
    }
    s.push_str(&format!(
        "\nWorst tick {} instructions (tick {}, {}); deadline {:.0} instructions (the {} ms base period at {} MHz, {} cycles per instruction): \
         {} misses, the worst at {:.1} % of it. Wall time {:.1} s ({:.0} us per tick).\n",
        t.worst_tick_instructions,
        t.worst_tick,
        t.worst_tick_kind,
        t.deadline_instructions,
        1e3 * t.deadline_instructions * t.cycles_per_instruction / t.core_clock_hz,
        t.core_clock_hz / 1e6,
        t.cycles_per_instruction,
        t.deadline_misses,
        100.0 * t.worst_tick_fraction_of_deadline,
        st.wall_time_s,
        st.wall_time_per_tick_us
    ));
    s
}

fn append_report(dir: &Path, section: &str) -> anyhow::Result<()> {
    let path = dir.join("report.md");
    let mut f = std::fs::OpenOptions::new().append(true).open(&path).with_context(|| format!("opening {}", path.display()))?;
    f.write_all(section.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
