//! The largest plant integration step the dynamics of a configuration allow: one
//! limit per fast dynamics, the smallest binds.
//!
//! ```text
//!   flexible modes   h <= 0.5 / w_mode_max        w_mode_max: highest flexible mode of the nominal, bus-free linear model, rad/s
//!   end-stop contact h <= 0.5 / w_stop            w_stop = sqrt(k_stop_max n_struts / m_up), rad/s
//!   gimbal servo     h <= gimbal_time_constant / 5
//!   rotor band       h <= 1 / (10 f_rotor_max)    f_rotor_max = max rotor_speed_rpm / 60, Hz
//!   contacts         h <= 0.5 / w_contact         w_contact = max(w_joint, w_clear), rad/s (only if configured)
//!                    w_joint = sqrt(max_i (k_u,i + k_s,i) / l0_i^2 * n_struts / m_up)   (joint limits)
//!                    w_clear = sqrt(k_c N / m_up)                                       (clearance, N points)
//! ```
//! A joint-limit torque `T` reaches the platform as a transverse force `T / l0` at the joint,
//! which moves `l0 dtheta`: a joint of stiffness `k_j` acts as a transverse spring
//! `k_j / l0^2` there, the strut's two joints in parallel, every strut at once in the worst
//! case, like the end stops. With the derived defaults both contacts are as fast as the end
//! stops.
//!
//! The limits belong to the configuration and strut model (healthy struts, free bus);
//! a run checks its scenario's step against them before it starts (`run::prepare`).

use vip_model::{StrutModel, VipConfig};

use crate::analysis::modes::modes;
use crate::analysis::options::BusMode;

/// Which dynamics bound the plant step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepLimit {
    /// The highest flexible mode of the nominal, bus-free linear model: `0.5 / w_mode_max`.
    FlexibleModes,
    /// The end-stop contact: `0.5 / w_stop`, `w_stop = sqrt(k_stop_max n_struts / m_up)`.
    EndStop,
    /// The gimbal-rate servo: `gimbal_time_constant / 5`.
    GimbalServo,
    /// The rotor band: `1 / (10 f_rotor_max)`, `f_rotor_max = max rotor_speed_rpm / 60`.
    RotorBand,
    /// The joint-limit and clearance contacts: `0.5 / w_contact` (infinite without them).
    Contacts,
}

impl StepLimit {
    /// Its name in messages: `flexible modes`, `end-stop contact`, `gimbal servo`,
    /// `rotor band`.
    pub fn name(self) -> &'static str {
        match self {
            StepLimit::FlexibleModes => "flexible modes",
            StepLimit::EndStop => "end-stop contact",
            StepLimit::GimbalServo => "gimbal servo",
            StepLimit::RotorBand => "rotor band",
            StepLimit::Contacts => "joint-limit and clearance contact",
        }
    }

    /// The limit's formula.
    pub fn formula(self) -> &'static str {
        match self {
            StepLimit::FlexibleModes => "0.5 / w_mode_max, the highest flexible mode of the nominal, bus-free linear model",
            StepLimit::EndStop => "0.5 / w_stop, w_stop = sqrt(end_stop_stiffness_max * n_struts / m_up)",
            StepLimit::GimbalServo => "gimbal_time_constant / 5",
            StepLimit::RotorBand => "1 / (10 * f_rotor_max), f_rotor_max = max rotor_speed_rpm / 60",
            StepLimit::Contacts => {
                "0.5 / w_contact, w_contact = max(sqrt(max((k_u + k_s) / l0^2) * n_struts / m_up), sqrt(clearance_stiffness * clearance_points / m_up))"
            }
        }
    }
}

/// The largest plant steps the dynamics of a configuration allow, one per limit, s
/// (infinite when the dynamics are absent, e.g. no end stops).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimits {
    /// Highest flexible mode of the nominal, bus-free linear model, rad/s.
    pub w_mode_max_rad_s: f64,
    /// End-stop contact frequency `sqrt(k_stop_max n / m_up)`, rad/s.
    pub w_stop_rad_s: f64,
    /// Gimbal servo time constant, s.
    pub gimbal_time_constant_s: f64,
    /// Highest rotor frequency, Hz.
    pub f_rotor_max_hz: f64,
    /// Joint-limit and clearance contact frequency, rad/s (0 without them).
    pub w_contact_rad_s: f64,
}

/// The contact frequency `w_contact` of the module doc, rad/s (0 without contacts).
fn contact_frequency(cfg: &VipConfig) -> f64 {
    let n = cfg.n_struts() as f64;
    let m = cfg.up.body.mass_kg;
    let joint = cfg
        .struts
        .iter()
        .map(|s| {
            let j = &s.params.joint_limits;
            let k = [j.universal_rad, j.spherical_rad].iter().filter(|a| a.is_some()).count() as f64 * j.stiffness_nm_rad;
            let l0 = cfg.natural_length_m(s);
            k / (l0 * l0)
        })
        .fold(0.0, f64::max);
    let clear = cfg.up.clearance.map_or(0.0, |c| c.stiffness_n_m * c.points as f64);
    (joint * n / m).sqrt().max((clear / m).sqrt())
}

impl StepLimits {
    /// The limits of `cfg` with struts of `strut_model` (healthy struts, free bus).
    pub fn of(cfg: &VipConfig, strut_model: StrutModel) -> anyhow::Result<Self> {
        let modal = modes(cfg, strut_model, &[], BusMode::Free)?;
        let f_mode_max = modal.modes.iter().map(|m| m.frequency_hz).fold(0.0, f64::max);
        let k_stop = cfg.struts.iter().map(|s| s.params.end_stop_stiffness_n_m).fold(0.0, f64::max);
        let n = cfg.n_struts() as f64;
        let w_stop = (k_stop * n / cfg.up.body.mass_kg).sqrt();
        let f_rotor = cfg.cmg.cmgs.iter().map(|g| g.rotor_speed_rpm / 60.0).fold(0.0, f64::max);
        Ok(Self {
            w_mode_max_rad_s: f_mode_max * std::f64::consts::TAU,
            w_stop_rad_s: w_stop,
            gimbal_time_constant_s: cfg.cmg.gimbal_time_constant_s,
            f_rotor_max_hz: f_rotor,
            w_contact_rad_s: contact_frequency(cfg),
        })
    }

    /// The step each limit allows, s, in the order of [`StepLimit`].
    pub fn steps(&self) -> [(StepLimit, f64); 5] {
        let inv = |x: f64, k: f64| if x > 0.0 { k / x } else { f64::INFINITY };
        [
            (StepLimit::FlexibleModes, inv(self.w_mode_max_rad_s, 0.5)),
            (StepLimit::EndStop, inv(self.w_stop_rad_s, 0.5)),
            (StepLimit::GimbalServo, self.gimbal_time_constant_s / 5.0),
            (StepLimit::RotorBand, inv(10.0 * self.f_rotor_max_hz, 1.0)),
            (StepLimit::Contacts, inv(self.w_contact_rad_s, 0.5)),
        ]
    }

    /// The dynamics behind `which`, for messages: `w_stop = 1000.000 rad/s`.
    pub fn detail(&self, which: StepLimit) -> String {
        match which {
            StepLimit::FlexibleModes => format!("w_mode_max = {:.3} rad/s", self.w_mode_max_rad_s),
            StepLimit::EndStop => format!("w_stop = {:.3} rad/s", self.w_stop_rad_s),
            StepLimit::GimbalServo => format!("gimbal_time_constant = {} s", self.gimbal_time_constant_s),
            StepLimit::RotorBand => format!("f_rotor_max = {:.3} Hz", self.f_rotor_max_hz),
            StepLimit::Contacts => format!("w_contact = {:.3} rad/s", self.w_contact_rad_s),
        }
    }

    /// The binding limit and its step `h_max`, s.
    pub fn max_step(&self) -> (StepLimit, f64) {
        let steps = self.steps();
        let mut best = steps[0];
        for s in steps {
            if s.1 < best.1 {
                best = s;
            }
        }
        best
    }
}
