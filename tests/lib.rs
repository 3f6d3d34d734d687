//! Shared helpers of the workspace's validation (`val_*`) and regression tests.

use std::path::{Path, PathBuf};

use nalgebra::{RealField, UnitQuaternion, Vector3};
use vip_model::{PlantState, VipConfig};

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

/// Loads a configuration shipped in `config/`.
pub fn load(name: &str) -> VipConfig {
    let path = workspace_root().join("config").join(name);
    match fsw_sim::input::config::load_config(&path) {
        Ok(c) => c,
        Err(e) => panic!("{}: {e}", path.display()),
    }
}

/// The six-strut reference configuration.
pub fn reference() -> VipConfig {
    load("vip-reference.toml")
}

/// The eight-strut configuration.
pub fn octostrut() -> VipConfig {
    load("vip-octostrut.toml")
}

/// `cfg` with no damping, no joint friction (a conservative system).
pub fn without_dissipation(mut cfg: VipConfig) -> VipConfig {
    for s in cfg.struts.iter_mut() {
        s.params.damping_n_s_m = 0.0;
        s.params.spherical_joint_friction_nms = 0.0;
        s.params.universal_joint_friction_nms = 0.0;
        s.params.end_stop_damping_n_s_m = 0.0;
    }
    cfg
}

/// The reference state with the up platform displaced by 1 mm and turned by 1 mrad,
/// both along the unit diagonal (every mode excited).
pub fn disturbed(reference: &PlantState) -> PlantState {
    let mut s = *reference;
    let diag = Vector3::new(1.0, 1.0, 1.0).normalize();
    s.up.position_m += diag * 1e-3;
    s.up.attitude = (s.up.unit_attitude() * UnitQuaternion::from_scaled_axis(diag * 1e-3)).into_inner();
    s
}

/// Fills the strut samples of `frame` for struts stretched by `stretch(j)` m from their
/// natural lengths `l0`, stiffness `k` (N/m), each carrying what the force law gives with
/// its actuator force `u[j]` acting (tension positive, `k x - u`; the damper left out),
/// except strut index `fractured`, whose load cell reads only its noise (a fracture).
pub fn fill_struts<T: RealField + Copy>(
    frame: &mut vip_fsw::SensorFrame<T>,
    l0: &[f64],
    k: f64,
    u: &[T],
    stretch: impl Fn(usize) -> f64,
    fractured: Option<usize>,
) {
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    // Deterministic readout noise at the reference sensors' levels (1e-7 m, 0.01 N, uniform
    // here): a real sensor never repeats a reading for long, and the FDI takes a reading
    // that stays bit-identical for many ticks as a dead or frozen sensor.
    let tick = frame.tick;
    let noise = |j: usize, salt: u64| ((tick.wrapping_mul(7919).wrapping_add(j as u64 * 104_729 + salt)) % 1000) as f64 / 1000.0 - 0.5;
    for (j, (l0, u)) in l0.iter().zip(u).enumerate() {
        let x = stretch(j);
        frame.strut_length_m[j] = c(l0 + x + 2e-7 * noise(j, 0));
        let f = if fractured == Some(j) { 0.0 } else { k * x };
        frame.strut_force_n[j] = c(f + 0.02 * noise(j, 500_009)) - if fractured == Some(j) { T::zero() } else { *u };
    }
}

/// `sensors` with every error term beyond the white noise off: the star tracker's
/// about-boresight noise equal to its cross-boresight noise, no latency, slow error or
/// outliers; the gyros' white angle random walk only; the strut and gimbal sensors'
/// biases, scale factors, steps and bandwidths off.
pub fn white_only(mut sensors: vip_model::config::SensorConfig) -> vip_model::config::SensorConfig {
    let m = &mut sensors.models;
    let st = &mut m.star_tracker;
    st.about_boresight_noise_arcsec = sensors.star_tracker_noise_arcsec;
    st.latency_s = 0.0;
    st.spatial_error_arcsec = 0.0;
    st.outlier_probability = 0.0;
    let g = &mut m.gyro;
    g.bias_instability_rad_s = 0.0;
    g.rate_random_walk = 0.0;
    g.bias_rad_s = 0.0;
    g.scale_factor_ppm = 0.0;
    g.misalignment_rad = 0.0;
    g.quantisation_rad = 0.0;
    g.range_rad_s = f64::MAX;
    m.strut = vip_model::sensors::StrutSensorParams {
        length_bias_m: 0.0,
        length_scale_factor_ppm: 0.0,
        length_quantisation_m: 0.0,
        length_bandwidth_hz: 0.0,
        force_bias_n: 0.0,
        force_scale_factor_ppm: 0.0,
        force_quantisation_n: 0.0,
        force_bandwidth_hz: 0.0,
    };
    m.gimbal = vip_model::sensors::GimbalSensorParams {
        angle_noise_rad: 0.0,
        angle_bias_rad: 0.0,
        angle_quantisation_rad: 0.0,
        rate_noise_rad_s: 0.0,
        rate_bias_rad_s: 0.0,
        rate_scale_factor_ppm: 0.0,
    };
    sensors
}
