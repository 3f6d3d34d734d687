//! The configuration into the CMG monitor's parameters (`vip_fsw::cmg_fdi`): windows,
//! persistence and thresholds from the gimbal sensors' error models (`[sensors.gimbal]`,
//! `vip_model::sensors::gimbal`).
//!
//! Over a window of `N` base ticks (`T = N dt`):
//!
//! ```text
//!   encoder residual     sigma_a = sqrt(2) sqrt(n_a^2 + q_a^2 / 12)          rad (two readings;
//!                                                                          the bias cancels)
//!   angle threshold      k_a sigma_a,                          k_a = 6
//!   rate-sensor residual n_r dt sqrt(N) (white)  +  b_r T (bias)  +  s_r sum |dP| (scale)
//!   rate threshold       k_a n_r dt sqrt(N) + k_b b_r T,       k_b = 4,   scale k_b s_r
//! ```
//!
//! A healthy gimbal flags a window only if the encoder residual passes 6 sigma (two-sided
//! Gaussian tail 2.0e-9; the rounding error is bounded, so this overstates it) *and* the
//! rate sensor's passes its bound with the same sign (its unit bias and scale factor are
//! within 4 sigma with probability 1 - 6e-5), in `PERSISTENCE` windows in a row: with
//! 4 CMGs and 5 windows/s, at most 7e-5 flagged windows an hour from the encoder test
//! alone (`4 * 18000 * 2e-9 * 0.5`, the sign), and with two windows in a row on one CMG
//! `4 * 18000 * (1e-9)^2`, below 1e-12 an hour. With the reference sensors (`n_a` 1 urad, `q_a` 3.0 urad, `n_r`
//! 1e-4 rad/s, `b_r` 1e-5 rad/s, `s_r` 1000 ppm) and `N = 200` at 1 kHz: 11.2 urad
//! (a rate bias of 5.6e-5 rad/s is the smallest seen), rate 8.5 + 8.0 = 16.5 urad and
//! 0.4 % of the motion. Latency after the onset: at most `PERSISTENCE + 1` windows
//! (0.6 s) once the commanded motion exceeds the sensitivity.
//!
//! Rotor: a check every `MOMENTUM_DIVISOR` base ticks (100 Hz); threshold
//! [`MOMENTUM_THRESHOLD_NMS`] over a reference low-passed with
//! [`MOMENTUM_REFERENCE_TIME_CONSTANT_S`]. The estimate's own scatter is the bus rate
//! estimate's (`J sigma_w`, 1e-3 N m s) and the gimbal encoders' (`h0 sigma_a`,
//! 1e-5 N m s); what the threshold has to clear is the model's (the up frame taken as
//! the bus frame, the rigid-spacecraft inertia, the CMG-rotor-only momentum):
//! `tests/val_cmg_faults.rs` measures the largest departure at 0.27 N m s in the nominal
//! hold and 1.48 N m s in the 5.2 deg slew of `nominal-slew.toml` (growing with the slew
//! rate). 3 N m s is twice the slew's, `0.15 h0` of a 20 N m s rotor: a spin-down of time
//! constant `tau_r` crosses it `-tau_r ln(0.85) = 0.16 tau_r` after its onset.

use nalgebra::RealField;
use vip_fsw::CmgFdiParams;
use vip_model::VipConfig;

use crate::fsw::fsw_params::fsw_params;

/// Window, base ticks.
pub const WINDOW_TICKS: u16 = 200;
/// Consecutive flagged windows that latch a gimbal finding.
pub const PERSISTENCE: u8 = 2;
/// Encoder threshold, in sigmas.
pub const ANGLE_SIGMAS: f64 = 6.0;
/// Rate-sensor bias and scale-factor allowance, in their 1-sigma.
pub const UNIT_SIGMAS: f64 = 4.0;
/// Base ticks between rotor checks.
pub const MOMENTUM_DIVISOR: u16 = 10;
/// Momentum departure taken as a rotor loss, N m s.
pub const MOMENTUM_THRESHOLD_NMS: f64 = 3.0;
/// Rotor checks in a row naming the same CMG (0.1 s at 100 Hz).
pub const MOMENTUM_PERSISTENCE: u16 = 10;
/// Time constant of the momentum reference, s.
pub const MOMENTUM_REFERENCE_TIME_CONSTANT_S: f64 = 300.0;

/// The CMG monitor's parameters of `cfg` (module docs).
pub fn cmg_fdi_params<T: RealField + Copy>(cfg: &VipConfig) -> CmgFdiParams<T> {
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    let g = &cfg.sensors.models.gimbal;
    let dt = 1.0 / cfg.controller.fdi_rate_hz;
    let n = f64::from(WINDOW_TICKS);
    let sigma_a = std::f64::consts::SQRT_2 * (g.angle_noise_rad.powi(2) + g.angle_quantisation_rad.powi(2) / 12.0).sqrt();
    let rate = ANGLE_SIGMAS * g.rate_noise_rad_s * dt * n.sqrt() + UNIT_SIGMAS * g.rate_bias_rad_s * n * dt;
    CmgFdiParams {
        base_period_s: c(dt),
        gimbal_time_constant_s: c(cfg.cmg.gimbal_time_constant_s),
        window_ticks: WINDOW_TICKS,
        persistence: PERSISTENCE,
        // Sensors without any error would make the thresholds zero: keep a floor of a
        // microradian (far below any fault worth isolating).
        angle_threshold_rad: c((ANGLE_SIGMAS * sigma_a).max(1e-6)),
        rate_threshold_rad: c(rate.max(1e-6)),
        rate_scale_threshold: c(UNIT_SIGMAS * g.rate_scale_factor_ppm * 1e-6),
        inertia_total_bus_kg_m2: fsw_params::<T>(cfg).inertia_total_bus_kg_m2,
        momentum_divisor: MOMENTUM_DIVISOR,
        momentum_threshold_nms: c(MOMENTUM_THRESHOLD_NMS),
        momentum_persistence: MOMENTUM_PERSISTENCE,
        momentum_reference_time_constant_s: c(MOMENTUM_REFERENCE_TIME_CONSTANT_S),
    }
}
