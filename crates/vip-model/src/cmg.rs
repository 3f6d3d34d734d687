//! The cluster of four single-gimbal control moment gyros on the up platform.
//!
//! Everything is in the up frame `u` (the CMGs are part of the rigid up platform system).
//! CMG `j` has a unit gimbal axis `g_j`, a unit spin axis at zero gimbal angle `s0_j`
//! (normal to `g_j`), a position `p_j` from the up platform system's centre of mass (m),
//! a rotor momentum `h0` (N m s, the same for all rotors), a rotor speed `Omega_j`
//! (rad/s, from the configured rpm: `Omega = 2 pi rpm / 60`) and a rotor phase `phi_j`
//! (rad). Gimbal angles `delta_j` (rad), gimbal rates `delta_j'` (rad/s).
//!
//! ```text
//!   spin axis      s_j(delta) = cos(delta) s0_j + sin(delta) (g_j x s0_j)    (s0_j turned about g_j)
//!   torque axis    t_j        = g_j x s_j = d s_j / d delta_j
//!   momentum       h  = h0 sum_j s_j                                          N m s, u
//!   Jacobian       A  = [t_1 t_2 t_3 t_4] (3x4),  h' = h0 A delta'           (h' relative to u)
//!   reaction       T_cmg = -h' - omega_p x h                                  N m, on the up platform, u
//!   servo          delta'' = (sat(delta'_cmd) - delta') / tau,  sat(x) = max(-L, min(L, x))
//! ```
//! `omega_p` is the up platform's angular velocity in its own frame (rad/s), `L` the
//! gimbal rate limit (rad/s), `tau` the servo time constant (s).
//!
//! **Rotor momentum only.** `h` and `h'` contain the rotors' spin momentum and nothing
//! else: the gimbal acceleration term `I_g delta'' g_j` of the gimbal-and-rotor
//! assemblies, and the change of their transverse inertia with the gimbal angle, are
//! not modelled (the assemblies' mass and inertia are lumped, constant, into the up
//! platform system's `m_p`, `I_p`).
//!
//! **Rate limit.** The command is saturated before the lag, so with `|delta'(0)| <= L`
//! the exact solution never leaves `[-L, L]`. Nor does RK4 with a piecewise-constant
//! command, within bounds on the step `h`: on `e' = -e / tau` (`e = delta' - sat(cmd)`)
//! one step multiplies `e` by `R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`, `z = -h/tau`,
//! and `0 < R(z) <= 1` for `0 <= h <= 2.785 tau` (an even-degree Taylor polynomial of
//! `exp` has no real root), so each new rate is a convex combination of the old rate
//! and the saturated command. The intermediate stage states carry the factors
//! `1 + z/2`, `1 + z/2 + z^2/4`, `1 + z + z^2/2 + z^3/4`, all in `[0, 1]` for
//! `h <= 1.295 tau`; beyond that a stage (never a step result, up to 2.785 tau) can
//! overshoot. With `tau = 10 ms` and the plant's 0.5 ms step, `h = 0.05 tau`.
//!
//! **Rotor imbalance** (switchable). Rotor `j` carries a static imbalance `U_s` (kg m) and
//! a dynamic imbalance `U_d` (kg m^2). Both load the up platform along a direction that
//! rotates at `Omega_j` in the plane normal to `s_j`, spanned by `g_j` and `g_j x s_j`:
//!
//! ```text
//!   r_j(t) = cos(Omega_j t + phi_j) g_j + sin(Omega_j t + phi_j) (g_j x s_j)
//!   F_j    = U_s Omega_j^2 r_j(t)                                     N, at p_j
//!   T_j    = U_d Omega_j^2 r_j(t) + p_j x F_j                         N m, about the centre of mass
//! ```
//! summed over the four rotors (force at the centre of mass plus torque, up frame). The
//! sense of rotation follows `docs/model.md` (basis `g_j`, `g_j x s_j`); the rotor phase
//! is measured in the gimbal frame, so a gimbal motion does not shift it.

use nalgebra::{Matrix3x4, Vector3};

use crate::config::CmgClusterConfig;
use crate::consts::NUM_CMGS;
use crate::integrator::OdeState;

/// Gimbal angles and rates of the four CMGs (the servo's states).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CmgState {
    /// Gimbal angle `delta_j`, rad, by CMG index (id - 1).
    pub gimbal_angle_rad: [f64; NUM_CMGS],
    /// Gimbal rate `delta_j'`, rad/s, by CMG index.
    pub gimbal_rate_rad_s: [f64; NUM_CMGS],
}

/// Time derivative of a [`CmgState`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CmgRate {
    /// `delta_j'`, rad/s.
    pub angle_rate: [f64; NUM_CMGS],
    /// `delta_j''`, rad/s^2.
    pub rate_rate: [f64; NUM_CMGS],
}

impl CmgRate {
    /// Weighted sum `self + w b`.
    pub fn plus_scaled(&self, b: &Self, w: f64) -> Self {
        let mut out = *self;
        for (o, x) in out.angle_rate.iter_mut().zip(b.angle_rate.iter()) {
            *o += w * x;
        }
        for (o, x) in out.rate_rate.iter_mut().zip(b.rate_rate.iter()) {
            *o += w * x;
        }
        out
    }
}

impl CmgState {
    /// This state advanced by `h` times the derivative `r`.
    pub fn advanced(&self, r: &CmgRate, h: f64) -> Self {
        let mut out = *self;
        for (o, x) in out.gimbal_angle_rad.iter_mut().zip(r.angle_rate.iter()) {
            *o += h * x;
        }
        for (o, x) in out.gimbal_rate_rad_s.iter_mut().zip(r.rate_rate.iter()) {
            *o += h * x;
        }
        out
    }

    /// True if every component is finite.
    pub fn is_finite(&self) -> bool {
        self.gimbal_angle_rad.iter().chain(self.gimbal_rate_rad_s.iter()).all(|x| x.is_finite())
    }
}

impl OdeState for CmgState {
    type Rate = CmgRate;
    fn advanced(&self, r: &CmgRate, h: f64) -> Self {
        CmgState::advanced(self, r, h)
    }
    fn rate_plus_scaled(a: &CmgRate, b: &CmgRate, w: f64) -> CmgRate {
        a.plus_scaled(b, w)
    }
}

/// Normalises `v`, or returns it unchanged if it is (nearly) zero.
fn unit_or_self(v: &Vector3<f64>) -> Vector3<f64> {
    v.try_normalize(1e-12).unwrap_or(*v)
}

/// The CMG cluster: geometry, rotors, servo and imbalance. Immutable during a run.
#[derive(Debug, Clone, PartialEq)]
pub struct CmgCluster {
    rotor_momentum_nms: f64,
    rate_limit_rad_s: f64,
    time_constant_s: f64,
    static_imbalance_kg_m: f64,
    dynamic_imbalance_kg_m2: f64,
    imbalance: bool,
    gimbal_axis: [Vector3<f64>; NUM_CMGS],
    spin_axis_at_zero: [Vector3<f64>; NUM_CMGS],
    /// `g_j x s0_j`.
    cross_axis_at_zero: [Vector3<f64>; NUM_CMGS],
    position_up_m: [Vector3<f64>; NUM_CMGS],
    rotor_speed_rad_s: [f64; NUM_CMGS],
    rotor_phase_rad: [f64; NUM_CMGS],
}

impl CmgCluster {
    /// The cluster of a validated configuration (CMGs by index = id - 1 after
    /// `VipConfig::sort_by_id`), with the rotor imbalance on or off.
    ///
    /// The gimbal axes are normalised; each spin axis at zero is made exactly normal to
    /// its gimbal axis (its component along `g_j` removed, at most the validated 1e-4)
    /// and normalised, so `g_j`, `s_j`, `g_j x s_j` is orthonormal at every angle.
    pub fn new(cfg: &CmgClusterConfig, imbalance: bool) -> Self {
        let mut gimbal_axis = [Vector3::zeros(); NUM_CMGS];
        let mut spin_axis_at_zero = [Vector3::zeros(); NUM_CMGS];
        let mut cross_axis_at_zero = [Vector3::zeros(); NUM_CMGS];
        let mut position_up_m = [Vector3::zeros(); NUM_CMGS];
        let mut rotor_speed_rad_s = [0.0; NUM_CMGS];
        let mut rotor_phase_rad = [0.0; NUM_CMGS];
        for (j, c) in cfg.cmgs.iter().enumerate() {
            let g = unit_or_self(&c.gimbal_axis);
            let s0 = unit_or_self(&(c.spin_axis_at_zero - g * g.dot(&c.spin_axis_at_zero)));
            if let (Some(ga), Some(sa), Some(ca), Some(pa), Some(wa), Some(fa)) = (
                gimbal_axis.get_mut(j),
                spin_axis_at_zero.get_mut(j),
                cross_axis_at_zero.get_mut(j),
                position_up_m.get_mut(j),
                rotor_speed_rad_s.get_mut(j),
                rotor_phase_rad.get_mut(j),
            ) {
                *ga = g;
                *sa = s0;
                *ca = g.cross(&s0);
                *pa = c.position_up_m;
                *wa = c.rotor_speed_rpm * core::f64::consts::TAU / 60.0;
                *fa = c.rotor_phase_rad;
            }
        }
        Self {
            rotor_momentum_nms: cfg.rotor_momentum_nms,
            rate_limit_rad_s: cfg.gimbal_rate_limit_rad_s,
            time_constant_s: cfg.gimbal_time_constant_s,
            static_imbalance_kg_m: cfg.static_imbalance_kg_m,
            dynamic_imbalance_kg_m2: cfg.dynamic_imbalance_kg_m2,
            imbalance,
            gimbal_axis,
            spin_axis_at_zero,
            cross_axis_at_zero,
            position_up_m,
            rotor_speed_rad_s,
            rotor_phase_rad,
        }
    }

    /// Rotor momentum `h0` of each rotor, N m s.
    pub fn rotor_momentum_nms(&self) -> f64 {
        self.rotor_momentum_nms
    }

    /// Gimbal rate limit `L`, rad/s.
    pub fn gimbal_rate_limit_rad_s(&self) -> f64 {
        self.rate_limit_rad_s
    }

    /// Servo time constant `tau`, s.
    pub fn gimbal_time_constant_s(&self) -> f64 {
        self.time_constant_s
    }

    /// Whether the rotor imbalance loads are on.
    pub fn imbalance_enabled(&self) -> bool {
        self.imbalance
    }

    /// Static imbalance `U_s`, kg m.
    pub fn static_imbalance_kg_m(&self) -> f64 {
        self.static_imbalance_kg_m
    }

    /// Dynamic imbalance `U_d`, kg m^2.
    pub fn dynamic_imbalance_kg_m2(&self) -> f64 {
        self.dynamic_imbalance_kg_m2
    }

    /// Unit gimbal axes `g_j`, up frame.
    pub fn gimbal_axes(&self) -> &[Vector3<f64>; NUM_CMGS] {
        &self.gimbal_axis
    }

    /// Unit spin axes at zero gimbal angle `s0_j` (made normal to `g_j`), up frame.
    pub fn spin_axes_at_zero(&self) -> &[Vector3<f64>; NUM_CMGS] {
        &self.spin_axis_at_zero
    }

    /// CMG positions `p_j` from the up platform system's centre of mass, up frame, m.
    pub fn positions_up_m(&self) -> &[Vector3<f64>; NUM_CMGS] {
        &self.position_up_m
    }

    /// Rotor spin rates `Omega_j`, rad/s.
    pub fn rotor_speeds_rad_s(&self) -> [f64; NUM_CMGS] {
        self.rotor_speed_rad_s
    }

    /// Rotor phases at t = 0 `phi_j`, rad.
    pub fn rotor_phases_rad(&self) -> [f64; NUM_CMGS] {
        self.rotor_phase_rad
    }

    /// Rotor frequencies `Omega_j / (2 pi)` = rpm / 60, Hz: the lines of the imbalance.
    pub fn rotor_frequencies_hz(&self) -> [f64; NUM_CMGS] {
        self.rotor_speed_rad_s.map(|w| w / core::f64::consts::TAU)
    }

    /// Spin axes `s_j(delta_j)`, up frame, unit.
    pub fn spin_axes(&self, state: &CmgState) -> [Vector3<f64>; NUM_CMGS] {
        let mut out = [Vector3::zeros(); NUM_CMGS];
        for (j, o) in out.iter_mut().enumerate() {
            if let (Some(s0), Some(c0), Some(d)) =
                (self.spin_axis_at_zero.get(j), self.cross_axis_at_zero.get(j), state.gimbal_angle_rad.get(j))
            {
                let (sin, cos) = libm::sincos(*d);
                *o = s0 * cos + c0 * sin;
            }
        }
        out
    }

    /// Torque axes `t_j = g_j x s_j(delta_j)`, up frame, unit.
    pub fn torque_axes(&self, state: &CmgState) -> [Vector3<f64>; NUM_CMGS] {
        let mut out = self.spin_axes(state);
        for (o, g) in out.iter_mut().zip(self.gimbal_axis.iter()) {
            *o = g.cross(o);
        }
        out
    }

    /// Cluster angular momentum `h = h0 sum s_j`, up frame, N m s.
    pub fn momentum_up(&self, state: &CmgState) -> Vector3<f64> {
        self.spin_axes(state).iter().fold(Vector3::zeros(), |acc, s| acc + s) * self.rotor_momentum_nms
    }

    /// The Jacobian `A = [t_1 t_2 t_3 t_4]` (3x4, unit columns), so `h' = h0 A delta'`.
    pub fn jacobian(&self, state: &CmgState) -> Matrix3x4<f64> {
        let [a, b, c, d] = self.torque_axes(state);
        Matrix3x4::from_columns(&[a, b, c, d])
    }

    /// Rate of change of the cluster momentum relative to the up frame,
    /// `h' = h0 sum delta_j' t_j`, N m (rotor momentum only; see the module doc).
    pub fn momentum_rate_up(&self, state: &CmgState) -> Vector3<f64> {
        self.torque_axes(state).iter().zip(state.gimbal_rate_rad_s.iter()).fold(Vector3::zeros(), |acc, (t, r)| acc + t * *r)
            * self.rotor_momentum_nms
    }

    /// The saturated gimbal rate command `sat(cmd) = max(-L, min(L, cmd))`, rad/s. A NaN
    /// command is taken as zero (hold still); an infinite one saturates.
    pub fn saturate(&self, rate_cmd: &[f64; NUM_CMGS]) -> [f64; NUM_CMGS] {
        let l = self.rate_limit_rad_s;
        rate_cmd.map(|x| if x.is_nan() { 0.0 } else { x.max(-l).min(l) })
    }

    /// The servo: `delta' = delta'`, `delta'' = (sat(cmd) - delta') / tau`.
    pub fn rate(&self, state: &CmgState, rate_cmd: &[f64; NUM_CMGS]) -> CmgRate {
        let cmd = self.saturate(rate_cmd);
        let mut rate_rate = [0.0; NUM_CMGS];
        for ((o, c), r) in rate_rate.iter_mut().zip(cmd.iter()).zip(state.gimbal_rate_rad_s.iter()) {
            *o = (c - r) / self.time_constant_s;
        }
        CmgRate { angle_rate: state.gimbal_rate_rad_s, rate_rate }
    }

    /// Reaction torque of the cluster on the up platform, `T = -h' - omega_p x h`, up
    /// frame, N m; `omega_up_rad_s` is the up platform's rate in its own frame. Gimbal
    /// acceleration terms are not included (rotor momentum only).
    pub fn reaction_torque_up(&self, state: &CmgState, omega_up_rad_s: &Vector3<f64>) -> Vector3<f64> {
        -self.momentum_rate_up(state) - omega_up_rad_s.cross(&self.momentum_up(state))
    }

    /// Rotor imbalance loads at time `t_s`: `(force_up_n, torque_up_nm)`, the force at the
    /// up platform system's centre of mass and the torque about it, up frame. Zero when
    /// the imbalance is off.
    pub fn imbalance_up(&self, t_s: f64, state: &CmgState) -> (Vector3<f64>, Vector3<f64>) {
        if !self.imbalance {
            return (Vector3::zeros(), Vector3::zeros());
        }
        self.imbalance_with(&self.rotor_phasors(t_s), &self.torque_axes(state))
    }

    /// `(cos, sin)` of each rotor's phase `Omega_j t + phi_j` at `t_s`.
    pub fn rotor_phasors(&self, t_s: f64) -> [(f64, f64); NUM_CMGS] {
        core::array::from_fn(|j| {
            let (omega, phi) = (self.rotor_speed_rad_s.get(j).copied().unwrap_or(0.0), self.rotor_phase_rad.get(j).copied().unwrap_or(0.0));
            // Reduce the phase to [0, 2 pi) first: after minutes at 600 rad/s the raw
            // argument is 1e5 rad, where sincos takes its slow reduction path.
            let x = omega * t_s + phi;
            let x = x - core::f64::consts::TAU * libm::floor(x / core::f64::consts::TAU);
            let (sin, cos) = libm::sincos(x);
            (cos, sin)
        })
    }

    /// Each rotor's phasor turned on by `dt_s`: `(cos, sin)` of `Omega_j dt`, to advance
    /// [`CmgCluster::rotor_phasors`] without new trigonometry.
    pub fn rotor_turn(&self, dt_s: f64) -> [(f64, f64); NUM_CMGS] {
        core::array::from_fn(|j| {
            let (sin, cos) = libm::sincos(self.rotor_speed_rad_s.get(j).copied().unwrap_or(0.0) * dt_s);
            (cos, sin)
        })
    }

    /// The imbalance loads for given rotor phasors and torque axes.
    pub fn imbalance_with(&self, phasors: &[(f64, f64); NUM_CMGS], torque_axes: &[Vector3<f64>; NUM_CMGS]) -> (Vector3<f64>, Vector3<f64>) {
        let (mut force, mut torque) = (Vector3::zeros(), Vector3::zeros());
        if !self.imbalance {
            return (force, torque);
        }
        for j in 0..NUM_CMGS {
            let (Some(g), Some(w), Some(p), Some(omega), Some((cos, sin))) =
                (self.gimbal_axis.get(j), torque_axes.get(j), self.position_up_m.get(j), self.rotor_speed_rad_s.get(j), phasors.get(j))
            else {
                continue;
            };
            let r = g * *cos + w * *sin;
            let w2 = omega * omega;
            let f = r * (self.static_imbalance_kg_m * w2);
            force += f;
            torque += r * (self.dynamic_imbalance_kg_m2 * w2) + p.cross(&f);
        }
        (force, torque)
    }

    /// Everything the cluster applies to the up platform, `(force_up_n, torque_up_nm)`:
    /// the reaction torque `-h' - omega x h` plus the imbalance for the rotor phasors
    /// given. The same as [`CmgCluster::reaction_torque_up`] plus
    /// [`CmgCluster::imbalance_up`], with the gimbal trigonometry done once.
    pub fn loads_up(
        &self,
        phasors: &[(f64, f64); NUM_CMGS],
        state: &CmgState,
        omega_up_rad_s: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let spin = self.spin_axes(state);
        let mut torque_axes = spin;
        for (o, g) in torque_axes.iter_mut().zip(self.gimbal_axis.iter()) {
            *o = g.cross(o);
        }
        let h = spin.iter().fold(Vector3::zeros(), |acc, s| acc + s) * self.rotor_momentum_nms;
        let h_rate = torque_axes.iter().zip(state.gimbal_rate_rad_s.iter()).fold(Vector3::zeros(), |acc, (t, r)| acc + t * *r)
            * self.rotor_momentum_nms;
        let (force, imbalance) = self.imbalance_with(phasors, &torque_axes);
        (force, -h_rate - omega_up_rad_s.cross(&h) + imbalance)
    }
}
