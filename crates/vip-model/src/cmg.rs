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
//! **Rotor imbalance** (switchable). Rotor `j` spins at `Omega_j` about `+s_j` (its
//! momentum is `+h0 s_j`). In the rotor plane, normal to `s_j`, the gimbal frame
//! carries the basis `e1_j = g_j` (made normal to `s_j` if the axes are misaligned) and
//! `e2_j = s_j x e1_j`; a rotor-fixed direction at phase `theta` is
//! `n(theta) = cos(theta) e1_j + sin(theta) e2_j`, which turns about `+s_j` as `theta` grows.
//! Each disturbance line `l` of the rotor (the fundamental, order 1, and each
//! configured harmonic, order `k_l`) has a static amplitude `U_s,l` (kg m) at phase
//! `theta_s = k_l Omega_j t + phi_l` and a dynamic amplitude `U_d,l` (kg m^2) at
//! `theta_d = k_l Omega_j t + psi_l`; it whirls at `w_l = k_l Omega_j s_j + delta_j' g_j`
//! relative to the up frame, with `alpha_l = k_l Omega_j delta_j' (g_j x s_j) + delta_j'' g_j`.
//!
//! The imbalance is internal: a first moment `S = U_s n(theta_s)` (kg m) and a product
//! of inertia `DI = U_d (s m^T + m s^T)`, `m = s x n(theta_d)` (kg m^2), carried by the
//! rotor, whose momenta relative to the up frame are
//!
//! ```text
//!   P = w_l x S                        (linear, N s)
//!   D = DI w_l                         (angular, about the rotor, N m s)
//! ```
//! and the up platform receives exactly the reaction of their rates (`'` relative to u):
//!
//! ```text
//!   F = -(P' + omega_p x P),  P' = alpha_l x S + w_l x P                  N, at p_j
//!   T = p_j x F - v_j x P - ((w_l + omega_p) x D + DI alpha_l)            N m, about the centre of mass
//! ```
//! with `v_j = A_ue t' + omega_p x p_j` the rotor centre's velocity (u). So the bodies,
//! the rotors' spin momentum `A_eu h` and the imbalance's `A_eu P` (linear) and
//! `b_j x A_eu P + A_eu D` (angular, `b_j` the rotor centre in e) together conserve
//! momentum exactly. For a still platform and gimbal the loads are the familiar
//! `F = U_s Omega^2 n(theta_s)`, `T = U_d Omega^2 n(theta_d) + p_j x F` (a harmonic:
//! `(k Omega)^2`). Dropped: the terms of the imbalance's mass properties with the
//! platform's own rotation and acceleration (`U_s omega_p`, `U_d omega_p`, of relative
//! size `|omega_p| / Omega`), which would make the up platform's mass properties vary.
//!
//! **Installation errors.** The plant's CMG `j` uses the misaligned axes
//! `g_j = R_G g_j,0`, `s0_j = R_G R_S s0_j,0` with the small rotations
//! `R_G = exp([a s0 + b (g x s0)] x)` (the gimbal assembly, `gimbal_misalignment = [a, b]`)
//! and `R_S = exp([c g + d (g x s0)] x)` (the rotor in its gimbal, `spin_misalignment =
//! [c, d]`), all axes nominal. A spin axis no longer normal to its gimbal axis sweeps a
//! cone: `s_j(delta) = cos(delta) s0 + sin(delta) (g x s0) + (1 - cos(delta)) (g . s0) g`.
//! The flight software keeps the nominal axes.

use nalgebra::{Matrix3x4, Vector3};

use crate::cmg_failure::RotorMomenta;
use crate::config::{CmgClusterConfig, CmgConfig, MAX_ROTOR_HARMONICS};
use crate::consts::NUM_CMGS;
use crate::integrator::OdeState;
use crate::state::BodyState;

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

/// `v` turned by the rotation vector `theta` (Rodrigues), rad.
fn rotated(theta: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let angle = theta.norm();
    if angle == 0.0 {
        return *v;
    }
    let u = theta / angle;
    let (sin, cos) = libm::sincos(angle);
    v * cos + u.cross(v) * sin + u * (u.dot(v) * (1.0 - cos))
}

/// Disturbance lines per rotor: the fundamental and up to [`MAX_ROTOR_HARMONICS`].
pub const ROTOR_LINES: usize = 1 + MAX_ROTOR_HARMONICS;

/// One disturbance line of a rotor, as the loads use it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Line {
    /// `k Omega`, rad/s.
    speed: f64,
    /// `U_s`, kg m.
    static_kg_m: f64,
    /// `U_d`, kg m^2.
    dynamic_kg_m2: f64,
    /// `(cos, sin)` of the static phase `phi`.
    static_phase: (f64, f64),
    /// `(cos, sin)` of the dynamic phase `psi`.
    dynamic_phase: (f64, f64),
}

impl Default for Line {
    fn default() -> Self {
        Self { speed: 0.0, static_kg_m: 0.0, dynamic_kg_m2: 0.0, static_phase: (1.0, 0.0), dynamic_phase: (1.0, 0.0) }
    }
}

fn phasor(x: f64) -> (f64, f64) {
    let (sin, cos) = libm::sincos(x);
    (cos, sin)
}

/// `a` turned on by `b` (complex product of `(cos, sin)` pairs).
#[inline]
fn turn(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.1 * b.0 + a.0 * b.1)
}

/// `(cos, sin)` of `k_l Omega_j t` of every disturbance line `l` of every rotor `j`
/// (line 0 the fundamental, then the harmonics; unused lines `(1, 0)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorPhasors(pub [[(f64, f64); ROTOR_LINES]; NUM_CMGS]);

impl RotorPhasors {
    /// These phasors turned on by `by` (from [`CmgCluster::rotor_turn`]).
    #[inline]
    pub fn turned(&self, by: &RotorPhasors) -> RotorPhasors {
        RotorPhasors(core::array::from_fn(|j| {
            core::array::from_fn(|l| {
                let a = self.0.get(j).and_then(|r| r.get(l)).copied().unwrap_or((1.0, 0.0));
                let b = by.0.get(j).and_then(|r| r.get(l)).copied().unwrap_or((1.0, 0.0));
                turn(a, b)
            })
        }))
    }
}

/// The cluster of four single-gimbal CMGs: geometry (as installed), rotors, servo and
/// imbalance. Immutable during a run.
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
    /// `g_j . s0_j` (zero unless the axes are misaligned).
    axial: [f64; NUM_CMGS],
    /// `1 / sqrt(1 - (g_j . s0_j)^2)`, the norm of `g`'s part in the rotor plane, inverted.
    inv_plane: [f64; NUM_CMGS],
    position_up_m: [Vector3<f64>; NUM_CMGS],
    rotor_speed_rad_s: [f64; NUM_CMGS],
    rotor_phase_rad: [f64; NUM_CMGS],
    lines: [[Line; ROTOR_LINES]; NUM_CMGS],
    n_lines: [usize; NUM_CMGS],
}

/// The installed gimbal axis and spin axis at zero of a CMG (see the module doc):
/// `(g, s0, g . s0)`, the last exactly zero without an installation error.
fn installed_axes(c: &CmgConfig) -> (Vector3<f64>, Vector3<f64>, f64) {
    let g = unit_or_self(&c.gimbal_axis);
    let s0 = unit_or_self(&(c.spin_axis_at_zero - g * g.dot(&c.spin_axis_at_zero)));
    let [sc, sd] = c.spin_misalignment_rad;
    let [ga, gb] = c.gimbal_misalignment_rad;
    if sc == 0.0 && sd == 0.0 && ga == 0.0 && gb == 0.0 {
        return (g, s0, 0.0);
    }
    let t0 = g.cross(&s0);
    let theta_g = s0 * ga + t0 * gb;
    let theta_s = g * sc + t0 * sd;
    let s0_true = rotated(&theta_g, &rotated(&theta_s, &s0));
    let g_true = rotated(&theta_g, &g);
    (g_true, s0_true, g_true.dot(&s0_true))
}

/// The disturbance lines of a CMG: the fundamental, then its harmonics.
fn rotor_lines(cfg: &CmgClusterConfig, c: &CmgConfig, omega: f64) -> ([Line; ROTOR_LINES], usize) {
    let mut lines = [Line::default(); ROTOR_LINES];
    let fundamental = Line {
        speed: omega,
        static_kg_m: cfg.static_imbalance_kg_m,
        dynamic_kg_m2: cfg.dynamic_imbalance_kg_m2,
        static_phase: phasor(c.static_phase_rad),
        dynamic_phase: phasor(c.dynamic_phase_rad),
    };
    let harmonics = c.harmonics.as_slice().iter().map(|h| Line {
        speed: h.order * omega,
        static_kg_m: h.static_kg_m,
        dynamic_kg_m2: h.dynamic_kg_m2,
        static_phase: phasor(h.static_phase_rad),
        dynamic_phase: phasor(h.dynamic_phase_rad),
    });
    let mut n = 0;
    for (slot, l) in lines.iter_mut().zip(core::iter::once(fundamental).chain(harmonics)) {
        *slot = l;
        n += 1;
    }
    (lines, n)
}

impl CmgCluster {
    /// The cluster of a validated configuration (CMGs by index = id - 1 after
    /// `VipConfig::sort_by_id`), with the rotor imbalance on or off.
    ///
    /// The gimbal axes are normalised; each spin axis at zero is made exactly normal to
    /// its gimbal axis (its component along `g_j` removed, at most the validated 1e-4)
    /// and normalised, so `g_j`, `s_j`, `g_j x s_j` is orthonormal at every angle. Then
    /// the configured installation errors turn them (module doc).
    pub fn new(cfg: &CmgClusterConfig, imbalance: bool) -> Self {
        let mut out = Self {
            rotor_momentum_nms: cfg.rotor_momentum_nms,
            rate_limit_rad_s: cfg.gimbal_rate_limit_rad_s,
            time_constant_s: cfg.gimbal_time_constant_s,
            static_imbalance_kg_m: cfg.static_imbalance_kg_m,
            dynamic_imbalance_kg_m2: cfg.dynamic_imbalance_kg_m2,
            imbalance,
            gimbal_axis: [Vector3::zeros(); NUM_CMGS],
            spin_axis_at_zero: [Vector3::zeros(); NUM_CMGS],
            cross_axis_at_zero: [Vector3::zeros(); NUM_CMGS],
            axial: [0.0; NUM_CMGS],
            inv_plane: [1.0; NUM_CMGS],
            position_up_m: [Vector3::zeros(); NUM_CMGS],
            rotor_speed_rad_s: [0.0; NUM_CMGS],
            rotor_phase_rad: [0.0; NUM_CMGS],
            lines: [[Line::default(); ROTOR_LINES]; NUM_CMGS],
            n_lines: [0; NUM_CMGS],
        };
        for (j, c) in cfg.cmgs.iter().enumerate().take(NUM_CMGS) {
            let (g, s0, k) = installed_axes(c);
            let omega = c.rotor_speed_rpm * core::f64::consts::TAU / 60.0;
            let (lines, n) = rotor_lines(cfg, c, omega);
            if let (Some(ga), Some(sa), Some(ca), Some(ka), Some(ia), Some(pa), Some(wa), Some(fa), Some(la), Some(na)) = (
                out.gimbal_axis.get_mut(j),
                out.spin_axis_at_zero.get_mut(j),
                out.cross_axis_at_zero.get_mut(j),
                out.axial.get_mut(j),
                out.inv_plane.get_mut(j),
                out.position_up_m.get_mut(j),
                out.rotor_speed_rad_s.get_mut(j),
                out.rotor_phase_rad.get_mut(j),
                out.lines.get_mut(j),
                out.n_lines.get_mut(j),
            ) {
                *ga = g;
                *sa = s0;
                *ca = g.cross(&s0);
                *ka = k;
                *ia = if k == 0.0 { 1.0 } else { 1.0 / libm::sqrt(1.0 - k * k) };
                *pa = c.position_up_m;
                *wa = omega;
                *fa = c.rotor_phase_rad;
                *la = lines;
                *na = n;
            }
        }
        out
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

    /// Static imbalance `U_s` of the fundamental, kg m.
    pub fn static_imbalance_kg_m(&self) -> f64 {
        self.static_imbalance_kg_m
    }

    /// Dynamic imbalance `U_d` of the fundamental, kg m^2.
    pub fn dynamic_imbalance_kg_m2(&self) -> f64 {
        self.dynamic_imbalance_kg_m2
    }

    /// Unit gimbal axes `g_j` as installed (with the installation errors), up frame.
    pub fn gimbal_axes(&self) -> &[Vector3<f64>; NUM_CMGS] {
        &self.gimbal_axis
    }

    /// Unit spin axes at zero gimbal angle `s0_j` as installed, up frame.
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

    /// The configured rotor phases (`rotor_phase`), rad.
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
            if let (Some(s0), Some(c0), Some(d), Some(k), Some(g)) = (
                self.spin_axis_at_zero.get(j),
                self.cross_axis_at_zero.get(j),
                state.gimbal_angle_rad.get(j),
                self.axial.get(j),
                self.gimbal_axis.get(j),
            ) {
                let (sin, cos) = libm::sincos(*d);
                *o = s0 * cos + c0 * sin;
                if *k != 0.0 {
                    *o += g * ((1.0 - cos) * k);
                }
            }
        }
        out
    }

    /// Torque axes `t_j = g_j x s_j(delta_j)` (`= d s_j / d delta_j`), up frame.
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

    /// The Jacobian `A = [t_1 t_2 t_3 t_4]` (3x4), so `h' = h0 A delta'`.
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

    /// Rotor imbalance loads at time `t_s` on a still platform with still gimbal rates
    /// (`delta'' = 0`): `(force_up_n, torque_up_nm)`, the force at the up platform
    /// system's centre of mass and the torque about it, up frame. Zero when the
    /// imbalance is off. [`CmgCluster::loads_up`] gives the loads in general.
    pub fn imbalance_up(&self, t_s: f64, state: &CmgState) -> (Vector3<f64>, Vector3<f64>) {
        let still = BodyState::at_rest(Vector3::zeros());
        self.imbalance_with(&self.rotor_phasors(t_s), &self.spin_axes(state), state, &[0.0; NUM_CMGS], &still)
    }

    /// The phasors of every disturbance line at `t_s`.
    pub fn rotor_phasors(&self, t_s: f64) -> RotorPhasors {
        RotorPhasors(core::array::from_fn(|j| {
            let lines = self.lines.get(j).copied().unwrap_or_default();
            let n = self.n_lines.get(j).copied().unwrap_or(0);
            core::array::from_fn(|l| match lines.get(l) {
                Some(line) if l < n => {
                    // Reduce the phase to [0, 2 pi) first: after minutes at 600 rad/s the
                    // raw argument is 1e5 rad, where sincos takes its slow reduction path.
                    let x = line.speed * t_s;
                    phasor(x - core::f64::consts::TAU * libm::floor(x / core::f64::consts::TAU))
                }
                _ => (1.0, 0.0),
            })
        }))
    }

    /// Each line's phasor turned on by `dt_s`: `(cos, sin)` of `k_l Omega_j dt`, to
    /// advance [`CmgCluster::rotor_phasors`] without new trigonometry
    /// ([`RotorPhasors::turned`]).
    pub fn rotor_turn(&self, dt_s: f64) -> RotorPhasors {
        RotorPhasors(core::array::from_fn(|j| {
            let lines = self.lines.get(j).copied().unwrap_or_default();
            let n = self.n_lines.get(j).copied().unwrap_or(0);
            core::array::from_fn(|l| match lines.get(l) {
                Some(line) if l < n => phasor(line.speed * dt_s),
                _ => (1.0, 0.0),
            })
        }))
    }

    /// The phasors at time `t_s` inside an RK4 step from `t0_s` of length `h_s`:
    /// `stages` are those at `t0`, `t0 + h/2` and `t0 + h` (one set turned on by
    /// [`CmgCluster::rotor_turn`]), so a stage costs no trigonometry; any other time (a
    /// step split at a failure onset) is computed directly.
    pub fn stage_phasors(&self, stages: &[RotorPhasors; 3], t0_s: f64, h_s: f64, t_s: f64) -> RotorPhasors {
        let k = (t_s - t0_s) / h_s;
        let [start, half, end] = stages;
        match k {
            _ if k.abs() < 1e-9 => *start,
            _ if (k - 0.5).abs() < 1e-9 => *half,
            _ if (k - 1.0).abs() < 1e-9 => *end,
            _ => self.rotor_phasors(t_s),
        }
    }

    /// The imbalance loads (module doc) for given phasors, spin axes, gimbal state and
    /// accelerations `delta''` (rad/s^2), and the up platform's state `up`.
    pub fn imbalance_with(
        &self,
        phasors: &RotorPhasors,
        spin: &[Vector3<f64>; NUM_CMGS],
        state: &CmgState,
        gimbal_accel: &[f64; NUM_CMGS],
        up: &BodyState,
    ) -> (Vector3<f64>, Vector3<f64>) {
        self.imbalance_scaled(phasors, spin, state, gimbal_accel, up, &[1.0; NUM_CMGS])
    }

    /// [`CmgCluster::imbalance_with`] with each rotor's loads multiplied by `scale`
    /// (a slowing rotor's `(Omega / Omega0)^2`).
    fn imbalance_scaled(
        &self,
        phasors: &RotorPhasors,
        spin: &[Vector3<f64>; NUM_CMGS],
        state: &CmgState,
        gimbal_accel: &[f64; NUM_CMGS],
        up: &BodyState,
        scale: &[f64; NUM_CMGS],
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (mut force, mut torque) = (Vector3::zeros(), Vector3::zeros());
        if !self.imbalance {
            return (force, torque);
        }
        let omega = up.omega_rad_s;
        let v_up = up.rotation().transpose() * up.velocity_m_s;
        for j in 0..NUM_CMGS {
            let w2 = scale.get(j).copied().unwrap_or(1.0);
            if w2 == 0.0 {
                continue;
            }
            let (Some(g), Some(s), Some(p), Some(k), Some(inv), Some(lines), Some(n), Some(ph), Some(rate), Some(accel)) = (
                self.gimbal_axis.get(j),
                spin.get(j),
                self.position_up_m.get(j),
                self.axial.get(j),
                self.inv_plane.get(j),
                self.lines.get(j),
                self.n_lines.get(j),
                phasors.0.get(j),
                state.gimbal_rate_rad_s.get(j),
                gimbal_accel.get(j),
            ) else {
                continue;
            };
            let e1 = (g - s * *k) * *inv;
            let e2 = s.cross(&e1);
            let t = g.cross(s);
            let v = v_up + omega.cross(p);
            for (line, ph) in lines.iter().zip(ph.iter()).take(*n) {
                let w = s * line.speed + g * *rate;
                let alpha = t * (line.speed * *rate) + g * *accel;
                if line.static_kg_m != 0.0 {
                    let (c, sn) = turn(*ph, line.static_phase);
                    let first = (e1 * c + e2 * sn) * line.static_kg_m;
                    let mom = w.cross(&first);
                    let f = -(alpha.cross(&first) + w.cross(&mom) + omega.cross(&mom)) * w2;
                    force += f;
                    torque += p.cross(&f) - v.cross(&mom) * w2;
                }
                if line.dynamic_kg_m2 != 0.0 {
                    let (c, sn) = turn(*ph, line.dynamic_phase);
                    let m = s.cross(&(e1 * c + e2 * sn));
                    let di = |x: &Vector3<f64>| (s * m.dot(x) + m * s.dot(x)) * line.dynamic_kg_m2;
                    let d = di(&w);
                    torque -= ((w + omega).cross(&d) + di(&alpha)) * w2;
                }
            }
        }
        (force, torque)
    }

    /// Everything the cluster applies to the up platform, `(force_up_n, torque_up_nm)`:
    /// the reaction torque `-h' - omega x h` plus the imbalance for the rotor phasors,
    /// the gimbal state and accelerations `delta''` (rad/s^2, the servo's
    /// [`CmgRate::rate_rate`]) and the up platform's state given. The same as
    /// [`CmgCluster::reaction_torque_up`] plus [`CmgCluster::imbalance_with`], with the
    /// gimbal trigonometry done once.
    pub fn loads_up(
        &self,
        phasors: &RotorPhasors,
        state: &CmgState,
        gimbal_accel: &[f64; NUM_CMGS],
        up: &BodyState,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let spin = self.spin_axes(state);
        let mut torque_axes = spin;
        for (o, g) in torque_axes.iter_mut().zip(self.gimbal_axis.iter()) {
            *o = g.cross(o);
        }
        let h = spin.iter().fold(Vector3::zeros(), |acc, s| acc + s) * self.rotor_momentum_nms;
        let h_rate = torque_axes.iter().zip(state.gimbal_rate_rad_s.iter()).fold(Vector3::zeros(), |acc, (t, r)| acc + t * *r)
            * self.rotor_momentum_nms;
        let (force, imbalance) = self.imbalance_with(phasors, &spin, state, gimbal_accel, up);
        (force, -h_rate - up.omega_rad_s.cross(&h) + imbalance)
    }

    /// [`CmgCluster::loads_up`] with each rotor's own momentum `h_j` and its rate `h_j'`
    /// (a rotor spinning down, [`crate::cmg_failure`]): `h = sum h_j s_j`,
    /// `h' = sum (h_j delta_j' t_j + h_j' s_j)`, the imbalance scaled by `(h_j / h0)^2`.
    pub fn loads_up_rotors(
        &self,
        phasors: &RotorPhasors,
        state: &CmgState,
        gimbal_accel: &[f64; NUM_CMGS],
        up: &BodyState,
        rotors: &RotorMomenta,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let spin = self.spin_axes(state);
        let (mut h, mut h_rate) = (Vector3::zeros(), Vector3::zeros());
        let mut scale = [1.0; NUM_CMGS];
        for j in 0..NUM_CMGS {
            let (Some(s), Some(g), Some(r), Some(hj), Some(hj_rate), Some(w2)) = (
                spin.get(j),
                self.gimbal_axis.get(j),
                state.gimbal_rate_rad_s.get(j),
                rotors.h_nms.get(j),
                rotors.rate_nm.get(j),
                scale.get_mut(j),
            ) else {
                continue;
            };
            h += s * *hj;
            h_rate += g.cross(s) * (*hj * *r) + s * *hj_rate;
            let ratio = if self.rotor_momentum_nms > 0.0 { *hj / self.rotor_momentum_nms } else { 1.0 };
            *w2 = ratio * ratio;
        }
        let (force, imbalance) = self.imbalance_scaled(phasors, &spin, state, gimbal_accel, up, &scale);
        (force, -h_rate - up.omega_rad_s.cross(&h) + imbalance)
    }
}
