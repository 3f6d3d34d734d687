//! Failure sets given on the command line (`--fail KIND:STRUT[:FRACTION]`).

use std::fmt;
use std::str::FromStr;

use serde::Serialize;
use vip_model::FailureKind;

/// One failed strut of a linear analysis (the failure is present from the start; a
/// degradation is taken at the end of its ramp, the whole `fraction` lost).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FailureSpec {
    /// Strut id, 1-based.
    pub strut: u8,
    /// Kind.
    #[serde(serialize_with = "kind_name")]
    pub kind: FailureKind,
    /// The share lost, `0 < fraction <= 1`: stiffness-loss and damping-loss only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fraction: Option<f64>,
}

impl FailureSpec {
    /// A failure without a fraction (fractured, fractured-captive, stuck, actuator-lost).
    pub fn new(strut: u8, kind: FailureKind) -> Self {
        Self { strut, kind, fraction: None }
    }

    /// A degradation of `fraction` (stiffness-loss, damping-loss).
    pub fn degraded(strut: u8, kind: FailureKind, fraction: f64) -> Self {
        Self { strut, kind, fraction: Some(fraction) }
    }
}

fn kind_name<S: serde::Serializer>(k: &FailureKind, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(k.name())
}

impl FromStr for FailureSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let mut parts = s.split(':');
        let (Some(kind), Some(strut)) = (parts.next(), parts.next()) else {
            return Err(format!("`{s}`: expected KIND:STRUT[:FRACTION], e.g. fractured:1, stuck:3 or stiffness-loss:2:0.5"));
        };
        let fraction = parts.next();
        if parts.next().is_some() {
            return Err(format!("`{s}`: expected KIND:STRUT[:FRACTION], at most three fields separated by `:`"));
        }
        let kind =
            FailureKind::parse(kind).ok_or_else(|| format!("`{s}`: unknown failure kind `{kind}` (expected {})", FailureKind::NAMES))?;
        let strut = strut.parse::<u8>().map_err(|_| format!("`{s}`: strut `{strut}` is not a strut id (a whole number from 1)"))?;
        let fraction = match (fraction, kind.takes_fraction()) {
            (None, false) => None,
            (Some(_), false) => {
                return Err(format!("`{s}`: {kind} takes no fraction (only stiffness-loss and damping-loss do)"));
            }
            (None, true) => {
                return Err(format!("`{s}`: {kind} needs the share lost, e.g. {kind}:{strut}:0.5 (0 < fraction <= 1)"));
            }
            (Some(f), true) => {
                let x = f.parse::<f64>().map_err(|_| format!("`{s}`: fraction `{f}` is not a number"))?;
                if !(x > 0.0 && x <= 1.0) {
                    return Err(format!("`{s}`: fraction {f} must be the share lost, 0 < fraction <= 1"));
                }
                Some(x)
            }
        };
        Ok(Self { strut, kind, fraction })
    }
}

impl fmt::Display for FailureSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.kind, self.strut)?;
        if let Some(x) = self.fraction {
            write!(f, ":{x}")?;
        }
        Ok(())
    }
}

/// Checks a failure set against a platform of `n_struts`: known ids, one failure per strut.
pub fn check_failures(failures: &[FailureSpec], n_struts: usize) -> Result<(), String> {
    for (i, f) in failures.iter().enumerate() {
        if f.strut == 0 || usize::from(f.strut) > n_struts {
            return Err(format!("--fail {f}: strut {} does not exist; the platform has struts 1 to {n_struts}", f.strut));
        }
        if let Some(prev) = failures.iter().take(i).find(|p| p.strut == f.strut) {
            return Err(format!("--fail {f}: strut {} is already given as {prev}; a strut fails at most once", f.strut));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_kind_and_refuses_what_does_not_fit() {
        assert_eq!("fractured:1".parse(), Ok(FailureSpec::new(1, FailureKind::Fractured)));
        assert_eq!("fractured-captive:2".parse(), Ok(FailureSpec::new(2, FailureKind::FracturedCaptive)));
        assert_eq!("actuator-lost:3".parse(), Ok(FailureSpec::new(3, FailureKind::ActuatorLost)));
        assert_eq!("stiffness-loss:4:0.5".parse(), Ok(FailureSpec::degraded(4, FailureKind::StiffnessLoss, 0.5)));
        assert_eq!("damping-loss:5:1".parse(), Ok(FailureSpec::degraded(5, FailureKind::DampingLoss, 1.0)));
        for (bad, says) in [
            ("stiffness-loss:4", "needs the share lost"),
            ("stuck:4:0.5", "takes no fraction"),
            ("damping-loss:4:0", "0 < fraction <= 1"),
            ("damping-loss:4:1.5", "0 < fraction <= 1"),
            ("damping-loss:4:nan", "0 < fraction <= 1"),
            ("damping-loss:4:half", "is not a number"),
            ("damping-loss:4:0.5:2", "at most three fields"),
            ("cracked:1", "unknown failure kind"),
            ("stuck", "expected KIND:STRUT"),
        ] {
            let e = bad.parse::<FailureSpec>().err().unwrap_or_default();
            assert!(e.contains(says), "{bad}: {e}");
        }
        assert_eq!(FailureSpec::degraded(4, FailureKind::StiffnessLoss, 0.5).to_string(), "stiffness-loss:4:0.5");
    }
}
