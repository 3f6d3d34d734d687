//! The configuration into the flight software's parameters: what the host (or a
//! flight project's build) computes once and hands to `vip_fsw`.

use nalgebra::{Matrix3, RealField, Vector3};
use vip_fsw::consts::{SUGGESTED_ESTIMATOR_TIME_CONSTANT_S, SUGGESTED_SR_LAMBDA0, SUGGESTED_SR_MU};
use vip_fsw::{CmgParams, FswParams};
use vip_model::VipConfig;

/// Total inertia about the system centre of mass at the reference pose, bus frame:
/// bus and up platform system, each with its parallel-axis term, kg m^2.
pub fn total_inertia_kg_m2(cfg: &VipConfig) -> Matrix3<f64> {
    let (mb, mu) = (cfg.bus.mass_kg, cfg.up.body.mass_kg);
    let r_up = cfg.up.position_bus_m;
    let com = r_up * (mu / (mb + mu));
    let steiner = |m: f64, d: Vector3<f64>| (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m;
    cfg.bus.inertia_kg_m2 + steiner(mb, -com) + cfg.up.body.inertia_kg_m2 + steiner(mu, r_up - com)
}

/// The flight software's parameters for `cfg`, in the float type `T`. The monitor
/// (base) rate is the configured FDI rate; estimator and steering tuning take the
/// flight software's suggested values.
pub fn fsw_params<T: RealField + Copy>(cfg: &VipConfig) -> FswParams<T> {
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    let v = |x: Vector3<f64>| x.map(c);
    FswParams {
        inertia_total_bus_kg_m2: total_inertia_kg_m2(cfg).map(c),
        bandwidth_hz: c(cfg.controller.bandwidth_hz),
        damping_ratio: c(cfg.controller.damping_ratio),
        rate_hz: c(cfg.controller.rate_hz),
        base_rate_hz: c(cfg.controller.fdi_rate_hz),
        star_tracker_rate_hz: c(cfg.sensors.star_tracker_rate_hz),
        estimator_time_constant_s: c(SUGGESTED_ESTIMATOR_TIME_CONSTANT_S),
        cmg: CmgParams {
            gimbal_axes_up: cfg.cmg.cmgs.map(|g| v(g.gimbal_axis)),
            spin_axes_at_zero_up: cfg.cmg.cmgs.map(|g| v(g.spin_axis_at_zero)),
            rotor_momentum_nms: c(cfg.cmg.rotor_momentum_nms),
            gimbal_rate_limit_rad_s: c(cfg.cmg.gimbal_rate_limit_rad_s),
            sr_lambda0: c(SUGGESTED_SR_LAMBDA0),
            sr_mu: c(SUGGESTED_SR_MU),
        },
    }
}
