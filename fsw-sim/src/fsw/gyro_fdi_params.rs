//! The configuration into the attitude sensors' monitor's parameters
//! (`vip_fsw::gyro_fdi`): flatline counts, the gyro comparison's window and threshold,
//! the star-tracker arbitration. Derivations and false-alarm rates: `docs/gyro-fdi.md`.
//!
//! ```text
//!   sigma_w   = N sqrt(f_g)                       white noise of one gyro sample, rad/s
//!   p         = min(1, (q f_g) / (2 sqrt(pi) sigma_w))   chance that one axis repeats exactly
//!   n_f       = ceil(ln(P_fa / (3600 f_g)) / (3 ln p)), at least 3   (0 when sigma_w = 0)
//!   e_0       = k_w sqrt(2) N / sqrt(T_w) + k_b sqrt(2 (b_0^2 + (B / 0.6174)^2)) + 2 theta_v / T_w
//!   e_s       = k_b sqrt(2 (s^2 + 2 m^2))
//!   c_tilt    = k_c |C_rr|_F,   C = (sum_i k_i j_i j_i^T)^-1   (the struts' stiffness at the reference pose)
//! ```
//!
//! `N` the angle random walk, `f_g` the gyro rate, `q` its angle quantum, `P_fa` the
//! flatline false-alarm probability per hour and gyro ([`FLATLINE_FALSE_ALARMS_PER_H`]);
//! `T_w` the window, `b_0` the turn-on bias, `B` the bias instability, `s` the scale
//! factor and `m` the misalignment (1-sigma, each gyro a unit of its own, hence the
//! `sqrt 2` of a difference); `theta_v` the amplitude of the platform's vibration
//! relative to the bus ([`VIBRATION_AMPLITUDE_RAD`]); `j_i` the strut Jacobian's rows
//! ([`VipConfig::reference_jacobian`]), `C_rr` the rotational block of the compliance.

use nalgebra::{DMatrix, Matrix6, RealField, Vector3, Vector6};
use vip_fsw::GyroFdiParams;
use vip_fsw::consts::MAX_STRUTS;
use vip_model::VipConfig;

/// Comparison window, s (a multiple of 20 ms: the 100 Hz and 250 Hz lines average out).
pub const WINDOW_S: f64 = 1.0;
/// Windows in a row over the threshold before the arbitration.
pub const CONFIRM_WINDOWS: u32 = 2;
/// Threshold on the white noise of the window mean, sigmas: one axis exceeds it with
/// probability 5.7e-7 per window, two windows in a row on any of three axes 3e-12 per
/// window (1e-8 per hour).
pub const WINDOW_SIGMAS: f64 = 5.0;
/// Allowance for a unit's bias, scale factor and misalignment, sigmas of its draw.
pub const UNIT_SIGMAS: f64 = 5.0;
/// Margin on the platform's modelled rotational compliance (the strut stiffness is
/// known to some 5 %; the torque changes slowly against the platform modes, so the tilt
/// follows it quasi-statically).
pub const TILT_MARGIN: f64 = 2.0;
/// Amplitude of the up platform's rotation relative to the bus under the 250 Hz dither
/// and the 100 Hz rotor imbalance, rad: measured below 2e-7 rad in the reference
/// closed loop (`tests/val_gyro_fdi.rs`, the nominal run's largest window ratio), taken
/// with a factor of five.
pub const VIBRATION_AMPLITUDE_RAD: f64 = 1.0e-6;
/// Flatline false alarms allowed per hour and gyro.
pub const FLATLINE_FALSE_ALARMS_PER_H: f64 = 1.0e-6;
/// Identical star-tracker quaternions in a row that make it frozen (a healthy tracker's
/// 5 arcsec noise is some 400 rounding steps of an f32 component: an exact repeat of all
/// four components has odds below 1e-10 per sample).
pub const STAR_REPEAT_SAMPLES: u32 = 3;
/// Arbitration: distance from the decision boundary, sigmas (a wrong choice 2.9e-7).
pub const ARBITRATION_SIGMAS: f64 = 5.0;
/// Arbitration: fewest star samples (1 s at 10 Hz).
pub const ARBITRATION_MIN_SAMPLES: u32 = 10;
/// Arbitration: longest span, s.
pub const ARBITRATION_MAX_S: f64 = 60.0;

/// Flatline samples for a gyro of white noise `sigma_w` (rad/s per sample), rate `f_g`
/// and angle quantum `q` (module docs); 0 turns the test off (no noise to look for).
pub fn flatline_samples(sigma_w: f64, f_g: f64, q: f64) -> u32 {
    if sigma_w <= 0.0 || f_g <= 0.0 {
        return 0;
    }
    let p = (q * f_g / (2.0 * std::f64::consts::PI.sqrt() * sigma_w)).min(1.0);
    if p >= 1.0 {
        return 0;
    }
    if p <= 0.0 {
        return 3;
    }
    let n = ((FLATLINE_FALSE_ALARMS_PER_H / (3600.0 * f_g)).ln() / (3.0 * p.ln())).ceil();
    (n as u32).max(3)
}

/// Largest rotation of the up platform per N m of torque on it, rad/(N m): the Frobenius
/// norm of the rotational block of the struts' compliance at the reference pose.
pub fn tilt_compliance(cfg: &VipConfig) -> f64 {
    let mut k = Matrix6::<f64>::zeros();
    for (row, s) in cfg.reference_jacobian().iter().zip(cfg.struts.iter()) {
        let j = Vector6::from_column_slice(row);
        k += j * j.transpose() * s.params.stiffness_n_m;
    }
    match k.try_inverse() {
        Some(c) => c.fixed_view::<3, 3>(3, 3).norm(),
        None => 0.0,
    }
}

/// Rotation of the up platform relative to the bus per unit length change of each strut,
/// rad/m (bus frame): the rotational rows of the pseudo-inverse `(J^T J)^-1 J^T` of the
/// strut Jacobian at the reference pose (`J` maps the platform's twist `[v; w]` to the
/// length rates), column by column. Zero if `J^T J` is singular.
pub fn rotation_per_length(cfg: &VipConfig) -> Vec<[f64; 3]> {
    let rows = cfg.reference_jacobian();
    let j = DMatrix::from_fn(rows.len(), 6, |r, c| rows[r][c]);
    let Some(jtj_inv) = (j.transpose() * &j).try_inverse() else { return vec![[0.0; 3]; rows.len()] };
    let pinv = jtj_inv * j.transpose();
    (0..rows.len()).map(|i| [pinv[(3, i)], pinv[(4, i)], pinv[(5, i)]]).collect()
}

/// The monitor's parameters for `cfg` in the float type `T`.
pub fn gyro_fdi_params<T: RealField + Copy>(cfg: &VipConfig) -> GyroFdiParams<T> {
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    let s = &cfg.sensors;
    let g = &s.models.gyro;
    let n = s.gyro_noise_density;
    let base = cfg.controller.fdi_rate_hz;
    let window_ticks = (WINDOW_S * base).round().max(1.0) as u32;
    let t_w = f64::from(window_ticks) / base;
    let sigma_gm = g.bias_instability_rad_s / vip_model::sensors::gyro::GM_ALLAN_PEAK;
    let e0 = WINDOW_SIGMAS * std::f64::consts::SQRT_2 * n / t_w.sqrt()
        + UNIT_SIGMAS * (2.0 * (g.bias_rad_s.powi(2) + sigma_gm.powi(2))).sqrt()
        + 2.0 * VIBRATION_AMPLITUDE_RAD / t_w;
    let es = UNIT_SIGMAS * (2.0 * ((g.scale_factor_ppm * 1e-6).powi(2) + 2.0 * g.misalignment_rad.powi(2))).sqrt();
    let star_on = s.star_tracker_noise_arcsec > 0.0;
    let mut rot = [Vector3::<T>::zeros(); MAX_STRUTS];
    for (slot, col) in rot.iter_mut().zip(rotation_per_length(cfg)) {
        *slot = Vector3::new(c(col[0]), c(col[1]), c(col[2]));
    }
    GyroFdiParams {
        enabled: true,
        flatline_samples: flatline_samples(n * s.gyro_rate_hz.sqrt(), s.gyro_rate_hz, g.quantisation_rad),
        star_repeat_samples: if star_on { STAR_REPEAT_SAMPLES } else { 0 },
        window_ticks,
        confirm_windows: CONFIRM_WINDOWS,
        disagree_rad_s: c(e0),
        rate_fraction: c(es),
        tilt_rad_per_nm: c(TILT_MARGIN * tilt_compliance(cfg)),
        arbitration_sigmas: c(ARBITRATION_SIGMAS),
        arbitration_min_samples: ARBITRATION_MIN_SAMPLES,
        arbitration_max_samples: (ARBITRATION_MAX_S * s.star_tracker_rate_hz).round().max(f64::from(ARBITRATION_MIN_SAMPLES)) as u32,
        rotation_per_length: rot,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference gyro: sigma_w = 1e-6 sqrt(1000) = 3.16e-5 rad/s, one quantum 1e-8 rad
    /// per 1 ms = 1e-5 rad/s: p = 1e-5 / (3.545 x 3.16e-5) = 0.0892, ln p = -2.417;
    /// ln(1e-6 / 3.6e6) = -28.91: n = ceil(28.91 / 7.25) = ceil(3.99) = 4.
    #[test]
    fn flatline_count_by_hand() {
        assert_eq!(flatline_samples(1e-6 * 1000f64.sqrt(), 1000.0, 1e-8), 4);
        assert_eq!(flatline_samples(0.0, 1000.0, 1e-8), 0);
        assert_eq!(flatline_samples(1e-6, 1000.0, 1e-8), 0, "a quantum of 3 sigma repeats: off");
        assert_eq!(flatline_samples(1e-4, 1000.0, 0.0), 3);
    }
}
