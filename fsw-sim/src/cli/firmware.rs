//! `fsw-sim record`: the stream the Cortex-M4F firmware checks itself against: a
//! fault-aware scenario's closed loop with the in-process `f64` controller, recorded by
//! the [`Recorder`] wrapper (the format is in `link::record`).

use std::io::Write as _;
use std::path::Path;

use anyhow::Context;

use crate::input::scenario::ControllerKind;
use crate::link::InProcess;
use crate::link::record::Recorder;

/// `fsw-sim record`: runs `scenario`, writes the first `ticks` base ticks (all if
/// `None`) to `out`.
pub fn record(scenario: &Path, ticks: Option<u64>, out: &Path) -> anyhow::Result<()> {
    let prepared = crate::run::prepare::load(scenario)?;
    let scn = prepared.scenario();
    if scn.controller != ControllerKind::FaultAware {
        anyhow::bail!("{}: `record` needs controller = \"fault-aware\" (the firmware runs the fault-aware controller)", scn.name);
    }
    let mut rec = Recorder::new(InProcess::new(scn)?, ticks.unwrap_or(u64::MAX));
    let result = crate::run::run_with(&prepared, None, &mut rec, |_| {})?;
    if let Some(e) = &result.summary.error {
        anyhow::bail!("{}: the run stopped early: {e}", scn.name);
    }
    let n_struts = u8::try_from(scn.config.n_struts()).context("strut count")?;
    let bytes = rec.bytes(n_struts);
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::write(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
    let mut o = std::io::stdout().lock();
    writeln!(o, "{}: {} ticks, {} bytes in {}", scn.name, rec.count(), bytes.len(), out.display())?;
    Ok(())
}
