//! Strut failure modes and their schedule.
//!
//! - **Fractured** from `t_f`: no spring, damper, actuator or joint friction; in the
//!   two-piece model its parts leave the dynamics. Only its end stops remain (the
//!   pieces stay in their tube): they bound the mechanism drift of the platform.
//! - **Stuck** from `t_f`: its length is frozen at `l* = l(t_f)`, a holonomic constraint
//!   (see [`crate::constraint`]); its only force is the constraint force.
//!
//! A strut fails at most once: it cannot be both fractured and stuck.

use core::fmt;

use crate::consts::MAX_STRUTS;

/// How a strut fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FailureKind {
    /// Transmits no force.
    Fractured,
    /// Length frozen.
    Stuck,
}

impl FailureKind {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            FailureKind::Fractured => "fractured",
            FailureKind::Stuck => "stuck",
        }
    }

    /// Parses `fractured` or `stuck`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "fractured" => Some(FailureKind::Fractured),
            "stuck" => Some(FailureKind::Stuck),
            _ => None,
        }
    }
}

impl fmt::Display for FailureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The present condition of a strut.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum StrutStatus {
    /// Working.
    #[default]
    Healthy,
    /// Broken: no force.
    Fractured,
    /// Length frozen at `length_m`.
    Stuck {
        /// The frozen length `l*`, m.
        length_m: f64,
    },
}

impl StrutStatus {
    /// The failure kind, if failed.
    pub fn kind(&self) -> Option<FailureKind> {
        match self {
            StrutStatus::Healthy => None,
            StrutStatus::Fractured => Some(FailureKind::Fractured),
            StrutStatus::Stuck { .. } => Some(FailureKind::Stuck),
        }
    }
}

/// One scheduled failure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Failure {
    /// Strut id (1-based).
    pub strut: u8,
    /// Kind.
    pub kind: FailureKind,
    /// Onset time, s.
    pub at_s: f64,
}

/// Why a failure cannot be scheduled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FailureError {
    /// No strut has this id.
    UnknownStrut {
        /// The strut id (1-based) asked for.
        strut: u8,
        /// Number of struts of the platform.
        n_struts: u8,
    },
    /// The strut already has a failure scheduled (a strut cannot be both).
    AlreadyScheduled {
        /// Id (1-based) of the strut asked for.
        strut: u8,
        /// The kind already scheduled.
        kind: FailureKind,
    },
    /// The onset time is negative or not finite.
    BadOnset {
        /// Id (1-based) of the strut asked for.
        strut: u8,
        /// The onset time given, s.
        at_s: f64,
    },
}

impl fmt::Display for FailureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FailureError::UnknownStrut { strut, n_struts } => {
                write!(f, "strut {strut} does not exist: the platform has struts 1 to {n_struts}")
            }
            FailureError::AlreadyScheduled { strut, kind } => {
                write!(f, "strut {strut} already fails ({kind}); a strut fails at most once and cannot be both fractured and stuck")
            }
            FailureError::BadOnset { strut, at_s } => {
                write!(f, "failure of strut {strut}: onset time {at_s} s must be finite and not negative")
            }
        }
    }
}

impl core::error::Error for FailureError {}

/// The failures of a run: at most one per strut.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FailureSchedule {
    entries: [Option<Failure>; MAX_STRUTS],
}

impl FailureSchedule {
    /// No failures.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a failure, checking the strut exists and is not already failing.
    pub fn add(&mut self, failure: Failure, n_struts: usize) -> Result<(), FailureError> {
        let n = u8::try_from(n_struts).unwrap_or(u8::MAX);
        let idx = usize::from(failure.strut).wrapping_sub(1);
        if failure.strut == 0 || idx >= n_struts {
            return Err(FailureError::UnknownStrut { strut: failure.strut, n_struts: n });
        }
        if !failure.at_s.is_finite() || failure.at_s < 0.0 {
            return Err(FailureError::BadOnset { strut: failure.strut, at_s: failure.at_s });
        }
        match self.entries.get_mut(idx) {
            Some(Some(existing)) => Err(FailureError::AlreadyScheduled { strut: failure.strut, kind: existing.kind }),
            Some(slot) => {
                *slot = Some(failure);
                Ok(())
            }
            None => Err(FailureError::UnknownStrut { strut: failure.strut, n_struts: n }),
        }
    }

    /// The scheduled failures, by strut.
    pub fn iter(&self) -> impl Iterator<Item = &Failure> {
        self.entries.iter().flatten()
    }

    /// The failure of strut index `i` (0-based), if any.
    pub fn of_index(&self, i: usize) -> Option<&Failure> {
        self.entries.get(i).and_then(|e| e.as_ref())
    }

    /// True if nothing is scheduled.
    pub fn is_empty(&self) -> bool {
        self.entries.iter().all(Option::is_none)
    }
}
