//! `[[cmg_failures]]`: the scenario's CMG failures (`vip_model::cmg_failure`).
//!
//! ```toml
//! [[cmg_failures]]
//! cmg = 2                  # CMG id, 1 to 4; each CMG fails at most once
//! kind = "gimbal-stuck"    # gimbal-stuck, gimbal-rate-bias, rotor-stop
//! at = 30.0                # onset, s, in [0, duration]
//! # value = 0.02           # gimbal-rate-bias: the bias, rad/s (required, nonzero, within
//! #                        #   the rate limit); rotor-stop: the spin-down time constant, s
//! #                        #   (optional, > 0, default 30); gimbal-stuck: none
//! ```

use serde::Deserialize;
use vip_model::cmg_failure::{CmgFailure, CmgFailureKind, DEFAULT_ROTOR_STOP_TIME_CONSTANT_S};
use vip_model::consts::NUM_CMGS;

use super::ScenarioError;
use crate::input::diagnostics::{Seg, key};

/// One `[[cmg_failures]]` entry as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileCmgFailure {
    cmg: i64,
    kind: String,
    at: f64,
    value: Option<f64>,
}

/// The entries, checked: CMG id, kind, onset, the kind's value (a bias within the
/// gimbal rate limit `rate_limit_rad_s`). `invalid(path, reason)` makes the located error.
pub(super) fn cmg_failures(
    entries: &[FileCmgFailure],
    duration_s: f64,
    rate_limit_rad_s: f64,
    invalid: &dyn Fn(&[Seg], String) -> ScenarioError,
) -> Result<Vec<CmgFailure>, ScenarioError> {
    let mut out: Vec<CmgFailure> = Vec::with_capacity(entries.len());
    for (i, e) in entries.iter().enumerate() {
        let at = |k: &str| [key("cmg_failures"), Seg::Index(i), key(k)];
        let cmg = usize::try_from(e.cmg)
            .ok()
            .filter(|c| (1..=NUM_CMGS).contains(c))
            .ok_or_else(|| invalid(&at("cmg"), format!("no such CMG: the ids are 1 to {NUM_CMGS}")))?;
        if out.iter().any(|f| f.cmg == cmg - 1) {
            return Err(invalid(&at("cmg"), "this CMG already has a failure (each fails at most once)".into()));
        }
        if !e.at.is_finite() || !(0.0..=duration_s).contains(&e.at) {
            return Err(invalid(&at("at"), format!("the onset must lie in the run: 0 <= at <= duration = {duration_s} s")));
        }
        if let Some(v) = e.value
            && !v.is_finite()
        {
            return Err(invalid(&at("value"), "must be a finite number (not nan or inf)".into()));
        }
        let kind = match (e.kind.as_str(), e.value) {
            ("gimbal-stuck", None) => CmgFailureKind::GimbalStuck,
            ("gimbal-stuck", Some(_)) => return Err(invalid(&at("value"), "a gimbal-stuck failure takes no value".into())),
            ("gimbal-rate-bias", None) => {
                return Err(invalid(&at("value"), "a gimbal-rate-bias failure needs its bias (rad/s)".into()));
            }
            ("gimbal-rate-bias", Some(b)) if b == 0.0 || b.abs() > rate_limit_rad_s => {
                return Err(invalid(
                    &at("value"),
                    format!("the bias must be nonzero and within the gimbal rate limit of {rate_limit_rad_s} rad/s"),
                ));
            }
            ("gimbal-rate-bias", Some(b)) => CmgFailureKind::GimbalRateBias { bias_rad_s: b },
            ("rotor-stop", Some(t)) if t <= 0.0 => {
                return Err(invalid(&at("value"), "the spin-down time constant must be a positive number of seconds".into()));
            }
            ("rotor-stop", v) => CmgFailureKind::RotorStop { time_constant_s: v.unwrap_or(DEFAULT_ROTOR_STOP_TIME_CONSTANT_S) },
            _ => return Err(invalid(&at("kind"), format!("unknown CMG failure kind (expected {})", CmgFailureKind::NAMES))),
        };
        out.push(CmgFailure { cmg: cmg - 1, kind, at_s: e.at });
    }
    Ok(out)
}
