//! The strut model: force law, end stops, joint friction, and the inertia of the
//! two-piece strut.
//!
//! **Force law** (axial, tension positive, i.e. pulling the joints together):
//!
//! ```text
//! f = k (l - l0) + c l' - sat(u, u_max) + f_stop
//! f_stop = max(0, k_s (x - x_s) + c_s l')   for x = l - l0 >  x_s   (extension stop)
//!        = min(0, k_s (x + x_s) + c_s l')   for x < -x_s            (compression stop)
//! ```
//! The up platform receives `-f s` at `b`, the bus `+f s` at `a`.
//!
//! **Joint friction.** The universal joint locks the strut's spin to the bus, so the
//! strut turns at `w_s = omega_l + s (s . w_q)` (e). The joints resist the relative
//! rotation: torque `c_s (w_s - w_p)` on the up platform, `c_u (w_s - w_q)` on the
//! bus. The strut (massless for this balance) carries the reaction
//! `tau = -(f_p + f_q)`: its transverse part as a force couple, `(tau x s)/l` on the up
//! platform at `b` and its opposite on the bus at `a`; its spin part `s (s . tau)` by the
//! universal joint, onto the bus. This is dissipative by construction (a test checks
//! it). It differs from the printed `f_q = c_u (omega_l - omega_q)`, which lets the
//! spin component do work.
//!
//! **Two-piece strut.** Lower part (mass `m1`, centre `c1 = a + e1 s`) on the universal
//! joint, upper part (`m2`, `c2 = b - e2 s`) on the spherical joint, each with its own
//! inertia about its centre, `I_k = J_t,k P + J_a,k s s^T` (transverse, axial; a
//! slender rod by default). With `mu_i = e_i / l` and `P = I - s s^T`:
//!
//! ```text
//! c1' = (I - mu1 P) a' + mu1 P b'        c2' = mu2 P a' + (I - mu2 P) b'
//! c1'' = a'' + mu1 P (b'' - a'') + e1 kappa       c2'' = b'' - mu2 P (b'' - a'') - e2 kappa
//! kappa = -(2 (l'/l) s' + |s'|^2 s),   s' = (L' - s l') / l
//! ```
//! By Kane's method the parts add to the joints the inertia forces
//! `F_a = -[(I - mu1 P) m1 c1'' + mu2 P m2 c2'']`, `F_b = -[mu1 P m1 c1'' + (I - mu2 P) m2 c2'']`:
//! affine in the joint accelerations, so they split into an effective endpoint mass
//! matrix (blocks of the form `alpha I + beta P`) and a velocity-product bias.
//!
//! **The parts' own inertia.** Both parts turn with the strut, `w = omega_l + sigma s`
//! (`omega_l = s x s'`, spin `sigma = s . w_q` locked to the bus by the universal
//! joint). With `J_t = J_t,1 + J_t,2`, `J_a = J_a,1 + J_a,2` their angular momentum is
//! `H = J_t omega_l + J_a sigma s` and, by Kane's method with the partial velocities
//! `[s x] (b' - a') / l` (transverse) and `s s^T w_q` (spin),
//!
//! ```text
//! H' = (J_t / l) s x (b'' - a'') + J_a s (s . w_q') + H'_bias
//! H'_bias = -2 J_t (l'/l) omega_l + J_a sigma s' + J_a (s' . w_q) s
//! ```
//! The transverse part of `-H'` reaches the joints as the force couple
//! `f = (s x H') / l` at `b` and `-f` at `a`; the spin part as the torque `-s (s . H')`
//! on the bus. The acceleration terms add `J_t / l^2` to the `beta` of `m_aa` and `m_bb`,
//! subtract it from that of `m_ab`, and add `J_a (A_de s)(A_de s)^T` to the bus rotation
//! block; the rest is bias: `f_bias = -(J_t/l^2) P (b_bias - a_bias) + 2 J_t (l'/l^2) s'
//! + (J_a sigma / l) omega_l` and the bus torque `-J_a (s' . w_q) s`.

use nalgebra::{Matrix3, Vector3};

use crate::config::StrutParams;
use crate::kinematics::{BodyFrame, StrutKinematics};

/// Strut fidelity, selectable per run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StrutModel {
    /// Massless struts.
    #[default]
    Massless,
    /// The paper's two-piece struts with mass.
    TwoPiece,
}

impl StrutModel {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            StrutModel::Massless => "massless",
            StrutModel::TwoPiece => "two-piece",
        }
    }

    /// Parses `massless` or `two-piece`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "massless" => Some(StrutModel::Massless),
            "two-piece" => Some(StrutModel::TwoPiece),
            _ => None,
        }
    }
}

/// A strut as the dynamics uses it: joints, natural length, parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strut {
    /// Id, 1-based.
    pub id: u8,
    /// Down joint, bus frame, m.
    pub q_bus_m: Vector3<f64>,
    /// Up joint, up frame, m.
    pub p_up_m: Vector3<f64>,
    /// Natural length `l0`, m.
    pub natural_length_m: f64,
    /// Parameters.
    pub params: StrutParams,
}

/// Clamps `u` to `[-limit, limit]` (a NaN command gives zero force).
#[inline]
pub fn saturate(u: f64, limit: f64) -> f64 {
    if u.is_nan() { 0.0 } else { u.clamp(-limit, limit) }
}

/// End-stop contact force (tension positive) at extension `x = l - l0` and rate `l'`.
#[inline]
pub fn end_stop_force(p: &StrutParams, extension_m: f64, rate_m_s: f64) -> f64 {
    let lim = p.stroke_limit_m;
    if extension_m > lim {
        (p.end_stop_stiffness_n_m * (extension_m - lim) + p.end_stop_damping_n_s_m * rate_m_s).max(0.0)
    } else if extension_m < -lim {
        (p.end_stop_stiffness_n_m * (extension_m + lim) + p.end_stop_damping_n_s_m * rate_m_s).min(0.0)
    } else {
        0.0
    }
}

/// Potential energy stored in the end stop at extension `x`, J.
pub fn end_stop_energy(p: &StrutParams, extension_m: f64) -> f64 {
    let pen = (extension_m.abs() - p.stroke_limit_m).max(0.0);
    0.5 * p.end_stop_stiffness_n_m * pen * pen
}

/// Axial force of a healthy strut: `(total, end-stop part)`, N, tension positive.
#[inline]
pub fn axial_force(s: &Strut, k: &StrutKinematics, actuator_n: f64) -> (f64, f64) {
    let p = &s.params;
    let x = k.length_m - s.natural_length_m;
    let stop = end_stop_force(p, x, k.length_rate_m_s);
    let f = p.stiffness_n_m * x + p.damping_n_s_m * k.length_rate_m_s - saturate(actuator_n, p.actuator_force_limit_n) + stop;
    (f, stop)
}

/// Loads of the joint friction on the two platforms (all in e).
#[derive(Debug, Clone, Copy)]
pub struct FrictionLoads {
    /// Torque on the up platform, N m.
    pub torque_up: Vector3<f64>,
    /// Torque on the bus (friction plus the spin reaction of the universal joint), N m.
    pub torque_bus: Vector3<f64>,
    /// Transverse force on the up platform at `b`; the bus gets its opposite at `a`, N.
    pub force_up: Vector3<f64>,
}

/// Joint friction loads of a strut (see the module doc).
#[inline]
pub fn joint_friction(p: &StrutParams, k: &StrutKinematics, up: &BodyFrame, bus: &BodyFrame) -> FrictionLoads {
    let s = &k.dir;
    let w_strut = k.omega_strut + s * s.dot(&bus.omega_e);
    let f_p = (w_strut - up.omega_e) * p.spherical_joint_friction_nms;
    let f_q = (w_strut - bus.omega_e) * p.universal_joint_friction_nms;
    let tau = -(f_p + f_q);
    let force_up = tau.cross(s) * k.inv_length_m;
    FrictionLoads { torque_up: f_p, torque_bus: f_q + s * s.dot(&tau), force_up }
}

/// `alpha I + beta P` with `P = I - s s^T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsoProj {
    /// Coefficient of `I`.
    pub alpha: f64,
    /// Coefficient of `P`.
    pub beta: f64,
}

impl IsoProj {
    /// As a matrix, for direction `s`.
    #[inline]
    pub fn matrix(&self, s: &Vector3<f64>) -> Matrix3<f64> {
        Matrix3::identity() * (self.alpha + self.beta) - s * s.transpose() * self.beta
    }
}

/// Inertia terms of a two-piece strut: endpoint mass blocks and bias forces.
#[derive(Debug, Clone, Copy)]
pub struct TwoPieceInertia {
    /// Mass block on `a''` in the force at `a`.
    pub m_aa: IsoProj,
    /// Coupling block (symmetric).
    pub m_ab: IsoProj,
    /// Mass block on `b''` in the force at `b`.
    pub m_bb: IsoProj,
    /// Velocity-product inertia force at `a` (the force for zero body accelerations), N.
    pub bias_a: Vector3<f64>,
    /// Velocity-product inertia force at `b`, N.
    pub bias_b: Vector3<f64>,
    /// Velocity-product spin torque of the parts on the bus (e), N m.
    pub bias_spin_bus: Vector3<f64>,
    /// The parts' summed axial inertia `J_a` (the bus rotation block gets
    /// `J_a (A_de s)(A_de s)^T`), kg m^2.
    pub axial_inertia: f64,
}

/// The centripetal acceleration of a joint fixed in a body (lever arm `arm`, e).
#[inline]
pub fn joint_bias_accel(frame: &BodyFrame, arm: &Vector3<f64>) -> Vector3<f64> {
    frame.omega_e.cross(&frame.omega_e.cross(arm))
}

/// Two-piece inertia terms for strut `p`, given its kinematics, the joints'
/// velocity-product accelerations `a_bias`, `b_bias` (e) and the bus's angular
/// velocity `w_bus` (e).
#[inline]
pub fn two_piece_inertia(
    p: &StrutParams,
    k: &StrutKinematics,
    a_bias: &Vector3<f64>,
    b_bias: &Vector3<f64>,
    w_bus: &Vector3<f64>,
) -> TwoPieceInertia {
    let (m1, m2) = (p.lower_mass_kg, p.upper_mass_kg);
    let (e1, e2) = (p.lower_length_m, p.upper_length_m);
    let inv_l = k.inv_length_m;
    let (mu1, mu2) = (e1 * inv_l, e2 * inv_l);
    let s = &k.dir;
    let proj = |x: &Vector3<f64>| x - s * s.dot(x);
    let s_rate = (k.l_vec_rate - s * k.length_rate_m_s) * inv_l;
    let kappa = -(s_rate * (2.0 * k.length_rate_m_s * inv_l) + s * s_rate.norm_squared());
    let d_bias = proj(&(b_bias - a_bias));
    let c1 = a_bias + d_bias * mu1 + kappa * e1;
    let c2 = b_bias - d_bias * mu2 - kappa * e2;
    let (p1, p2) = (proj(&c1), proj(&c2));
    // The parts' own inertia (module doc).
    let jt = p.lower_inertia_kg_m2[0] + p.upper_inertia_kg_m2[0];
    let ja = p.lower_inertia_kg_m2[1] + p.upper_inertia_kg_m2[1];
    let jl2 = jt * inv_l * inv_l;
    let sigma = s.dot(w_bus);
    let f_rot = -(d_bias * jl2) + s_rate * (2.0 * jl2 * k.length_rate_m_s) + k.omega_strut * (ja * sigma * inv_l);
    let bias_a = -((c1 - p1 * mu1) * m1 + p2 * (mu2 * m2)) - f_rot;
    let bias_b = -(p1 * (mu1 * m1) + (c2 - p2 * mu2) * m2) + f_rot;
    TwoPieceInertia {
        m_aa: IsoProj { alpha: m1, beta: m1 * (mu1 * mu1 - 2.0 * mu1) + m2 * mu2 * mu2 + jl2 },
        m_ab: IsoProj { alpha: 0.0, beta: m1 * mu1 * (1.0 - mu1) + m2 * mu2 * (1.0 - mu2) - jl2 },
        m_bb: IsoProj { alpha: m2, beta: m1 * mu1 * mu1 + m2 * (mu2 * mu2 - 2.0 * mu2) + jl2 },
        bias_a,
        bias_b,
        bias_spin_bus: -(s * (ja * s_rate.dot(w_bus))),
        axial_inertia: ja,
    }
}

/// Angular momentum of the two parts about their own centres (e): `J_t omega_l +
/// J_a (s . w_bus) s`, N m s; and their rotational kinetic energy
/// `1/2 J_t |omega_l|^2 + 1/2 J_a (s . w_bus)^2`, J.
pub fn part_spin(p: &StrutParams, k: &StrutKinematics, w_bus: &Vector3<f64>) -> (Vector3<f64>, f64) {
    let jt = p.lower_inertia_kg_m2[0] + p.upper_inertia_kg_m2[0];
    let ja = p.lower_inertia_kg_m2[1] + p.upper_inertia_kg_m2[1];
    let sigma = k.dir.dot(w_bus);
    (k.omega_strut * jt + k.dir * (ja * sigma), 0.5 * (jt * k.omega_strut.norm_squared() + ja * sigma * sigma))
}

/// Positions and velocities of the two parts' centres of mass (e):
/// `(c1, c1', c2, c2')`.
pub fn part_motion(
    p: &StrutParams,
    k: &StrutKinematics,
    a_rate: &Vector3<f64>,
    b_rate: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let s = &k.dir;
    let s_rate = (k.l_vec_rate - s * k.length_rate_m_s) / k.length_m;
    let c1 = k.a + s * p.lower_length_m;
    let c2 = k.b - s * p.upper_length_m;
    (c1, a_rate + s_rate * p.lower_length_m, c2, b_rate - s_rate * p.upper_length_m)
}
