//! Strut failure modes and their schedule.
//!
//! - **Fractured** from `t_f` (the paper's eq. 2): nothing of the strut remains: no
//!   spring, damper, actuator, joint friction, and no travel stops; in the two-piece
//!   model its parts leave the dynamics. The platform is free along the mechanism the
//!   strut leaves.
//! - **Fractured, captive** from `t_f`: as fractured, but the broken pieces stay inside
//!   a housing whose travel stops still bite: only the end stops remain, and they bound
//!   the mechanism drift of the platform.
//! - **Stuck** from `t_f`: its length is frozen at `l* = l(t_f)`, a holonomic constraint
//!   (see [`crate::constraint`]); its only force is the constraint force.
//! - **Actuator lost** from `t_f`: spring, damper, end stops and joint friction stay;
//!   the actuator force is zero whatever is commanded.
//! - **Stiffness loss**, **damping loss** from `t_f`: the strut's `k` (or `c`) is
//!   multiplied by `1 - fraction * r(t)`, `r(t) = min(1, (t - t_f) / ramp_s)` (`r = 1`
//!   from the onset without a ramp): `fraction` is the share lost, `0 < fraction <= 1`.
//!
//! A strut fails at most once: it cannot be both fractured and stuck.

use core::fmt;

use crate::consts::MAX_STRUTS;

/// How a strut fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FailureKind {
    /// Nothing of the strut remains (eq. 2): no force, no travel stops.
    Fractured,
    /// Broken inside its housing: only the travel stops remain.
    FracturedCaptive,
    /// Length frozen.
    Stuck,
    /// A passive spring and damper: the actuator force is zero.
    ActuatorLost,
    /// The stiffness reduced by a fraction.
    StiffnessLoss,
    /// The damping reduced by a fraction.
    DampingLoss,
}

impl FailureKind {
    /// Every kind, in the order of the docs.
    pub const ALL: [FailureKind; 6] = [
        FailureKind::Fractured,
        FailureKind::FracturedCaptive,
        FailureKind::Stuck,
        FailureKind::ActuatorLost,
        FailureKind::StiffnessLoss,
        FailureKind::DampingLoss,
    ];

    /// The names [`FailureKind::parse`] accepts, for messages.
    pub const NAMES: &'static str = "fractured, fractured-captive, stuck, actuator-lost, stiffness-loss or damping-loss";

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            FailureKind::Fractured => "fractured",
            FailureKind::FracturedCaptive => "fractured-captive",
            FailureKind::Stuck => "stuck",
            FailureKind::ActuatorLost => "actuator-lost",
            FailureKind::StiffnessLoss => "stiffness-loss",
            FailureKind::DampingLoss => "damping-loss",
        }
    }

    /// Parses a name of [`FailureKind::name`].
    pub fn parse(s: &str) -> Option<Self> {
        FailureKind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// The kind takes a `fraction` (and an optional ramp): the degradations.
    pub fn takes_fraction(self) -> bool {
        matches!(self, FailureKind::StiffnessLoss | FailureKind::DampingLoss)
    }

    /// Either kind of fracture (the strut transmits no force law).
    pub fn is_fracture(self) -> bool {
        matches!(self, FailureKind::Fractured | FailureKind::FracturedCaptive)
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
    /// Broken (eq. 2): nothing of it remains.
    Fractured,
    /// Broken inside its housing: only its travel stops act.
    FracturedCaptive,
    /// Length frozen at `length_m`.
    Stuck {
        /// The frozen length `l*`, m.
        length_m: f64,
    },
    /// Spring, damper and stops stay; no actuator force.
    ActuatorLost,
    /// Stiffness `remaining * k`.
    StiffnessLoss {
        /// The share of `k` that remains now, `1 - fraction * r(t)`.
        remaining: f64,
    },
    /// Damping `remaining * c`.
    DampingLoss {
        /// The share of `c` that remains now, `1 - fraction * r(t)`.
        remaining: f64,
    },
}

impl StrutStatus {
    /// The failure kind, if failed.
    pub fn kind(&self) -> Option<FailureKind> {
        match self {
            StrutStatus::Healthy => None,
            StrutStatus::Fractured => Some(FailureKind::Fractured),
            StrutStatus::FracturedCaptive => Some(FailureKind::FracturedCaptive),
            StrutStatus::Stuck { .. } => Some(FailureKind::Stuck),
            StrutStatus::ActuatorLost => Some(FailureKind::ActuatorLost),
            StrutStatus::StiffnessLoss { .. } => Some(FailureKind::StiffnessLoss),
            StrutStatus::DampingLoss { .. } => Some(FailureKind::DampingLoss),
        }
    }

    /// Either kind of fracture: no spring, damper, actuator or joint friction, and in the
    /// two-piece model no parts.
    pub fn is_fractured(&self) -> bool {
        matches!(self, StrutStatus::Fractured | StrutStatus::FracturedCaptive)
    }

    /// The strut's force law acts (spring, damper, actuator, end stops), perhaps degraded.
    pub fn has_force_law(&self) -> bool {
        matches!(
            self,
            StrutStatus::Healthy | StrutStatus::ActuatorLost | StrutStatus::StiffnessLoss { .. } | StrutStatus::DampingLoss { .. }
        )
    }

    /// The factor on the stiffness `k` (1 unless stiffness is lost).
    pub fn stiffness_scale(&self) -> f64 {
        match self {
            StrutStatus::StiffnessLoss { remaining } => *remaining,
            _ => 1.0,
        }
    }

    /// The factor on the damping `c` (1 unless damping is lost).
    pub fn damping_scale(&self) -> f64 {
        match self {
            StrutStatus::DampingLoss { remaining } => *remaining,
            _ => 1.0,
        }
    }

    /// The actuator acts on the strut.
    pub fn actuator_acts(&self) -> bool {
        !matches!(self, StrutStatus::ActuatorLost)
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
    /// The share lost, `0 < fraction <= 1`: the degradations only (required there).
    pub fraction: Option<f64>,
    /// The linear ramp from the onset, s (`>= 0`; absent: 0, the whole loss at once):
    /// the degradations only.
    pub ramp_s: Option<f64>,
}

impl Failure {
    /// A failure that takes no fraction (fractured, fractured-captive, stuck, actuator-lost).
    pub fn new(strut: u8, kind: FailureKind, at_s: f64) -> Self {
        Self { strut, kind, at_s, fraction: None, ramp_s: None }
    }

    /// A degradation (stiffness-loss, damping-loss): `fraction` lost over `ramp_s`.
    pub fn degraded(strut: u8, kind: FailureKind, at_s: f64, fraction: f64, ramp_s: Option<f64>) -> Self {
        Self { strut, kind, at_s, fraction: Some(fraction), ramp_s }
    }

    /// The share of the degraded parameter lost at time `t_s` (0 before the onset; the
    /// whole `fraction` at the end of the ramp). Zero for the kinds without a fraction.
    pub fn lost_at(&self, t_s: f64) -> f64 {
        let fraction = self.fraction.unwrap_or(0.0);
        let since = t_s - self.at_s;
        match self.ramp_s {
            _ if since < 0.0 => 0.0,
            Some(r) if r > 0.0 && since < r => fraction * (since / r),
            _ => fraction,
        }
    }

    /// The end of the ramp, s, if the failure has a ramp of positive length.
    pub fn ramp_end_s(&self) -> Option<f64> {
        self.ramp_s.filter(|r| *r > 0.0).map(|r| self.at_s + r)
    }

    /// The strut's condition at time `t_s >= at_s`; `length_m` is its length at the
    /// onset (used by a stuck strut).
    pub fn status_at(&self, t_s: f64, length_m: f64) -> StrutStatus {
        match self.kind {
            FailureKind::Fractured => StrutStatus::Fractured,
            FailureKind::FracturedCaptive => StrutStatus::FracturedCaptive,
            FailureKind::Stuck => StrutStatus::Stuck { length_m },
            FailureKind::ActuatorLost => StrutStatus::ActuatorLost,
            FailureKind::StiffnessLoss => StrutStatus::StiffnessLoss { remaining: 1.0 - self.lost_at(t_s) },
            FailureKind::DampingLoss => StrutStatus::DampingLoss { remaining: 1.0 - self.lost_at(t_s) },
        }
    }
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
    /// A degradation without its `fraction`.
    MissingFraction {
        /// Id (1-based) of the strut asked for.
        strut: u8,
        /// The kind (one that takes a fraction).
        kind: FailureKind,
    },
    /// A `fraction` or `ramp_s` given to a kind that takes none.
    NotTaken {
        /// Id (1-based) of the strut asked for.
        strut: u8,
        /// The kind (one without a fraction).
        kind: FailureKind,
        /// `"fraction"` or `"ramp_s"`.
        what: &'static str,
    },
    /// The fraction is not in `(0, 1]`.
    BadFraction {
        /// Id (1-based) of the strut asked for.
        strut: u8,
        /// The fraction given.
        fraction: f64,
    },
    /// The ramp is negative or not finite.
    BadRamp {
        /// Id (1-based) of the strut asked for.
        strut: u8,
        /// The ramp given, s.
        ramp_s: f64,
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
            FailureError::MissingFraction { strut, kind } => {
                write!(f, "failure of strut {strut}: {kind} needs a fraction, the share lost (0 < fraction <= 1)")
            }
            FailureError::NotTaken { strut, kind, what } => write!(
                f,
                "failure of strut {strut}: {kind} takes no {what} (only stiffness-loss and damping-loss take a fraction and a ramp)"
            ),
            FailureError::BadFraction { strut, fraction } => {
                write!(f, "failure of strut {strut}: the fraction {fraction} must be the share lost, 0 < fraction <= 1")
            }
            FailureError::BadRamp { strut, ramp_s } => {
                write!(f, "failure of strut {strut}: the ramp {ramp_s} s must be finite and not negative")
            }
        }
    }
}

impl core::error::Error for FailureError {}

/// The fraction and ramp against the kind: required (fraction) and in range for the
/// degradations, absent for the others.
fn check_degradation(f: &Failure) -> Result<(), FailureError> {
    let (strut, kind) = (f.strut, f.kind);
    if !kind.takes_fraction() {
        return match (f.fraction, f.ramp_s) {
            (Some(_), _) => Err(FailureError::NotTaken { strut, kind, what: "fraction" }),
            (_, Some(_)) => Err(FailureError::NotTaken { strut, kind, what: "ramp_s" }),
            _ => Ok(()),
        };
    }
    let Some(fraction) = f.fraction else { return Err(FailureError::MissingFraction { strut, kind }) };
    if !(fraction > 0.0 && fraction <= 1.0) {
        return Err(FailureError::BadFraction { strut, fraction });
    }
    match f.ramp_s {
        Some(ramp_s) if !(ramp_s.is_finite() && ramp_s >= 0.0) => Err(FailureError::BadRamp { strut, ramp_s }),
        _ => Ok(()),
    }
}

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
        check_degradation(&failure)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for k in FailureKind::ALL {
            assert_eq!(FailureKind::parse(k.name()), Some(k));
            assert!(FailureKind::NAMES.contains(k.name()));
        }
        assert_eq!(FailureKind::parse("broken"), None);
    }

    #[test]
    fn fraction_and_ramp_are_checked_against_the_kind() {
        let mut s = FailureSchedule::new();
        let with = |kind, fraction, ramp_s| Failure { strut: 1, kind, at_s: 1.0, fraction, ramp_s };
        assert_eq!(
            s.add(with(FailureKind::StiffnessLoss, None, None), 6),
            Err(FailureError::MissingFraction { strut: 1, kind: FailureKind::StiffnessLoss })
        );
        for bad in [0.0, -0.1, 1.5, f64::NAN] {
            assert!(matches!(s.add(with(FailureKind::DampingLoss, Some(bad), None), 6), Err(FailureError::BadFraction { .. })), "{bad}");
        }
        assert!(matches!(s.add(with(FailureKind::DampingLoss, Some(0.5), Some(-1.0)), 6), Err(FailureError::BadRamp { .. })));
        assert!(matches!(s.add(with(FailureKind::DampingLoss, Some(0.5), Some(f64::INFINITY)), 6), Err(FailureError::BadRamp { .. })));
        assert_eq!(
            s.add(with(FailureKind::Stuck, Some(0.5), None), 6),
            Err(FailureError::NotTaken { strut: 1, kind: FailureKind::Stuck, what: "fraction" })
        );
        assert_eq!(
            s.add(with(FailureKind::Fractured, None, Some(2.0)), 6),
            Err(FailureError::NotTaken { strut: 1, kind: FailureKind::Fractured, what: "ramp_s" })
        );
        assert!(s.is_empty());
        assert_eq!(s.add(with(FailureKind::StiffnessLoss, Some(1.0), Some(0.0)), 6), Ok(()));
    }

    #[test]
    fn the_loss_ramps_linearly_from_the_onset() {
        let f = Failure::degraded(2, FailureKind::StiffnessLoss, 10.0, 0.5, Some(4.0));
        assert_eq!(f.lost_at(9.0), 0.0);
        assert_eq!(f.lost_at(10.0), 0.0);
        assert_eq!(f.lost_at(12.0), 0.25);
        assert_eq!(f.lost_at(14.0), 0.5);
        assert_eq!(f.lost_at(100.0), 0.5);
        assert_eq!(f.ramp_end_s(), Some(14.0));
        assert_eq!(f.status_at(12.0, 0.0), StrutStatus::StiffnessLoss { remaining: 0.75 });
        let step = Failure::degraded(2, FailureKind::DampingLoss, 10.0, 0.5, None);
        assert_eq!((step.lost_at(10.0), step.ramp_end_s()), (0.5, None));
        assert_eq!(step.status_at(10.0, 0.0).damping_scale(), 0.5);
    }
}
