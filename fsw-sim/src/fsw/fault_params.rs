//! The fault-aware controller's parameters from the configuration: the attitude law's,
//! the strut monitor's (`fdi_params`) and the reconfiguration table, computed on the
//! ground from the linear models (`analysis::mechanism`).
//!
//! Mechanism hold: every fractured strut that leaves a mechanism gets the PD
//! `tau = -(kp (l - l0) + kd r . (w_up - w_bus))` along its torque direction `b` with
//!
//! ```text
//!   kp = w_m^2 / (g_q s),   kd = 2 zeta_m w_m / (g_q |phi_r|),   w_m = 2 pi MECHANISM_HOLD_HZ
//! ```
//!
//! so the mechanism's `q'' = g_q tau` closes at `w_m` with damping `zeta_m`. 0.5 Hz: six
//! times the attitude loop's bandwidth (the two loops do not fight) and nine times below
//! the first platform mode and the 100 Hz hold (the hold's delay costs 1 deg of phase).

use anyhow::Context;
use nalgebra::{RealField, Vector3};
use vip_fsw::consts::MAX_STRUTS;
use vip_fsw::{FaultAwareParams, FractureGains, ReconfigTable};
use vip_model::{StrutModel, VipConfig};

use crate::analysis::mechanism::mechanism;
use crate::fsw::cmg_fdi_params::cmg_fdi_params;
use crate::fsw::fdi_params::fdi_params;
use crate::fsw::fsw_params::fsw_params;
use crate::fsw::gyro_fdi_params::gyro_fdi_params;

/// Bandwidth of the mechanism hold, Hz.
pub const MECHANISM_HOLD_HZ: f64 = 0.5;
/// Damping ratio of the mechanism hold.
pub const MECHANISM_HOLD_DAMPING: f64 = 0.7;
/// Integral gain of the lost-axis correction, 1/s: a 10 s time constant, five times
/// slower than the 0.5 Hz hold it sets (the hold then tracks it as a constant).
pub const LOST_AXIS_INTEGRAL_PER_S: f64 = 0.1;
/// Share of the stroke the hold may use to correct the lost axis.
pub const RESERVOIR_FRACTION: f64 = 0.5;
/// Largest torque the hold may ask, N m (a 1 cm stroke at the hold's stiffness needs
/// about 0.1 N m; the CMGs deliver tens).
pub const HOLD_TORQUE_LIMIT_NM: f64 = 1.0;

fn v3<T: RealField + Copy>(a: [f64; 3]) -> Vector3<T> {
    Vector3::new(nalgebra::convert(a[0]), nalgebra::convert(a[1]), nalgebra::convert(a[2]))
}

/// The reconfiguration table of `cfg` (every single fracture, massless-strut linear
/// models: the struts' mass moves the mechanism by under 1 %).
pub fn reconfig_table<T: RealField + Copy>(cfg: &VipConfig) -> anyhow::Result<ReconfigTable<T>> {
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    let mut t = ReconfigTable::<T> {
        n_struts: u8::try_from(cfg.n_struts())?,
        hold_torque_limit_nm: c(HOLD_TORQUE_LIMIT_NM),
        ..ReconfigTable::default()
    };
    let w = 2.0 * std::f64::consts::PI * MECHANISM_HOLD_HZ;
    for (i, s) in cfg.struts.iter().enumerate().take(MAX_STRUTS) {
        t.natural_length_m[i] = c(cfg.natural_length_m(s));
        if let Some(m) = mechanism(cfg, StrutModel::Massless, s.id)? {
            t.fractured[i] = FractureGains {
                has_mechanism: true,
                torque_dir: v3(m.torque_dir),
                lost_axis: v3(m.lost_axis),
                rotation_dir: v3(m.rotation_dir),
                kp_nm_per_m: c(w * w / (m.q_accel_per_nm * m.length_per_q)),
                kd_nms_per_rad: c(2.0 * MECHANISM_HOLD_DAMPING * w / (m.q_accel_per_nm * m.rotation_per_q)),
                // c_R . dtheta + c_q dq = 0 with |c_R| = 1 along u: dq = -dtheta_u / c_q. To
                // take out an error e_u the bus must turn by -e_u: dq = e_u / c_q, dl = s dq.
                stretch_per_lost_rad_m: c(m.length_per_q / m.conserved_q),
                reservoir_m: c(RESERVOIR_FRACTION * s.params.stroke_limit_m),
                lost_axis_integral_per_s: c(LOST_AXIS_INTEGRAL_PER_S),
            };
        }
    }
    t.validate().context("the reconfiguration table")?;
    Ok(t)
}

/// The mode manager's bounds for `cfg` (`vip_fsw::modes`): the defaults, with safe
/// mode's momentum limit at two rotors' momentum (the reference pyramid's envelope
/// reaches 3.15 rotors along the bus x and y axes, 3.27 along z).
pub fn mode_params<T: RealField + Copy>(cfg: &VipConfig) -> vip_fsw::ModeParams<T> {
    let h0 = cfg.cmg.rotor_momentum_nms;
    vip_fsw::ModeParams { momentum_limit_nms: nalgebra::convert(2.0 * h0), ..vip_fsw::ModeParams::default() }
}

/// The fault-aware controller's parameters; `dither_amplitude_n` 0 turns the dither off.
pub fn fault_aware_params<T: RealField + Copy>(cfg: &VipConfig, dither_amplitude_n: f64) -> anyhow::Result<FaultAwareParams<T>> {
    Ok(FaultAwareParams {
        base: fsw_params(cfg),
        fdi: fdi_params(cfg, dither_amplitude_n),
        table: reconfig_table(cfg)?,
        dither: dither_amplitude_n > 0.0,
        gyro: gyro_fdi_params(cfg),
        cmg_fdi: cmg_fdi_params(cfg),
        modes: mode_params(cfg),
    })
}
