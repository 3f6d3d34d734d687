//! Geometry and kinematics of the struts.
//!
//! For strut `i` with down joint `q_i` (bus frame) and up joint `p_i` (up frame):
//!
//! ```text
//! b_i = t + A_eu p_i            a_i = d + A_ed q_i            (joint positions, e, m)
//! L_i = b_i - a_i,  l_i = |L_i|,  s_i = L_i / l_i
//! L_i' = t' + w_p x (A_eu p_i) - d' - w_q x (A_ed q_i)        (w_*: rates in e)
//! l_i' = s_i . L_i'
//! omega_li = s_i x L_i' / l_i                                 (no spin about s_i)
//! ```
//!
//! The length-rate Jacobian row of strut `i` maps `v = [t'; omega_p; d'; omega_q]`
//! (up rate in `u`, bus rate in `d`) to `l_i'`:
//! `[s^T, (p x A_ue s)^T, -s^T, -(q x A_de s)^T]`.

use nalgebra::{Matrix3, SVector, Vector3};

use crate::state::{BodyState, GenVec};

/// Pose and rates of a body, with its rotation matrix evaluated once.
#[derive(Debug, Clone, Copy)]
pub struct BodyFrame {
    /// `A_e_body`.
    pub rotation: Matrix3<f64>,
    /// Centre of mass, e, m.
    pub position_m: Vector3<f64>,
    /// Centre-of-mass velocity, e, m/s.
    pub velocity_m_s: Vector3<f64>,
    /// Angular velocity, body frame, rad/s.
    pub omega_body: Vector3<f64>,
    /// Angular velocity, e, rad/s.
    pub omega_e: Vector3<f64>,
}

impl BodyFrame {
    /// Evaluates the frame of a body state (the quaternion is normalised first).
    #[inline]
    pub fn new(s: &BodyState) -> Self {
        let rotation = s.rotation();
        Self {
            rotation,
            position_m: s.position_m,
            velocity_m_s: s.velocity_m_s,
            omega_body: s.omega_rad_s,
            omega_e: mul3(&rotation, &s.omega_rad_s),
        }
    }

    /// Position (e) and velocity (e) of a point fixed in the body at `r_body`, and its
    /// lever arm from the centre of mass in e.
    #[inline]
    pub fn point(&self, r_body: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let arm = mul3(&self.rotation, r_body);
        (self.position_m + arm, self.velocity_m_s + self.omega_e.cross(&arm), arm)
    }
}

/// Kinematics of one strut at one instant (all vectors in e).
#[derive(Debug, Clone, Copy)]
pub struct StrutKinematics {
    /// Lever arm of the down joint from the bus centre of mass, m.
    pub arm_q: Vector3<f64>,
    /// Lever arm of the up joint from the up platform's centre of mass, m.
    pub arm_p: Vector3<f64>,
    /// Down joint position `a`, m.
    pub a: Vector3<f64>,
    /// Up joint position `b`, m.
    pub b: Vector3<f64>,
    /// Strut vector `L = b - a`, m.
    pub l_vec: Vector3<f64>,
    /// Its rate `L'`, m/s.
    pub l_vec_rate: Vector3<f64>,
    /// Length `l`, m.
    pub length_m: f64,
    /// `1 / l`, 1/m (NaN for a zero length).
    pub inv_length_m: f64,
    /// Length rate `l'`, m/s.
    pub length_rate_m_s: f64,
    /// Unit direction `s`, down to up.
    pub dir: Vector3<f64>,
    /// Strut angular velocity `omega_l = s x L' / l`, rad/s.
    pub omega_strut: Vector3<f64>,
}

/// Evaluates a strut's kinematics from the two body frames.
#[inline]
pub fn strut_kinematics(up: &BodyFrame, bus: &BodyFrame, q_bus_m: &Vector3<f64>, p_up_m: &Vector3<f64>) -> StrutKinematics {
    let (b, b_rate, arm_p) = up.point(p_up_m);
    let (a, a_rate, arm_q) = bus.point(q_bus_m);
    let l_vec = b - a;
    let l_vec_rate = b_rate - a_rate;
    let length_m = l_vec.norm();
    // A validated configuration keeps struts far from zero length; guard anyway so
    // a wild state gives a non-finite length (caught by the plant) rather than a panic.
    let inv = if length_m > 0.0 { 1.0 / length_m } else { f64::NAN };
    let dir = l_vec * inv;
    let length_rate_m_s = dir.dot(&l_vec_rate);
    let omega_strut = dir.cross(&l_vec_rate) * inv;
    StrutKinematics { arm_q, arm_p, a, b, l_vec, l_vec_rate, length_m, inv_length_m: inv, length_rate_m_s, dir, omega_strut }
}

/// The row of the length-rate Jacobian of a strut: `l' = row . v`.
#[inline]
pub fn length_rate_row(up: &BodyFrame, bus: &BodyFrame, k: &StrutKinematics, q_bus_m: &Vector3<f64>, p_up_m: &Vector3<f64>) -> GenVec {
    row_along(up, bus, &k.dir, q_bus_m, p_up_m)
}

/// `[x^T, (p x A_ue x)^T, -x^T, -(q x A_de x)^T]`: the row mapping `v` to `x . L'`.
#[inline]
pub fn row_along(up: &BodyFrame, bus: &BodyFrame, x: &Vector3<f64>, q_bus_m: &Vector3<f64>, p_up_m: &Vector3<f64>) -> GenVec {
    let xu = tr_mul3(&up.rotation, x);
    let xd = tr_mul3(&bus.rotation, x);
    let rp = p_up_m.cross(&xu);
    let rq = q_bus_m.cross(&xd);
    SVector::<f64, 12>::from_column_slice(&[x.x, x.y, x.z, rp.x, rp.y, rp.z, -x.x, -x.y, -x.z, -rq.x, -rq.y, -rq.z])
}

/// `m v`, written out: the same sums in the same order as nalgebra's product, without
/// its generic loops (this is the innermost operation of every evaluation).
#[inline]
pub fn mul3(m: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let c = m.as_slice();
    let col = |j: usize| Vector3::new(c[3 * j], c[3 * j + 1], c[3 * j + 2]);
    col(0) * v.x + col(1) * v.y + col(2) * v.z
}

/// `m^T v`, written out like [`mul3`].
#[inline]
pub fn tr_mul3(m: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let c = m.as_slice();
    let dot = |j: usize| c[3 * j] * v.x + c[3 * j + 1] * v.y + c[3 * j + 2] * v.z;
    Vector3::new(dot(0), dot(1), dot(2))
}

/// Skew-symmetric matrix `[v x]`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}
