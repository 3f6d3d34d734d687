//! The subcommands of `fsw-sim`, callable from tests.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use vip_model::StrutModel;

use crate::analysis::modes::{self, BusMode};
use crate::config::load_config;
use crate::failures::{FailureSpec, check_failures};

/// `fsw-sim modes`: prints the modes as a table or one JSON object.
pub fn modes(config: &Path, fail: &[FailureSpec], bus: BusMode, strut_model: &str, json: bool) -> anyhow::Result<()> {
    let cfg = load_config(config)?;
    let model = StrutModel::parse(strut_model).with_context(|| format!("--strut-model {strut_model}: expected massless or two-piece"))?;
    check_failures(fail, cfg.n_struts()).map_err(anyhow::Error::msg)?;
    let result = modes::modes(&cfg, model, fail, bus)?;
    let mut out = std::io::stdout().lock();
    if json {
        serde_json::to_writer(&mut out, &result)?;
        writeln!(out)?;
        return Ok(());
    }
    let reduced = modes::reduced_model(&cfg, model, fail, bus)?;
    let und = modes::undamped_modes(&reduced)?;
    let radius = cfg.struts.iter().map(|s| s.p_up_m.norm()).sum::<f64>() / cfg.n_struts() as f64;
    let failures = if fail.is_empty() { "none".to_string() } else { fail.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", ") };
    writeln!(
        out,
        "Modes of {}: {} struts, {} strut model, bus {}, failures: {}",
        config.display(),
        cfg.n_struts(),
        model.name(),
        bus.name(),
        failures
    )?;
    writeln!(out, "zero modes (rigid-body and mechanism): {}", result.zero_modes)?;
    writeln!(out, "{:>3}  {:>14}  {:>13}  dominant motion (undamped shape)", "#", "frequency [Hz]", "damping ratio")?;
    for (i, m) in result.modes.iter().enumerate() {
        let shape: Vec<f64> = und.shapes.column(und.zero_modes + i).iter().cloned().collect();
        writeln!(out, "{:>3}  {:>14.4}  {:>13.5}  {}", i + 1, m.frequency_hz, m.damping_ratio, modes::describe_shape(&shape, radius))?;
    }
    Ok(())
}
