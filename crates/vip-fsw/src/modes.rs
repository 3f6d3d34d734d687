//! The mode manager of the fault-aware controller: which [`Mode`] the controller is in,
//! why, and the one table of transitions between the modes.
//!
//! ```text
//!                 estimate, no failure            failure confirmed
//!   Standby ─────────────────────────> Nominal ────────────────────────> Degraded
//!      ^  \──── estimate, failures ───────────────────────────────────────> ^ |
//!      |          <── estimate lost ──  Nominal, Degraded                    | |
//!      |                                      <── every failure reset ───────┘ |
//!      |                                                                       |
//!   any mode but Safe ── safe condition or command ──> Safe ── exit command ──> Nominal | Degraded
//! ```
//!
//! | from | when | to |
//! |---|---|---|
//! | Standby | an estimate, no confirmed failure | Nominal |
//! | Standby | an estimate, a confirmed failure | Degraded |
//! | Nominal | a failure confirmed | Degraded |
//! | Nominal, Degraded | no estimate (none yet, gyro stale) | Standby |
//! | Degraded | every failure reset by command (the set is empty) | Nominal |
//! | Standby, Nominal, Degraded | a safe condition (below) | Safe |
//! | Standby, Nominal, Degraded | command `mode safe` | Safe |
//! | Safe | command `exit-safe` to Nominal: no failure, no safe condition | Nominal |
//! | Safe | command `exit-safe` to Degraded: a failure, no safe condition | Degraded |
//! | Safe | anything else | Safe |
//!
//! **Safe conditions**, checked every base tick in this order (the first that holds
//! names the cause, [`SafeCause`]):
//!
//! 1. CMG capability lost: fewer than `min_cmgs` CMGs usable (a usable CMG is in the
//!    steering with its rotor spinning; three are the fewest that torque three axes).
//! 2. Estimator stale: the estimate stale (star tracker stale, gyro stale) or lost after
//!    one existed, for more than `estimator_stale_ticks` base ticks in a row.
//! 3. Lost-axis drift: the attitude error about a lost axis (`2 |u . e|`, rad, with
//!    `e = sin(theta/2) axis` the law's error: `2 asin(|u . e|)` to within 0.3 % at
//!    15 deg, and below it) beyond `lost_axis_limit_rad`.
//! 4. FDI inconclusive: a strut suspect (detected, not isolated) for more than
//!    `suspect_limit_ticks` base ticks in a row.
//!
//! Safe is left only by command, and only when no safe condition holds at that tick
//! (refused with [`ModeReject::SafeCauseActive`] otherwise: a lost axis's drift persists
//! until the target is moved to where the attitude is).
//!
//! **What each mode commands** is the fault-aware controller's business
//! ([`fault_aware`](crate::fault_aware)); Safe damps the bus rate with the law that is
//! left (no attitude error term; with fractures, the degraded law's projections and
//! mechanism hold) and keeps the CMG momentum inside `momentum_limit_nms`.

use nalgebra::RealField;

use crate::frame::Mode;

/// Why the controller entered safe mode. The codes are stable (telemetry, events).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum SafeCause {
    /// Commanded (`mode safe`).
    Commanded = 1,
    /// A strut suspect beyond `suspect_limit_ticks`.
    FdiInconclusive = 2,
    /// The estimate stale beyond `estimator_stale_ticks`.
    EstimatorStale = 3,
    /// The error about a lost axis beyond `lost_axis_limit_rad`.
    LostAxisDrift = 4,
    /// Fewer than `min_cmgs` CMGs usable.
    CmgCapability = 5,
}

impl SafeCause {
    /// The wire code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Its name (a static string).
    pub fn name(self) -> &'static str {
        match self {
            SafeCause::Commanded => "commanded",
            SafeCause::FdiInconclusive => "fdi-inconclusive",
            SafeCause::EstimatorStale => "estimator-stale",
            SafeCause::LostAxisDrift => "lost-axis-drift",
            SafeCause::CmgCapability => "cmg-capability",
        }
    }

    /// The cause of a wire code.
    pub fn from_code(code: u8) -> Option<Self> {
        [Self::Commanded, Self::FdiInconclusive, Self::EstimatorStale, Self::LostAxisDrift, Self::CmgCapability]
            .into_iter()
            .find(|c| c.code() == code)
    }
}

/// The bounds of the safe conditions (module docs) and safe mode's momentum limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeParams<T> {
    /// A strut suspect longer than this, base ticks, is a safe condition.
    pub suspect_limit_ticks: u32,
    /// The estimate stale longer than this, base ticks, is a safe condition.
    pub estimator_stale_ticks: u32,
    /// Error about a lost axis beyond this, rad, is a safe condition.
    pub lost_axis_limit_rad: T,
    /// Fewer usable CMGs than this is a safe condition.
    pub min_cmgs: u8,
    /// Safe mode stops adding to the CMG momentum beyond this magnitude, N m s.
    pub momentum_limit_nms: T,
}

impl<T: RealField + Copy> Default for ModeParams<T> {
    /// 2 s suspect (an isolation takes 12 ms; a suspect strut cleared or retried for
    /// two seconds is not converging), 5 s stale (the estimator's own gyro-stale limit
    /// is 40 ms and a star re-anchoring comes within 0.1 s: five seconds without an
    /// estimate is an outage, not a glitch), 1 deg about a lost axis (a fracture after
    /// settling leaves 0.0015 deg, one in a transient 6 to 15 deg), three CMGs, and a
    /// momentum limit of 40 N m s (two of the reference's 20 N m s rotors; its pyramid's
    /// envelope reaches 3.15 rotors along the bus x and y axes and 3.27 along z: the
    /// sum over the CMGs of `sqrt(1 - (g . a)^2)` for gimbal axes `g` and a bus axis `a`).
    fn default() -> Self {
        Self {
            suspect_limit_ticks: 2000,
            estimator_stale_ticks: 5000,
            lost_axis_limit_rad: nalgebra::convert(core::f64::consts::PI / 180.0),
            min_cmgs: 3,
            momentum_limit_nms: nalgebra::convert(40.0),
        }
    }
}

/// Why [`ModeParams`] were refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeParamError {
    /// A bound is zero, negative or not finite (the field's name).
    NotPositive(&'static str),
    /// `min_cmgs` is beyond the cluster's CMG count.
    MinCmgs,
}

impl core::fmt::Display for ModeParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotPositive(name) => write!(f, "{name}: must be finite and greater than zero"),
            Self::MinCmgs => write!(f, "min_cmgs: more than the cluster's {} CMGs", crate::consts::NUM_CMGS),
        }
    }
}

impl core::error::Error for ModeParamError {}

impl<T: RealField + Copy> ModeParams<T> {
    /// Checks every bound.
    pub fn validate(&self) -> Result<(), ModeParamError> {
        let pos = |x: T| x.is_finite() && x > T::zero();
        if self.suspect_limit_ticks == 0 {
            return Err(ModeParamError::NotPositive("suspect_limit_ticks"));
        }
        if self.estimator_stale_ticks == 0 {
            return Err(ModeParamError::NotPositive("estimator_stale_ticks"));
        }
        if !pos(self.lost_axis_limit_rad) {
            return Err(ModeParamError::NotPositive("lost_axis_limit_rad"));
        }
        if !pos(self.momentum_limit_nms) {
            return Err(ModeParamError::NotPositive("momentum_limit_nms"));
        }
        if usize::from(self.min_cmgs) > crate::consts::NUM_CMGS {
            return Err(ModeParamError::MinCmgs);
        }
        Ok(())
    }
}

/// What the mode manager looks at, once per base tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeInputs<T> {
    /// The estimator has a usable estimate.
    pub estimate: bool,
    /// The estimate is stale (star tracker or gyro), or lost after one existed.
    pub estimate_stale: bool,
    /// The failure set is not empty.
    pub failures: bool,
    /// The longest run of base ticks any strut has been suspect.
    pub suspect_ticks: u32,
    /// The largest error about a lost axis, rad (0 without a lost axis).
    pub lost_axis_error_rad: T,
    /// CMGs usable (in the steering, rotor spinning).
    pub usable_cmgs: u8,
}

/// A mode change asked for by command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeRequest {
    /// Enter safe mode.
    ToSafe,
    /// Leave safe mode for `Nominal` or `Degraded`.
    ExitSafe(Mode),
}

/// Why a mode request was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeReject {
    /// `exit-safe` outside safe mode, or `mode safe` in it.
    NotApplicable,
    /// `exit-safe` to Nominal with a failure confirmed, or to Degraded without one, or
    /// to another mode.
    WrongMode,
    /// A safe condition still holds.
    SafeCauseActive,
}

/// A transition taken: from, to, and the safe cause when `to` is Safe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// The mode before.
    pub from: Mode,
    /// The mode after.
    pub to: Mode,
    /// Why, when `to` is [`Mode::Safe`].
    pub cause: Option<SafeCause>,
    /// The size of what tripped a safe condition (ticks, rad, CMGs), as a float.
    pub measure: f64,
}

/// The mode manager. See the [module docs](self).
#[derive(Debug, Clone, Copy)]
pub struct ModeManager<T> {
    params: ModeParams<T>,
    mode: Mode,
    cause: Option<SafeCause>,
    /// Base ticks the estimate has been stale in a row.
    stale_ticks: u32,
    had_estimate: bool,
    transitions: u32,
}

impl<T: RealField + Copy> ModeManager<T> {
    /// A manager in [`Mode::Standby`].
    pub fn new(params: &ModeParams<T>) -> Self {
        Self { params: *params, mode: Mode::Standby, cause: None, stale_ticks: 0, had_estimate: false, transitions: 0 }
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Why the controller is in safe mode (`None` outside it).
    pub fn safe_cause(&self) -> Option<SafeCause> {
        self.cause
    }

    /// Transitions taken so far.
    pub fn transitions(&self) -> u32 {
        self.transitions
    }

    /// The bounds in use.
    pub fn params(&self) -> &ModeParams<T> {
        &self.params
    }

    /// New bounds (a parameter table), from the next tick.
    pub fn set_params(&mut self, params: &ModeParams<T>) {
        self.params = *params;
    }

    /// The first safe condition that holds, with what tripped it (module docs, order).
    fn safe_condition(&self, i: &ModeInputs<T>) -> Option<(SafeCause, f64)> {
        let to_f64 = |x: T| nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN);
        if i.usable_cmgs < self.params.min_cmgs {
            Some((SafeCause::CmgCapability, f64::from(i.usable_cmgs)))
        } else if self.stale_ticks > self.params.estimator_stale_ticks {
            Some((SafeCause::EstimatorStale, f64::from(self.stale_ticks)))
        } else if i.lost_axis_error_rad > self.params.lost_axis_limit_rad || !i.lost_axis_error_rad.is_finite() {
            // (A non-finite error is beyond any bound.)
            Some((SafeCause::LostAxisDrift, to_f64(i.lost_axis_error_rad)))
        } else if i.suspect_ticks > self.params.suspect_limit_ticks {
            Some((SafeCause::FdiInconclusive, f64::from(i.suspect_ticks)))
        } else {
            None
        }
    }

    /// One base tick: the automatic rows of the table (module docs). Returns the
    /// transition taken, if one was.
    pub fn step(&mut self, i: &ModeInputs<T>) -> Option<Transition> {
        self.had_estimate |= i.estimate;
        let stale = i.estimate_stale || (self.had_estimate && !i.estimate);
        self.stale_ticks = if stale { self.stale_ticks.saturating_add(1) } else { 0 };
        if self.mode == Mode::Safe {
            return None;
        }
        let (to, cause, measure) = match self.safe_condition(i) {
            Some((cause, m)) => (Mode::Safe, Some(cause), m),
            None if !i.estimate => (Mode::Standby, None, 0.0),
            None if i.failures => (Mode::Degraded, None, 0.0),
            None => (Mode::Nominal, None, 0.0),
        };
        self.go(to, cause, measure)
    }

    /// A commanded request (the rows that name a command), judged on `i`: the
    /// transition taken, or why it was refused (the mode is then unchanged).
    pub fn request(&mut self, i: &ModeInputs<T>, request: ModeRequest) -> Result<Option<Transition>, ModeReject> {
        match (self.mode, request) {
            (Mode::Safe, ModeRequest::ExitSafe(to)) => {
                if !matches!((to, i.failures), (Mode::Nominal, false) | (Mode::Degraded, true)) {
                    Err(ModeReject::WrongMode)
                } else if self.safe_condition(i).is_some() {
                    Err(ModeReject::SafeCauseActive)
                } else {
                    Ok(self.go(to, None, 0.0))
                }
            }
            (Mode::Safe, ModeRequest::ToSafe) | (_, ModeRequest::ExitSafe(_)) => Err(ModeReject::NotApplicable),
            (_, ModeRequest::ToSafe) => Ok(self.go(Mode::Safe, Some(SafeCause::Commanded), 0.0)),
        }
    }

    fn go(&mut self, to: Mode, cause: Option<SafeCause>, measure: f64) -> Option<Transition> {
        let from = self.mode;
        self.mode = to;
        self.cause = cause;
        if to == from {
            return None;
        }
        self.transitions = self.transitions.saturating_add(1);
        Some(Transition { from, to, cause, measure })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn healthy() -> ModeInputs<f64> {
        ModeInputs { estimate: true, estimate_stale: false, failures: false, suspect_ticks: 0, lost_axis_error_rad: 0.0, usable_cmgs: 4 }
    }

    fn manager() -> ModeManager<f64> {
        ModeManager::new(&ModeParams::default())
    }

    /// A manager brought to `mode` through the table.
    fn in_mode(mode: Mode) -> ModeManager<f64> {
        let mut m = manager();
        let mut i = healthy();
        match mode {
            Mode::Standby => {}
            Mode::Nominal => {
                m.step(&i);
            }
            Mode::Degraded => {
                i.failures = true;
                m.step(&i);
            }
            Mode::Safe => {
                m.request(&i, ModeRequest::ToSafe).unwrap();
            }
            Mode::Baseline => unreachable!(),
        }
        assert_eq!(m.mode(), mode);
        m
    }

    fn to(m: &mut ModeManager<f64>, i: &ModeInputs<f64>) -> (Mode, Option<SafeCause>) {
        let t = m.step(i).expect("a transition");
        assert_eq!(t.to, m.mode());
        (t.to, t.cause)
    }

    #[test]
    fn standby_to_nominal_or_degraded_and_back() {
        let mut m = in_mode(Mode::Standby);
        assert_eq!(m.step(&ModeInputs { estimate: false, ..healthy() }), None);
        assert_eq!(to(&mut m, &healthy()), (Mode::Nominal, None));
        assert_eq!(to(&mut m, &ModeInputs { estimate: false, ..healthy() }), (Mode::Standby, None));
        assert_eq!(to(&mut m, &ModeInputs { failures: true, ..healthy() }), (Mode::Degraded, None));
        assert_eq!(to(&mut m, &ModeInputs { estimate: false, failures: true, ..healthy() }), (Mode::Standby, None));
    }

    #[test]
    fn nominal_to_degraded_and_back_by_reset() {
        let mut m = in_mode(Mode::Nominal);
        assert_eq!(m.step(&healthy()), None);
        assert_eq!(to(&mut m, &ModeInputs { failures: true, ..healthy() }), (Mode::Degraded, None));
        // The failure set emptied (an FDI reset): back to Nominal.
        assert_eq!(to(&mut m, &healthy()), (Mode::Nominal, None));
    }

    #[test]
    fn every_safe_condition_enters_safe_from_every_mode() {
        let p = ModeParams::<f64>::default();
        for from in [Mode::Standby, Mode::Nominal, Mode::Degraded] {
            let failures = from == Mode::Degraded;
            let estimate = from != Mode::Standby;
            let base = ModeInputs { estimate, failures, ..healthy() };
            // CMG capability.
            let mut m = in_mode(from);
            let t = m.step(&ModeInputs { usable_cmgs: 2, ..base }).unwrap();
            assert_eq!((t.from, t.to, t.cause, t.measure), (from, Mode::Safe, Some(SafeCause::CmgCapability), 2.0));
            // Three CMGs are enough.
            let mut m = in_mode(from);
            assert_eq!(m.step(&ModeInputs { usable_cmgs: 3, ..base }), None);
            // FDI inconclusive: at the bound nothing, one tick beyond it Safe.
            let mut m = in_mode(from);
            assert_eq!(m.step(&ModeInputs { suspect_ticks: p.suspect_limit_ticks, ..base }), None);
            assert_eq!(
                to(&mut m, &ModeInputs { suspect_ticks: p.suspect_limit_ticks + 1, ..base }),
                (Mode::Safe, Some(SafeCause::FdiInconclusive))
            );
            // Lost-axis drift, and a non-finite error.
            for e in [p.lost_axis_limit_rad * 1.01, f64::NAN] {
                let mut m = in_mode(from);
                assert_eq!(m.step(&ModeInputs { lost_axis_error_rad: p.lost_axis_limit_rad, ..base }), None);
                assert_eq!(to(&mut m, &ModeInputs { lost_axis_error_rad: e, ..base }), (Mode::Safe, Some(SafeCause::LostAxisDrift)));
            }
            // Estimator stale: more than the bound of ticks in a row.
            let mut m = in_mode(from);
            let stale = ModeInputs { estimate_stale: true, ..base };
            for _ in 0..p.estimator_stale_ticks {
                m.step(&stale);
                assert_ne!(m.mode(), Mode::Safe);
            }
            assert_eq!(to(&mut m, &stale), (Mode::Safe, Some(SafeCause::EstimatorStale)));
            // Command.
            let mut m = in_mode(from);
            let t = m.request(&base, ModeRequest::ToSafe).unwrap().unwrap();
            assert_eq!((t.from, t.to, t.cause), (from, Mode::Safe, Some(SafeCause::Commanded)));
        }
    }

    #[test]
    fn an_estimate_lost_after_one_existed_counts_as_stale_and_an_interrupted_run_restarts() {
        let p = ModeParams::<f64>::default();
        let mut m = in_mode(Mode::Nominal);
        let lost = ModeInputs { estimate: false, ..healthy() };
        for _ in 0..p.estimator_stale_ticks - 1 {
            m.step(&lost);
        }
        assert_eq!(m.mode(), Mode::Standby);
        // One tick with the estimate back restarts the count.
        m.step(&healthy());
        for _ in 0..p.estimator_stale_ticks {
            m.step(&lost);
        }
        assert_eq!(m.mode(), Mode::Standby);
        assert_eq!(to(&mut m, &lost), (Mode::Safe, Some(SafeCause::EstimatorStale)));
        // Never had an estimate: waiting for the first is not stale.
        let mut m = manager();
        for _ in 0..2 * p.estimator_stale_ticks {
            m.step(&lost);
        }
        assert_eq!(m.mode(), Mode::Standby);
    }

    #[test]
    fn safe_is_left_only_by_command_and_only_when_consistent() {
        let p = ModeParams::<f64>::default();
        let mut m = in_mode(Mode::Nominal);
        let drift = ModeInputs { lost_axis_error_rad: 2.0 * p.lost_axis_limit_rad, failures: true, ..healthy() };
        assert_eq!(to(&mut m, &drift), (Mode::Safe, Some(SafeCause::LostAxisDrift)));
        // Whatever the inputs, no command: Safe stays, and its cause.
        for i in [healthy(), ModeInputs { failures: true, ..healthy() }, ModeInputs { estimate: false, ..healthy() }] {
            assert_eq!(m.step(&i), None);
            assert_eq!((m.mode(), m.safe_cause()), (Mode::Safe, Some(SafeCause::LostAxisDrift)));
        }
        // Refused: the cause still holds; the wrong mode for the failure set; not an exit mode.
        assert_eq!(m.request(&drift, ModeRequest::ExitSafe(Mode::Degraded)), Err(ModeReject::SafeCauseActive));
        let failed = ModeInputs { failures: true, ..healthy() };
        assert_eq!(m.request(&failed, ModeRequest::ExitSafe(Mode::Nominal)), Err(ModeReject::WrongMode));
        assert_eq!(m.request(&healthy(), ModeRequest::ExitSafe(Mode::Degraded)), Err(ModeReject::WrongMode));
        assert_eq!(m.request(&healthy(), ModeRequest::ExitSafe(Mode::Standby)), Err(ModeReject::WrongMode));
        assert_eq!(m.request(&healthy(), ModeRequest::ToSafe), Err(ModeReject::NotApplicable));
        assert_eq!(m.mode(), Mode::Safe);
        // Accepted: to Degraded with the failure, the drift gone (the target moved).
        let t = m.request(&failed, ModeRequest::ExitSafe(Mode::Degraded)).unwrap().unwrap();
        assert_eq!((t.from, t.to, t.cause, m.safe_cause()), (Mode::Safe, Mode::Degraded, None, None));
        // And to Nominal without failures.
        let mut m = in_mode(Mode::Safe);
        let t = m.request(&healthy(), ModeRequest::ExitSafe(Mode::Nominal)).unwrap().unwrap();
        assert_eq!((t.from, t.to), (Mode::Safe, Mode::Nominal));
        // Exit outside Safe is refused, and the mode kept.
        assert_eq!(m.request(&healthy(), ModeRequest::ExitSafe(Mode::Nominal)), Err(ModeReject::NotApplicable));
        assert_eq!(m.mode(), Mode::Nominal);
        assert_eq!(m.transitions(), 2);
    }

    #[test]
    fn params_are_validated_and_causes_round_trip() {
        assert_eq!(ModeParams::<f32>::default().validate(), Ok(()));
        let bad = ModeParams::<f64> { lost_axis_limit_rad: f64::NAN, ..ModeParams::default() };
        assert_eq!(bad.validate(), Err(ModeParamError::NotPositive("lost_axis_limit_rad")));
        let bad = ModeParams::<f64> { suspect_limit_ticks: 0, ..ModeParams::default() };
        assert_eq!(bad.validate(), Err(ModeParamError::NotPositive("suspect_limit_ticks")));
        let bad = ModeParams::<f64> { min_cmgs: 5, ..ModeParams::default() };
        assert_eq!(bad.validate(), Err(ModeParamError::MinCmgs));
        for c in 1..=5 {
            assert_eq!(SafeCause::from_code(c).map(SafeCause::code), Some(c));
        }
        assert_eq!(SafeCause::from_code(0), None);
    }
}
