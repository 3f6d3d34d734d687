//! CMG cluster geometry and the singularity-robust steering law.
//!
//! Four single-gimbal CMGs on the up platform, gimbal axes `g_j`, spin axes at zero
//! `s0_j` (up frame, unit, `g_j . s0_j = 0`), rotor momentum `h0`:
//!
//! ```text
//!     s_j(delta) = cos(delta) s0_j + sin(delta) (g_j x s0_j)      spin axis
//!     t_j        = g_j x s_j(delta_j)                              torque axis, = d s_j / d delta_j
//!     h          = h0 sum_j s_j(delta_j)                           cluster momentum, up frame
//!     h'         = h0 A delta',   A = [t_1 t_2 t_3 t_4]  (3x4)
//! ```
//!
//! Steering inverts `h'_cmd = h0 A delta'` with the singularity-robust inverse
//!
//! ```text
//!     delta' = A^T (A A^T + lambda I)^-1 h'_cmd / h0,   lambda = lambda0 exp(-mu det(A A^T))
//! ```
//!
//! which equals the minimum-norm pseudo-inverse far from a singularity (`det(A A^T)`
//! large, `lambda` negligible) and stays bounded at one, at the price of a torque
//! error `h0 A delta' - h'_cmd = -lambda (A A^T + lambda I)^-1 h'_cmd`, whose norm is at
//! most `lambda / (sigma_min(A A^T) + lambda)` of the command (the *SR bias*).
//! `det(A A^T)` is reported as the singularity measure. Last, if any gimbal rate exceeds
//! the limit the whole vector is scaled down by one factor, which keeps the direction of
//! the torque and shortens it.
//!
//! **Failed CMGs** ([`CmgUsage`], from the CMG monitor [`crate::cmg_fdi`]). An unusable
//! CMG's column of `A` is zero, so the same SR inverse steers the remaining ones (its
//! rate is zero: `A^T y` has a zero row there) and stays bounded at the three-CMG
//! singularities, which are more frequent (`docs/cmg-faults.md`). A stuck gimbal's
//! momentum stays in `h` (fixed); a stopped rotor's leaves it (`momentum_scale` 0). A
//! gimbal with a rate bias stays in `A`: its estimated bias is subtracted from its
//! command ([`CmgUsage::rate_offset`], then the rate limit), because excluding it would
//! leave it turning at the bias with a rotor's full momentum.

use core::fmt;

use nalgebra::{Matrix3, Matrix3x4, RealField, Vector3, Vector4};

use crate::consts::{NUM_CMGS, SOLVE_RELATIVE_DET_MIN};
use crate::params::CmgParams;

/// Why no gimbal rates were produced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SteeringError {
    /// A gimbal angle or the momentum-rate command is NaN or infinite.
    NonFiniteInput,
    /// `A A^T + lambda I` is not invertible to working precision (only possible with
    /// `lambda0 = 0` at a singularity).
    Singular,
}

impl fmt::Display for SteeringError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SteeringError::NonFiniteInput => write!(f, "non-finite gimbal angle or momentum-rate command"),
            SteeringError::Singular => write!(f, "A A^T + lambda I is not invertible (singular cluster, lambda0 = 0)"),
        }
    }
}

impl core::error::Error for SteeringError {}

/// Gimbal rates and what the steering law saw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteeringOutput<T> {
    /// Gimbal rate commands, rad/s, within the rate limit.
    pub gimbal_rate_rad_s: [T; NUM_CMGS],
    /// `det(A A^T)`, the singularity measure.
    pub singularity_measure: T,
    /// The singularity-robust weight used, `lambda`.
    pub lambda: T,
    /// The uniform rate-limit factor applied, in (0, 1]; 1 if no gimbal was at its limit.
    pub rate_scale: T,
}

/// Which CMGs the steering law may use, and how (see the module docs). `all()` is the
/// healthy cluster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CmgUsage<T> {
    /// The CMG's column is in `A`.
    pub usable: [bool; NUM_CMGS],
    /// Share of `h0` the rotor still has in `h` (1, or 0 for a stopped rotor).
    pub momentum_scale: [T; NUM_CMGS],
    /// Subtracted from the CMG's rate command (an estimated servo rate bias), rad/s.
    pub rate_offset: [T; NUM_CMGS],
}

impl<T: RealField + Copy> CmgUsage<T> {
    /// Every CMG usable, rotors at `h0`, no offsets.
    pub fn all() -> Self {
        Self { usable: [true; NUM_CMGS], momentum_scale: [T::one(); NUM_CMGS], rate_offset: [T::zero(); NUM_CMGS] }
    }

    /// True for the healthy cluster.
    pub fn is_all(&self) -> bool {
        *self == Self::all()
    }
}

impl<T: RealField + Copy> Default for CmgUsage<T> {
    fn default() -> Self {
        Self::all()
    }
}

/// The steering law of the four-CMG cluster: the cluster's geometry as the flight
/// software knows it (gimbal axes, spin axes at zero, rotor momentum; up frame) with the
/// law's parameters (gimbal-rate limit, singularity-robust `lambda0` and `mu`). Not the
/// plant's CMGs (`vip_model::cmg::CmgCluster`, loads and imbalance): this is what the
/// flight software computes with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CmgSteering<T> {
    g: [Vector3<T>; NUM_CMGS],
    s0: [Vector3<T>; NUM_CMGS],
    /// `g_j x s0_j`.
    gxs0: [Vector3<T>; NUM_CMGS],
    h0: T,
    rate_limit: T,
    lambda0: T,
    mu: T,
}

/// `m y = b` for a symmetric positive (semi-)definite 3x3 `m` by cofactors, refused
/// (None) when `det(m)` is below [`SOLVE_RELATIVE_DET_MIN`] times the cube of the
/// largest diagonal entry, or anything is non-finite.
pub fn solve3<T: RealField + Copy>(m: &Matrix3<T>, b: &Vector3<T>) -> Option<Vector3<T>> {
    let (m11, m12, m13) = (m.m11, m.m12, m.m13);
    let (m21, m22, m23) = (m.m21, m.m22, m.m23);
    let (m31, m32, m33) = (m.m31, m.m32, m.m33);
    // Cofactors.
    let c11 = m22 * m33 - m23 * m32;
    let c12 = m23 * m31 - m21 * m33;
    let c13 = m21 * m32 - m22 * m31;
    let c21 = m13 * m32 - m12 * m33;
    let c22 = m11 * m33 - m13 * m31;
    let c23 = m12 * m31 - m11 * m32;
    let c31 = m12 * m23 - m13 * m22;
    let c32 = m13 * m21 - m11 * m23;
    let c33 = m11 * m22 - m12 * m21;
    let det = m11 * c11 + m12 * c12 + m13 * c13;
    let scale = m11.abs().max(m22.abs()).max(m33.abs());
    let min: T = nalgebra::convert(SOLVE_RELATIVE_DET_MIN);
    if !det.is_finite() || !scale.is_finite() || scale <= T::zero() || det <= min * scale * scale * scale {
        return None;
    }
    // inverse = adj / det, adj = C^T.
    let y = Vector3::new(c11 * b.x + c21 * b.y + c31 * b.z, c12 * b.x + c22 * b.y + c32 * b.z, c13 * b.x + c23 * b.y + c33 * b.z) / det;
    y.iter().all(|v| v.is_finite()).then_some(y)
}

impl<T: RealField + Copy> CmgSteering<T> {
    /// The steering law of validated parameters (axes are renormalised here; see
    /// [`FswParams::validate`](crate::params::FswParams::validate)).
    pub fn new(p: &CmgParams<T>) -> Self {
        let g = p.gimbal_axes_up.map(|v| v.normalize());
        let s0 = p.spin_axes_at_zero_up.map(|v| v.normalize());
        let mut gxs0 = [Vector3::zeros(); NUM_CMGS];
        for ((out, g), s0) in gxs0.iter_mut().zip(g.iter()).zip(s0.iter()) {
            *out = g.cross(s0);
        }
        Self { g, s0, gxs0, h0: p.rotor_momentum_nms, rate_limit: p.gimbal_rate_limit_rad_s, lambda0: p.sr_lambda0, mu: p.sr_mu }
    }

    /// Rotor momentum `h0`, N m s.
    pub fn rotor_momentum_nms(&self) -> T {
        self.h0
    }

    /// Gimbal rate limit, rad/s.
    pub fn gimbal_rate_limit_rad_s(&self) -> T {
        self.rate_limit
    }

    /// Spin axes `s_j(delta_j)`, up frame.
    pub fn spin_axes(&self, angles_rad: &[T; NUM_CMGS]) -> [Vector3<T>; NUM_CMGS] {
        let mut s = [Vector3::zeros(); NUM_CMGS];
        for (((out, s0), gxs0), d) in s.iter_mut().zip(self.s0.iter()).zip(self.gxs0.iter()).zip(angles_rad.iter()) {
            // In f32 without libm's soft-float f64 kernels, about 2 000 instructions
            // per angle on the Cortex-M4F (`trig`); in f64 the same as `d.sin_cos()`.
            let (sin, cos) = crate::trig::sin_cos(*d);
            *out = s0 * cos + gxs0 * sin;
        }
        s
    }

    /// Cluster momentum from the spin axes [`CmgSteering::spin_axes`] returned, N m s.
    pub fn momentum_from_spin_axes(&self, spin_axes: &[Vector3<T>; NUM_CMGS]) -> Vector3<T> {
        spin_axes.iter().fold(Vector3::zeros(), |acc, s| acc + s) * self.h0
    }

    /// Cluster momentum with each rotor's share of `usage`, `h = h0 sum m_j s_j`, N m s.
    pub fn momentum_from_spin_axes_used(&self, spin_axes: &[Vector3<T>; NUM_CMGS], usage: &CmgUsage<T>) -> Vector3<T> {
        spin_axes.iter().zip(usage.momentum_scale.iter()).fold(Vector3::zeros(), |acc, (s, m)| acc + s * *m) * self.h0
    }

    /// Cluster momentum `h = h0 sum s_j`, up frame, N m s.
    pub fn momentum_nms(&self, angles_rad: &[T; NUM_CMGS]) -> Vector3<T> {
        self.momentum_from_spin_axes(&self.spin_axes(angles_rad))
    }

    /// The torque-axis matrix `A = [g_j x s_j(delta_j)]` (3x4, columns per CMG).
    pub fn torque_matrix(&self, angles_rad: &[T; NUM_CMGS]) -> Matrix3x4<T> {
        self.torque_matrix_from_spin_axes(&self.spin_axes(angles_rad))
    }

    /// [`CmgSteering::torque_matrix`] from the spin axes.
    fn torque_matrix_from_spin_axes(&self, s: &[Vector3<T>; NUM_CMGS]) -> Matrix3x4<T> {
        let mut a = Matrix3x4::zeros();
        for ((mut col, g), s) in a.column_iter_mut().zip(self.g.iter()).zip(s.iter()) {
            col.copy_from(&g.cross(s));
        }
        a
    }

    /// Gimbal rates for the momentum-rate command `h'_cmd` (up frame, N m), by the
    /// singularity-robust inverse, then uniformly scaled into the rate limit.
    pub fn steer(&self, angles_rad: &[T; NUM_CMGS], hdot_cmd_up_nm: &Vector3<T>) -> Result<SteeringOutput<T>, SteeringError> {
        if !angles_rad.iter().all(|x| x.is_finite()) {
            return Err(SteeringError::NonFiniteInput);
        }
        self.steer_from_spin_axes(&self.spin_axes(angles_rad), hdot_cmd_up_nm)
    }

    /// [`CmgSteering::steer`] from the spin axes of the gimbal angles
    /// ([`CmgSteering::spin_axes`] of finite angles), so that a caller that also needs
    /// the momentum evaluates the trigonometry once.
    pub fn steer_from_spin_axes(
        &self,
        spin_axes: &[Vector3<T>; NUM_CMGS],
        hdot_cmd_up_nm: &Vector3<T>,
    ) -> Result<SteeringOutput<T>, SteeringError> {
        self.steer_used(spin_axes, hdot_cmd_up_nm, &[true; NUM_CMGS])
    }

    /// [`CmgSteering::steer_from_spin_axes`] with only the `usable` CMGs' columns in `A`
    /// (the others get rate zero).
    pub fn steer_used(
        &self,
        spin_axes: &[Vector3<T>; NUM_CMGS],
        hdot_cmd_up_nm: &Vector3<T>,
        usable: &[bool; NUM_CMGS],
    ) -> Result<SteeringOutput<T>, SteeringError> {
        if !spin_axes.iter().flat_map(|s| s.iter()).chain(hdot_cmd_up_nm.iter()).all(|x| x.is_finite()) {
            return Err(SteeringError::NonFiniteInput);
        }
        let mut a = self.torque_matrix_from_spin_axes(spin_axes);
        for (mut col, used) in a.column_iter_mut().zip(usable.iter()) {
            if !*used {
                col.fill(T::zero());
            }
        }
        let aat: Matrix3<T> = a * a.transpose();
        let det = aat.determinant();
        let lambda = self.lambda0 * (-self.mu * det).exp();
        let m = aat + Matrix3::identity() * lambda;
        let y = solve3(&m, &(hdot_cmd_up_nm / self.h0)).ok_or(SteeringError::Singular)?;
        let mut rates: Vector4<T> = a.transpose() * y;
        let max_abs = rates.amax();
        let mut rate_scale = T::one();
        if max_abs > self.rate_limit {
            rate_scale = self.rate_limit / max_abs;
            rates *= rate_scale;
        }
        if !rates.iter().all(|x| x.is_finite()) {
            return Err(SteeringError::NonFiniteInput);
        }
        Ok(SteeringOutput { gimbal_rate_rad_s: rates.into(), singularity_measure: det, lambda, rate_scale })
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{SymmetricEigen, Vector4};

    use super::*;
    use crate::test_support::{c, f, reference_params, v};

    /// Gimbal-angle sets away from singularities (the zero pose and three arbitrary ones).
    fn poses<T: RealField + Copy>() -> [[T; 4]; 4] {
        [[0.0, 0.0, 0.0, 0.0], [0.3, -0.2, 0.5, -0.1], [1.0, 0.4, -0.7, 0.2], [-0.5, 0.9, 0.1, -1.2]].map(|p| p.map(c))
    }

    /// `A delta' = h'_cmd / h0` up to the SR bias `lambda / (sigma_min + lambda)` (plus
    /// rounding `tol`), the identity `A delta' = h - lambda (A A^T + lambda I)^-1 h` exactly.
    fn reproduces_command<T: RealField + Copy>(tol: f64) {
        let cl = CmgSteering::new(&reference_params::<T>().cmg);
        let h0 = cl.rotor_momentum_nms();
        for angles in poses::<T>() {
            for hdot in [v::<T>(1.0, 0.0, 0.0), v(0.0, -2.0, 0.0), v(0.0, 0.0, 0.5), v(0.3, -0.4, 1.2)] {
                let out = cl.steer(&angles, &hdot).unwrap();
                assert_eq!(out.rate_scale, T::one());
                let a = cl.torque_matrix(&angles);
                let b = hdot / h0;
                let got = a * Vector4::from(out.gimbal_rate_rad_s);
                let aat = a * a.transpose();
                let sigma_min = SymmetricEigen::new(aat).eigenvalues.min();
                let bias = f(out.lambda) / (f(sigma_min) + f(out.lambda));
                let err = f((got - b).norm()) / f(b.norm());
                assert!(err <= bias + tol, "angles {angles:?}: relative error {err:e} > bias {bias:e} + {tol:e}");
                // The exact identity of the SR inverse.
                let m = aat + Matrix3::identity() * out.lambda;
                let expect = b - solve3(&m, &b).unwrap() * out.lambda;
                assert!(f((got - expect).norm()) <= tol * f(b.norm()));
                assert!(f(out.singularity_measure) > 0.1, "pose is far from singular: det {:e}", f(out.singularity_measure));
            }
        }
    }

    #[test]
    fn steering_reproduces_command_f64() {
        reproduces_command::<f64>(1e-12);
    }

    #[test]
    fn steering_reproduces_command_f32() {
        reproduces_command::<f32>(2e-6);
    }

    /// With `lambda0 = 0` it is the pseudo-inverse: exact reproduction.
    #[test]
    fn steering_pseudo_inverse_exact() {
        let mut p = reference_params::<f64>().cmg;
        p.sr_lambda0 = 0.0;
        let cl = CmgSteering::new(&p);
        let angles = [0.3, -0.2, 0.5, -0.1];
        let hdot = Vector3::new(0.3, -0.4, 1.2);
        let out = cl.steer(&angles, &hdot).unwrap();
        let got = cl.torque_matrix(&angles) * Vector4::from(out.gimbal_rate_rad_s) * 20.0;
        assert!((got - hdot).norm() < 1e-12);
        assert_eq!(out.lambda, 0.0);
    }

    fn rate_limit<T: RealField + Copy>(tol: f64) {
        let cl = CmgSteering::new(&reference_params::<T>().cmg);
        let limit = f(cl.gimbal_rate_limit_rad_s());
        for angles in poses::<T>() {
            // 500 N m asks for gimbal rates far above 1.5 rad/s.
            let hdot = v::<T>(300.0, -200.0, 350.0);
            let out = cl.steer(&angles, &hdot).unwrap();
            let max = out.gimbal_rate_rad_s.iter().fold(0.0f64, |m, r| m.max(f(*r).abs()));
            assert!(max <= limit * (1.0 + tol), "max rate {max} > {limit}");
            assert!((max - limit).abs() <= limit * tol, "the fastest gimbal sits at the limit: {max}");
            assert!(f(out.rate_scale) < 0.5);
            // The torque keeps its direction (up to the SR bias, negligible here).
            let got = cl.torque_matrix(&angles) * Vector4::from(out.gimbal_rate_rad_s);
            let cos = f(got.dot(&hdot)) / (f(got.norm()) * f(hdot.norm()));
            assert!(cos > 1.0 - 1e-5, "direction kept: cos {cos}");
        }
    }

    #[test]
    fn steering_rate_limit_f64() {
        rate_limit::<f64>(1e-12);
    }

    #[test]
    fn steering_rate_limit_f32() {
        rate_limit::<f32>(1e-6);
    }

    /// All gimbals at pi/2 put every spin axis at its highest point along +z: every
    /// torque axis is normal to z, `A` has rank 2 (the saturation singularity).
    #[test]
    fn steering_at_singularity() {
        let half_pi = core::f64::consts::FRAC_PI_2;
        let angles = [half_pi; 4];
        let p = reference_params::<f64>().cmg;
        let cl = CmgSteering::new(&p);
        let h = cl.momentum_nms(&angles);
        assert!((h - Vector3::new(0.0, 0.0, 4.0 * 20.0 * 0.816497)).norm() < 1e-4, "h = {h}");
        let out = cl.steer(&angles, &Vector3::new(0.0, 0.0, 1.0)).unwrap();
        assert!(out.singularity_measure.abs() < 1e-10);
        assert!((out.lambda - p.sr_lambda0).abs() < 1e-9);
        assert!(out.gimbal_rate_rad_s.iter().all(|r| r.is_finite()));
        // Without the SR term the solve is refused, not a panic.
        let mut p0 = p;
        p0.sr_lambda0 = 0.0;
        assert_eq!(CmgSteering::new(&p0).steer(&angles, &Vector3::new(0.0, 0.0, 1.0)), Err(SteeringError::Singular));
    }

    #[test]
    fn steering_refuses_non_finite() {
        let cl = CmgSteering::new(&reference_params::<f32>().cmg);
        assert_eq!(cl.steer(&[f32::NAN, 0.0, 0.0, 0.0], &Vector3::zeros()), Err(SteeringError::NonFiniteInput));
        assert_eq!(cl.steer(&[0.0; 4], &Vector3::new(0.0, f32::INFINITY, 0.0)), Err(SteeringError::NonFiniteInput));
        // The largest finite command is either refused or bounded, never non-finite.
        match cl.steer(&[0.0; 4], &Vector3::new(f32::MAX, f32::MAX, 0.0)) {
            Ok(out) => assert!(out.gimbal_rate_rad_s.iter().all(|r| r.is_finite() && r.abs() <= 1.5 * (1.0 + 1e-6))),
            Err(e) => assert_eq!(e, SteeringError::NonFiniteInput),
        }
    }

    #[test]
    fn solve3_refuses_singular_and_non_finite() {
        let m = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 1.0);
        assert_eq!(solve3(&m, &Vector3::new(1.0, 1.0, 1.0)), None);
        assert_eq!(solve3(&Matrix3::<f64>::zeros(), &Vector3::new(1.0, 1.0, 1.0)), None);
        assert_eq!(solve3(&(Matrix3::<f64>::identity() * f64::NAN), &Vector3::new(1.0, 1.0, 1.0)), None);
        let m = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0);
        let b = Vector3::new(1.0, -2.0, 0.5);
        assert!((m * solve3(&m, &b).unwrap() - b).norm() < 1e-14);
    }

    /// Three CMGs: the failed one gets no rate, the other three still produce the
    /// command up to the SR bias, in f32 and f64.
    fn three_cmgs<T: RealField + Copy>(tol: f64) {
        let cl = CmgSteering::new(&reference_params::<T>().cmg);
        let h0 = cl.rotor_momentum_nms();
        for out_j in 0..4 {
            let mut usable = [true; 4];
            usable[out_j] = false;
            for angles in poses::<T>() {
                let hdot = v::<T>(0.3, -0.4, 1.2);
                let out = cl.steer_used(&cl.spin_axes(&angles), &hdot, &usable).unwrap();
                assert_eq!(out.gimbal_rate_rad_s[out_j], T::zero());
                let mut a = cl.torque_matrix(&angles);
                a.column_mut(out_j).fill(T::zero());
                let got = a * Vector4::from(out.gimbal_rate_rad_s);
                let aat = a * a.transpose();
                let sigma_min = f(SymmetricEigen::new(aat).eigenvalues.min());
                let bias = f(out.lambda) / (sigma_min + f(out.lambda));
                let err = f((got - hdot / h0).norm()) / f((hdot / h0).norm());
                assert!(err <= bias + tol, "CMG {out_j} out, {angles:?}: {err:e} > {bias:e}");
            }
        }
    }

    #[test]
    fn steering_three_cmgs_f64() {
        three_cmgs::<f64>(1e-12);
    }

    #[test]
    fn steering_three_cmgs_f32() {
        three_cmgs::<f32>(2e-5);
    }

    /// `t_j = d s_j / d delta_j`: the torque matrix is the derivative of the momentum.
    #[test]
    fn torque_matrix_is_momentum_jacobian() {
        let cl = CmgSteering::new(&reference_params::<f64>().cmg);
        let angles = [0.3, -0.2, 0.5, -0.1];
        let a = cl.torque_matrix(&angles);
        let eps = 1e-6;
        for (j, col) in a.column_iter().enumerate() {
            let (mut hi, mut lo) = (angles, angles);
            hi[j] += eps;
            lo[j] -= eps;
            let d = (cl.momentum_nms(&hi) - cl.momentum_nms(&lo)) / (2.0 * eps * 20.0);
            assert!((d - col).norm() < 1e-8);
        }
    }
}
