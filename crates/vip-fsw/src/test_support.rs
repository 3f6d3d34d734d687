//! Parameters shaped like `config/vip-reference.toml`, for the unit tests (the crate
//! does not read configurations; the integration tests build theirs from the file).

use nalgebra::{Matrix3, RealField, Vector3};

use crate::consts::{SUGGESTED_ESTIMATOR_TIME_CONSTANT_S, SUGGESTED_SR_LAMBDA0, SUGGESTED_SR_MU, SUGGESTED_STAR_GATE_SIGMAS};
use crate::params::{CmgParams, EstimatorLimits, FswParams};

pub fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

pub fn f<T: RealField + Copy>(x: T) -> f64 {
    nalgebra::try_convert::<T, f64>(x).unwrap()
}

pub fn v<T: RealField + Copy>(x: f64, y: f64, z: f64) -> Vector3<T> {
    Vector3::new(c(x), c(y), c(z))
}

/// The reference pyramid (skew 54.7356 deg), h0 = 20 N m s, 1.5 rad/s, and roughly the
/// reference spacecraft's total inertia.
pub fn reference_params<T: RealField + Copy>() -> FswParams<T> {
    let (a, b) = (0.816497, 0.577350);
    FswParams {
        inertia_total_bus_kg_m2: Matrix3::from_diagonal(&v(978.0, 878.0, 603.6)),
        bandwidth_hz: c(0.08),
        damping_ratio: c(0.7),
        rate_hz: c(100.0),
        base_rate_hz: c(1000.0),
        star_tracker_rate_hz: c(10.0),
        estimator_time_constant_s: c(SUGGESTED_ESTIMATOR_TIME_CONSTANT_S),
        estimator_limits: reference_limits(),
        cmg: CmgParams {
            gimbal_axes_up: [v(a, 0.0, b), v(0.0, a, b), v(-a, 0.0, b), v(0.0, -a, b)],
            spin_axes_at_zero_up: [v(0.0, 1.0, 0.0), v(-1.0, 0.0, 0.0), v(0.0, -1.0, 0.0), v(1.0, 0.0, 0.0)],
            rotor_momentum_nms: c(20.0),
            gimbal_rate_limit_rad_s: c(1.5),
            sr_lambda0: c(SUGGESTED_SR_LAMBDA0),
            sr_mu: c(SUGGESTED_SR_MU),
        },
    }
}

/// One arcsecond, rad.
pub const ARCSEC: f64 = core::f64::consts::PI / 180.0 / 3600.0;

/// Estimator limits shaped like the host's derivation for the reference sensors
/// (`fsw_sim::fsw::fsw_params`): gyro range 0.35 rad/s, stale after 0.1 s; innovation
/// sigmas 5.4 arcsec across and 30 arcsec about a z boresight, 20 ms latency, gate 6
/// sigma; angle random walk 1e-6 rad/sqrt(s), residual bias 0.01 deg/h; stale after 300 s.
pub fn reference_limits<T: RealField + Copy>() -> EstimatorLimits<T> {
    EstimatorLimits {
        gyro_rate_limit_rad_s: c(0.35),
        gyro_stale_limit_s: c(0.1),
        star_sigma_cross_rad: c(5.4 * ARCSEC),
        star_sigma_about_rad: c(30.0 * ARCSEC),
        star_boresight_bus: v(0.0, 0.0, 1.0),
        star_latency_s: c(0.02),
        star_gate_sigmas: c(SUGGESTED_STAR_GATE_SIGMAS),
        gyro_angle_random_walk: c(1.0e-6),
        gyro_bias_residual_rad_s: c(0.01 * ARCSEC),
        star_stale_limit_s: c(300.0),
    }
}

/// A small deterministic generator of Gaussian test noise (64-bit LCG, Box-Muller).
pub struct Lcg(u64);

impl Lcg {
    /// Seeded.
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407))
    }

    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// Standard normal.
    pub fn gaussian(&mut self) -> f64 {
        use nalgebra::ComplexField;
        let (u, w) = (self.uniform(), self.uniform());
        ComplexField::sqrt(-2.0 * ComplexField::ln(u)) * ComplexField::cos(core::f64::consts::TAU * w)
    }
}
