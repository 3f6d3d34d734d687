//! The target's timing over a processor-in-the-loop run: each tick's instruction count
//! as the board reported it ([`TickCount`]), their distribution per tick kind, the worst
//! tick and the deadline misses ([`TargetFigures`], `summary.json` `"target"`), and the
//! per-tick file `target_ticks.csv`.
//!
//! The deadline, in instructions: `f_core / f_base / CPI` (the base period at the flight
//! computer's core clock, divided by the cycles per instruction assumed).

use std::path::Path;

use anyhow::Context;
use serde::{Deserialize, Serialize};
use vip_msgs::serial::tick_kind;

use super::PilOptions;

/// One tick as the board counted it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TickCount {
    /// Base tick.
    pub tick: u64,
    /// `vip_msgs::serial::tick_kind`.
    pub kind: u8,
    /// Instructions of the step.
    pub instructions: u32,
}

/// The distribution of one tick kind's instruction counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KindFigures {
    /// Ticks of this kind.
    pub ticks: u64,
    /// Median instructions.
    pub median: u32,
    /// 99th percentile (nearest rank).
    pub p99: u32,
    /// Largest.
    pub max: u32,
}

/// The target's timing over a processor-in-the-loop run (`summary.json` `"target"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetFigures {
    /// What ran the flight software.
    pub board: String,
    /// Ticks stepped on the board.
    pub ticks: u64,
    /// The most instructions one step took.
    pub worst_tick_instructions: u32,
    /// The tick of that step.
    pub worst_tick: u64,
    /// Its kind (monitor, attitude, reconfigure).
    pub worst_tick_kind: String,
    /// Per tick kind: monitor, attitude, reconfigure.
    pub kinds: std::collections::BTreeMap<String, KindFigures>,
    /// Resolution of the counts, instructions.
    pub instructions_resolution: u32,
    /// The count of an empty measurement (two readings with nothing between).
    pub instructions_overhead: u32,
    /// The flight computer's core clock the deadline assumes, Hz.
    pub core_clock_hz: f64,
    /// Cycles per instruction the deadline assumes.
    pub cycles_per_instruction: f64,
    /// The deadline: instructions that fit the base period at that clock.
    pub deadline_instructions: f64,
    /// Ticks over the deadline.
    pub deadline_misses: u64,
    /// The worst tick as a fraction of the deadline.
    pub worst_tick_fraction_of_deadline: f64,
}

/// Name of a tick kind code.
pub fn kind_name(k: u8) -> &'static str {
    match k {
        tick_kind::MONITOR => "monitor",
        tick_kind::ATTITUDE => "attitude",
        tick_kind::RECONFIGURE => "reconfigure",
        _ => "unknown",
    }
}

/// Nearest-rank percentile `p` (0..=100) of sorted `xs`.
fn percentile(xs: &[u32], p: f64) -> u32 {
    if xs.is_empty() {
        return 0;
    }
    let rank = ((p / 100.0) * xs.len() as f64).ceil() as usize;
    xs.get(rank.clamp(1, xs.len()) - 1).copied().unwrap_or(0)
}

/// The figures of `counts` against the deadline the options give.
pub fn target_figures(counts: &[TickCount], opts: &PilOptions, base_rate_hz: f64, resolution: u32, overhead: u32) -> TargetFigures {
    let deadline = opts.core_clock_hz / base_rate_hz / opts.cycles_per_instruction;
    let mut kinds = std::collections::BTreeMap::new();
    for k in [tick_kind::MONITOR, tick_kind::ATTITUDE, tick_kind::RECONFIGURE] {
        let mut xs: Vec<u32> = counts.iter().filter(|c| c.kind == k).map(|c| c.instructions).collect();
        xs.sort_unstable();
        kinds.insert(
            kind_name(k).to_string(),
            KindFigures {
                ticks: xs.len() as u64,
                median: percentile(&xs, 50.0),
                p99: percentile(&xs, 99.0),
                max: xs.last().copied().unwrap_or(0),
            },
        );
    }
    let worst = counts.iter().max_by_key(|c| (c.instructions, std::cmp::Reverse(c.tick))).copied();
    let w = worst.map_or(0, |c| c.instructions);
    TargetFigures {
        board: "QEMU mps2-an386 (Cortex-M4F), -icount shift=0".to_string(),
        ticks: counts.len() as u64,
        worst_tick_instructions: w,
        worst_tick: worst.map_or(0, |c| c.tick),
        worst_tick_kind: worst.map_or("none", |c| kind_name(c.kind)).to_string(),
        kinds,
        instructions_resolution: resolution,
        instructions_overhead: overhead,
        core_clock_hz: opts.core_clock_hz,
        cycles_per_instruction: opts.cycles_per_instruction,
        deadline_instructions: deadline,
        deadline_misses: counts.iter().filter(|c| f64::from(c.instructions) > deadline).count() as u64,
        worst_tick_fraction_of_deadline: f64::from(w) / deadline,
    }
}

/// Writes the per-tick counts as `target_ticks.csv` (tick, kind, instructions) in `dir`.
pub fn write_counts(dir: &Path, counts: &[TickCount]) -> anyhow::Result<()> {
    let path = dir.join("target_ticks.csv");
    let mut s = String::with_capacity(24 * counts.len() + 32);
    s.push_str("tick,kind,instructions\n");
    for c in counts {
        s.push_str(&format!("{},{},{}\n", c.tick, kind_name(c.kind), c.instructions));
    }
    std::fs::write(&path, s).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;
    use std::time::Duration;

    use super::*;

    fn opts() -> PilOptions {
        PilOptions {
            elf: PathBuf::new(),
            qemu: PathBuf::new(),
            reply_timeout: Duration::from_secs(1),
            connect_timeout: Duration::from_secs(1),
            core_clock_hz: 168e6,
            cycles_per_instruction: 2.0,
            qemu_log: PathBuf::new(),
            inject: None,
            board_socket: None,
        }
    }

    #[test]
    fn figures_by_hand() {
        let c = |tick, kind, instructions| TickCount { tick, kind, instructions };
        let counts = [
            c(0, tick_kind::ATTITUDE, 30_000),
            c(1, tick_kind::MONITOR, 100),
            c(2, tick_kind::MONITOR, 300),
            c(3, tick_kind::MONITOR, 200),
            c(4, tick_kind::RECONFIGURE, 90_000),
        ];
        let f = target_figures(&counts, &opts(), 1000.0, 40, 0);
        // 168 MHz / 1 kHz / 2 cycles per instruction = 84 000 instructions.
        assert_eq!(f.deadline_instructions, 84_000.0);
        assert_eq!((f.deadline_misses, f.worst_tick, f.worst_tick_instructions), (1, 4, 90_000));
        assert_eq!(f.worst_tick_kind, "reconfigure");
        let m = &f.kinds["monitor"];
        assert_eq!((m.ticks, m.median, m.p99, m.max), (3, 200, 300, 300));
        assert_eq!(f.kinds["attitude"].ticks, 1);
    }
}
