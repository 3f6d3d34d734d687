//! CMG failures and their schedule: what a failed gimbal servo or rotor does to the
//! cluster of [`crate::cmg`].
//!
//! - **Gimbal stuck** from `t_f`: the gimbal rate is zero whatever is commanded and the
//!   angle stays where it was (`delta' = 0`, `delta'' = 0`). The rotor still spins: its
//!   momentum `h0 s_j(delta_j*)` stays in the cluster, fixed in the up frame.
//! - **Gimbal rate bias** from `t_f`: the servo follows `sat(cmd + b)` instead of
//!   `sat(cmd)` (`b` rad/s; the rate limit still holds), so with no command the gimbal
//!   turns at `b`.
//! - **Rotor stop** from `t_f`: the rotor's drive is lost and it spins down, its spin
//!   momentum decaying exponentially with the time constant `tau_r` (s):
//!
//! ```text
//!   h_j(t)  = h0 exp(-(t - t_f) / tau_r),   h_j'(t) = -h_j(t) / tau_r        N m s, N m
//!   h       = sum_j h_j s_j,   h' = sum_j (h_j delta_j' t_j + h_j' s_j)    (relative to u)
//! ```
//!
//! The spin-down torque is internal (motor and bearing drag between the rotor and its
//! gimbal), so the up platform receives the whole `-h' - omega_p x h`, including the
//! spin-down's own `-h_j' s_j = +(h_j / tau_r) s_j`: the rotor's momentum passes to the
//! platform along its spin axis and the total angular momentum is conserved (the
//! attitude law has to take it up with the remaining gimbals). The default `tau_r`,
//! [`DEFAULT_ROTOR_STOP_TIME_CONSTANT_S`], is a drag-limited coast-down braked by
//! the motor's short-circuited windings; a scenario gives its own. The rotor
//! imbalance scales with the rotor speed squared (`(h_j / h0)^2`); its lines keep
//! their phase rate (the line frequency is not slowed, a simplification that only
//! matters while the amplitude is still large).
//!
//! A failure takes effect at the first plant step that begins at or after `t_f` (the
//! gimbal's stuck or biased servo for the whole step; the rotor's decay is continuous
//! from `t_f`). Each CMG fails at most once.

use core::fmt;

use crate::cmg::{CmgCluster, CmgRate, CmgState};
use crate::consts::NUM_CMGS;

/// Default rotor spin-down time constant `tau_r`, s.
pub const DEFAULT_ROTOR_STOP_TIME_CONSTANT_S: f64 = 30.0;

/// How a CMG fails.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CmgFailureKind {
    /// The gimbal does not move.
    GimbalStuck,
    /// The servo tracks the command plus `bias_rad_s`.
    GimbalRateBias {
        /// `b`, rad/s.
        bias_rad_s: f64,
    },
    /// The rotor spins down with the time constant `time_constant_s`.
    RotorStop {
        /// `tau_r`, s, > 0.
        time_constant_s: f64,
    },
}

impl CmgFailureKind {
    /// The names in files, for messages.
    pub const NAMES: &'static str = "gimbal-stuck, gimbal-rate-bias or rotor-stop";

    /// The name used in files (the flight software's `CmgFinding` names).
    pub fn name(self) -> &'static str {
        match self {
            CmgFailureKind::GimbalStuck => "gimbal-stuck",
            CmgFailureKind::GimbalRateBias { .. } => "gimbal-rate-bias",
            CmgFailureKind::RotorStop { .. } => "rotor-stop",
        }
    }

    /// Its `value` in files: the bias (rad/s), the time constant (s), or none.
    pub fn value(self) -> Option<f64> {
        match self {
            CmgFailureKind::GimbalStuck => None,
            CmgFailureKind::GimbalRateBias { bias_rad_s } => Some(bias_rad_s),
            CmgFailureKind::RotorStop { time_constant_s } => Some(time_constant_s),
        }
    }
}

/// One scheduled CMG failure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CmgFailure {
    /// CMG index (id - 1), below [`NUM_CMGS`].
    pub cmg: usize,
    /// What fails.
    pub kind: CmgFailureKind,
    /// Onset `t_f`, s.
    pub at_s: f64,
}

/// Why a failure could not be scheduled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CmgFailureError {
    /// The CMG index is not below [`NUM_CMGS`].
    NoSuchCmg,
    /// This CMG already has a failure.
    AlreadyFailed,
    /// The onset, bias or time constant is not finite, or the time constant not > 0.
    BadValue,
}

impl fmt::Display for CmgFailureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoSuchCmg => write!(f, "no such CMG (1 to {NUM_CMGS})"),
            Self::AlreadyFailed => write!(f, "the CMG already has a failure (each fails at most once)"),
            Self::BadValue => write!(f, "onset and value must be finite, a rotor-stop time constant > 0"),
        }
    }
}

impl core::error::Error for CmgFailureError {}

/// Each rotor's spin momentum and its rate, N m s and N m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorMomenta {
    /// `h_j`, N m s.
    pub h_nms: [f64; NUM_CMGS],
    /// `h_j'`, N m.
    pub rate_nm: [f64; NUM_CMGS],
}

impl RotorMomenta {
    /// Every rotor at `h0`, steady.
    pub fn nominal(h0: f64) -> Self {
        Self { h_nms: [h0; NUM_CMGS], rate_nm: [0.0; NUM_CMGS] }
    }
}

/// The CMG failures of a run, at most one per CMG.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CmgFailures {
    slots: [Option<CmgFailure>; NUM_CMGS],
}

impl CmgFailures {
    /// No failures.
    pub fn new() -> Self {
        Self::default()
    }

    /// Schedules `f`.
    pub fn schedule(&mut self, f: CmgFailure) -> Result<(), CmgFailureError> {
        let value_ok = match f.kind {
            CmgFailureKind::GimbalStuck => true,
            CmgFailureKind::GimbalRateBias { bias_rad_s } => bias_rad_s.is_finite(),
            CmgFailureKind::RotorStop { time_constant_s } => time_constant_s.is_finite() && time_constant_s > 0.0,
        };
        if !f.at_s.is_finite() || !value_ok {
            return Err(CmgFailureError::BadValue);
        }
        let slot = self.slots.get_mut(f.cmg).ok_or(CmgFailureError::NoSuchCmg)?;
        if slot.is_some() {
            return Err(CmgFailureError::AlreadyFailed);
        }
        *slot = Some(f);
        Ok(())
    }

    /// True if no failure is scheduled.
    pub fn is_empty(&self) -> bool {
        self.slots.iter().all(Option::is_none)
    }

    /// The failure of CMG index `j` if it has begun by `t_s`.
    fn active(&self, j: usize, t_s: f64) -> Option<CmgFailureKind> {
        self.slots.get(j).copied().flatten().filter(|f| t_s >= f.at_s).map(|f| f.kind)
    }

    /// Zeroes the rate of every gimbal stuck by `t_step_s` (the start of the step).
    pub fn hold_stuck(&self, t_step_s: f64, state: &mut CmgState) {
        for (j, r) in state.gimbal_rate_rad_s.iter_mut().enumerate() {
            if self.active(j, t_step_s) == Some(CmgFailureKind::GimbalStuck) {
                *r = 0.0;
            }
        }
    }

    /// The servo of `cluster` with the failures begun by `t_step_s` (the start of the
    /// step): a stuck gimbal neither turns nor accelerates, a biased one tracks
    /// `sat(cmd + b)`.
    pub fn rate(&self, cluster: &CmgCluster, t_step_s: f64, state: &CmgState, rate_cmd: &[f64; NUM_CMGS]) -> CmgRate {
        if self.is_empty() {
            return cluster.rate(state, rate_cmd);
        }
        let mut cmd = *rate_cmd;
        for (j, c) in cmd.iter_mut().enumerate() {
            if let Some(CmgFailureKind::GimbalRateBias { bias_rad_s }) = self.active(j, t_step_s) {
                *c += bias_rad_s;
            }
        }
        let mut out = cluster.rate(state, &cmd);
        for (j, (a, r)) in out.angle_rate.iter_mut().zip(out.rate_rate.iter_mut()).enumerate() {
            if self.active(j, t_step_s) == Some(CmgFailureKind::GimbalStuck) {
                *a = 0.0;
                *r = 0.0;
            }
        }
        out
    }

    /// Each rotor's momentum and its rate at `t_s` (module docs), rotors of `h0` N m s.
    pub fn rotors(&self, h0: f64, t_s: f64) -> RotorMomenta {
        let mut out = RotorMomenta::nominal(h0);
        for (j, (h, r)) in out.h_nms.iter_mut().zip(out.rate_nm.iter_mut()).enumerate() {
            if let Some(f) = self.slots.get(j).copied().flatten()
                && let CmgFailureKind::RotorStop { time_constant_s } = f.kind
                && t_s >= f.at_s
            {
                *h = h0 * libm::exp(-(t_s - f.at_s) / time_constant_s);
                *r = -*h / time_constant_s;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{CmgClusterConfig, CmgConfig};
    use crate::state::BodyState;
    use nalgebra::Vector3;

    /// A pyramid of four CMGs (gimbal axes tilted 54.7 deg from +z), 20 N m s rotors.
    fn cluster() -> CmgCluster {
        let v = Vector3::new;
        let axes = [(v(0.816497, 0.0, 0.577350), v(0.0, 1.0, 0.0)), (v(0.0, 0.816497, 0.577350), v(-1.0, 0.0, 0.0))];
        let axes = [axes[0], axes[1], (-axes[0].0 + v(0.0, 0.0, 1.154700), -axes[0].1), (-axes[1].0 + v(0.0, 0.0, 1.154700), -axes[1].1)];
        let cmgs = core::array::from_fn(|j| {
            let (g, s0) = axes[j];
            CmgConfig::nominal(j as u8 + 1, v(0.15, 0.0, 0.0), g, s0, 6000.0, 0.0)
        });
        let cfg = CmgClusterConfig {
            rotor_momentum_nms: 20.0,
            gimbal_rate_limit_rad_s: 1.5,
            gimbal_time_constant_s: 0.01,
            static_imbalance_kg_m: 2e-6,
            dynamic_imbalance_kg_m2: 1e-7,
            cmgs,
        };
        CmgCluster::new(&cfg, false)
    }

    #[test]
    fn stuck_and_biased_servo() {
        let c = cluster();
        let mut f = CmgFailures::new();
        f.schedule(CmgFailure { cmg: 1, kind: CmgFailureKind::GimbalStuck, at_s: 1.0 }).unwrap();
        f.schedule(CmgFailure { cmg: 2, kind: CmgFailureKind::GimbalRateBias { bias_rad_s: 0.2 }, at_s: 1.0 }).unwrap();
        let s = CmgState { gimbal_angle_rad: [0.1; 4], gimbal_rate_rad_s: [0.0, 0.5, 0.0, 0.0] };
        let cmd = [0.3, 0.3, 1.4, 0.0];
        assert_eq!(f.rate(&c, 0.5, &s, &cmd), c.rate(&s, &cmd), "nothing before the onset");
        let r = f.rate(&c, 1.0, &s, &cmd);
        assert_eq!((r.angle_rate[1], r.rate_rate[1]), (0.0, 0.0));
        // sat(1.4 + 0.2) = 1.5 (the limit still holds).
        assert!((r.rate_rate[2] - 1.5 / c.gimbal_time_constant_s()).abs() < 1e-9);
        assert_eq!(r.rate_rate[0], c.rate(&s, &cmd).rate_rate[0]);
        let mut held = s;
        f.hold_stuck(1.0, &mut held);
        assert_eq!(held.gimbal_rate_rad_s[1], 0.0);
        assert_eq!(f.schedule(CmgFailure { cmg: 1, kind: CmgFailureKind::GimbalStuck, at_s: 2.0 }), Err(CmgFailureError::AlreadyFailed));
        assert_eq!(f.schedule(CmgFailure { cmg: 4, kind: CmgFailureKind::GimbalStuck, at_s: 2.0 }), Err(CmgFailureError::NoSuchCmg));
    }

    /// The reaction torque is minus the rate of the cluster momentum `sum h_j s_j`
    /// (still platform): the spin-down's momentum goes to the platform.
    #[test]
    fn rotor_stop_torque_is_momentum_rate() {
        let c = cluster();
        let mut f = CmgFailures::new();
        f.schedule(CmgFailure { cmg: 0, kind: CmgFailureKind::RotorStop { time_constant_s: 5.0 }, at_s: 0.0 }).unwrap();
        let s = CmgState { gimbal_angle_rad: [0.3, -0.2, 0.5, 0.1], gimbal_rate_rad_s: [0.1, 0.0, -0.2, 0.05] };
        let still = BodyState::at_rest(Vector3::zeros());
        let momentum = |t: f64| {
            let r = f.rotors(c.rotor_momentum_nms(), t);
            let st = s.advanced(&c.rate(&s, &s.gimbal_rate_rad_s), t - 2.0);
            c.spin_axes(&st).iter().zip(r.h_nms.iter()).fold(Vector3::zeros(), |acc, (a, h)| acc + a * *h)
        };
        let r = f.rotors(c.rotor_momentum_nms(), 2.0);
        assert!((r.h_nms[0] - 20.0 * (-0.4f64).exp()).abs() < 1e-12);
        let (_, torque) = c.loads_up_rotors(&c.rotor_phasors(2.0), &s, &[0.0; 4], &still, &r);
        let eps = 1e-5;
        let rate = (momentum(2.0 + eps) - momentum(2.0 - eps)) / (2.0 * eps);
        assert!((torque + rate).norm() < 1e-6, "torque {torque} vs -h' {}", -rate);
    }
}
