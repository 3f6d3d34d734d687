//! Failure sets given on the command line (`--fail KIND:STRUT`).

use std::fmt;
use std::str::FromStr;

use serde::Serialize;
use vip_model::FailureKind;

/// One failed strut of a linear analysis (the failure is present from the start).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct FailureSpec {
    /// Strut id, 1-based.
    pub strut: u8,
    /// Kind.
    #[serde(serialize_with = "kind_name")]
    pub kind: FailureKind,
}

fn kind_name<S: serde::Serializer>(k: &FailureKind, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(k.name())
}

impl FromStr for FailureSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (kind, strut) = s.split_once(':').ok_or_else(|| format!("`{s}`: expected KIND:STRUT, e.g. fractured:1 or stuck:3"))?;
        let kind =
            FailureKind::parse(kind).ok_or_else(|| format!("`{s}`: unknown failure kind `{kind}` (expected `fractured` or `stuck`)"))?;
        let strut = strut.parse::<u8>().map_err(|_| format!("`{s}`: strut `{strut}` is not a strut id (a whole number from 1)"))?;
        Ok(Self { strut, kind })
    }
}

impl fmt::Display for FailureSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.kind, self.strut)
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
