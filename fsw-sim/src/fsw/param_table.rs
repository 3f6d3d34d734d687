//! The fault-aware controller's parameters as Rust source, for an onboard build that
//! has no configuration reader: `fsw-sim param-table CONFIG` computes
//! [`fault_aware_params::<f32>`](crate::fsw::fault_params::fault_aware_params) on the host
//! and writes a function `pub fn params() -> vip_fsw::FaultAwareParams<f32>` that
//! builds the same struct from literals.
//!
//! Every `f32` is printed with `{:?}`, the shortest decimal that parses back to the
//! same bits (Rust's float literals are correctly rounded), so the firmware's table
//! equals the host's bit for bit. The layout is the one rustfmt gives the file with
//! the workspace's settings (`max_width = 140`, `use_small_heuristics = "Max"`): a
//! literal stays on one line when it fits, otherwise each element goes on its own
//! line. The header names the configuration file and its FNV-1a 64 hash, and the
//! command that regenerates the file; `tests/param_table.rs` checks the committed
//! firmware table against the generator.
//!
//! Every struct is destructured without `..`, so a field added to the flight
//! software's parameters fails this build rather than the firmware's.

use std::fmt::Write as _;

use anyhow::{Context, bail};
use nalgebra::{Matrix3, Vector3};
use vip_fsw::fdi::{DitherParams, IsolationParams, PreloadParams, StrutFdiParams};
use vip_fsw::{
    CmgFdiParams, CmgParams, EstimatorLimits, FaultAwareParams, FdiParams, FractureGains, FswParams, GyroFdiParams, ModeParams,
    ReconfigTable,
};

use crate::fsw::fault_params::fault_aware_params;
use crate::input::config::parse_config;
use vip_model::config::VipConfig;

/// Line width the generated file is laid out for (the workspace's rustfmt `max_width`).
pub const MAX_WIDTH: usize = 140;
const INDENT: usize = 4;

/// What the generated file says about where it came from.
#[derive(Debug, Clone, Copy)]
pub struct TableSource<'a> {
    /// The configuration file as the header names it (a path relative to the
    /// workspace root, with `/`).
    pub config_name: &'a str,
    /// The configuration file's text (hashed and parsed).
    pub config_text: &'a str,
    /// Dither amplitude of the strut monitor, N (0: off).
    pub dither_amplitude_n: f64,
    /// Where the file is written, as the regeneration command names it (`None`:
    /// standard output).
    pub out_name: Option<&'a str>,
}

/// FNV-1a 64 of the configuration file's bytes (the hash the header records).
pub fn config_hash(text: &str) -> u64 {
    vip_msgs::fnv1a64(vip_msgs::FNV_OFFSET, text.as_bytes())
}

/// The generated Rust source for `src` (parsed, converted to `f32`, printed).
pub fn param_table(src: &TableSource<'_>) -> anyhow::Result<String> {
    if !src.dither_amplitude_n.is_finite() || src.dither_amplitude_n < 0.0 {
        bail!("--dither {}: the dither amplitude must be finite and not negative (N)", src.dither_amplitude_n);
    }
    let cfg = parse_config(src.config_text, src.config_name)?;
    let mut out = String::new();
    header(&mut out, src);
    out.push_str(&table_code(&cfg, src.dither_amplitude_n)?);
    Ok(out)
}

/// The hash a processor-in-the-loop board's parameter table must have to run `cfg` with
/// dither `dither_amplitude_n` (`vip_msgs::serial::params_table_hash` of the table this
/// module would generate: the code without the header).
pub fn params_hash(cfg: &VipConfig, dither_amplitude_n: f64) -> anyhow::Result<u64> {
    Ok(vip_msgs::serial::params_table_hash(table_code(cfg, dither_amplitude_n)?.as_bytes()))
}

/// The generated file after its `//!` header: a blank line, the imports, `params()`.
fn table_code(cfg: &VipConfig, dither_amplitude_n: f64) -> anyhow::Result<String> {
    let params = fault_aware_params::<f32>(cfg, dither_amplitude_n).context("fault-aware parameters")?;
    let body = fault_aware(&params)?;
    let mut out = String::from("\n");
    out.push_str("use nalgebra::{Matrix3, Vector3};\n");
    out.push_str("use vip_fsw::fdi::{DitherParams, IsolationParams, PreloadParams, StrutFdiParams};\n");
    out.push_str(
        "use vip_fsw::{\n    CmgFdiParams, CmgParams, EstimatorLimits, FaultAwareParams, FdiParams, FractureGains, FswParams, GyroFdiParams, ModeParams,\n    ReconfigTable,\n};\n\n",
    );
    out.push_str("/// The fault-aware controller's parameters (see the module header for their source).\n");
    out.push_str("pub fn params() -> FaultAwareParams<f32> {\n");
    body.write(&mut out, INDENT, "", "");
    out.push_str("}\n");
    Ok(out)
}

fn header(out: &mut String, src: &TableSource<'_>) {
    let hash = config_hash(src.config_text);
    let dither = src.dither_amplitude_n;
    // `write!` into a String cannot fail.
    let _ = writeln!(out, "//! Parameters of the fault-aware flight software, generated on the host. Do not edit.");
    let _ = writeln!(out, "//!");
    let _ = writeln!(out, "//! Source: `{}` (FNV-1a 64 of the file: `{hash:#018x}`),", src.config_name);
    let _ = writeln!(out, "//! strut-monitor dither amplitude {dither:?} N. Regenerate from the workspace root with");
    let _ = writeln!(out, "//!");
    let _ = writeln!(out, "//! ```text");
    let out_arg = src.out_name.map(|o| format!(" --out {o}")).unwrap_or_default();
    let _ = writeln!(out, "//! cargo run --release -p fsw-sim -- param-table {} --dither {dither:?}{out_arg}", src.config_name);
    let _ = writeln!(out, "//! ```");
    let _ = writeln!(out, "//!");
    let _ = writeln!(out, "//! Every `f32` is the shortest decimal of the host's value and parses back to its bits;");
    let _ = writeln!(out, "//! `tests/param_table.rs` checks this file against the generator and the host's parameters.");
}

/// A piece of an expression: a literal, a struct literal, a call or an array.
enum Expr {
    Lit(String),
    Struct(&'static str, Vec<(&'static str, Expr)>),
    Call(&'static str, Vec<Expr>),
    Array(Vec<Expr>),
}

impl Expr {
    /// The expression on one line.
    fn flat(&self) -> String {
        match self {
            Expr::Lit(s) => s.clone(),
            Expr::Struct(name, fields) => {
                let inner: Vec<String> = fields.iter().map(|(k, v)| format!("{k}: {}", v.flat())).collect();
                format!("{name} {{ {} }}", inner.join(", "))
            }
            Expr::Call(name, args) => format!("{name}({})", args.iter().map(Expr::flat).collect::<Vec<_>>().join(", ")),
            Expr::Array(items) => format!("[{}]", items.iter().map(Expr::flat).collect::<Vec<_>>().join(", ")),
        }
    }

    /// Writes `prefix` + the expression + `suffix` at `indent`, on one line if it fits,
    /// else with one element a line.
    fn write(&self, out: &mut String, indent: usize, prefix: &str, suffix: &str) {
        let pad = " ".repeat(indent);
        let flat = self.flat();
        if matches!(self, Expr::Lit(_)) || indent + prefix.len() + flat.len() + suffix.len() <= MAX_WIDTH {
            let _ = writeln!(out, "{pad}{prefix}{flat}{suffix}");
            return;
        }
        match self {
            Expr::Lit(_) => {}
            Expr::Struct(name, fields) => {
                let _ = writeln!(out, "{pad}{prefix}{name} {{");
                for (k, v) in fields {
                    v.write(out, indent + INDENT, &format!("{k}: "), ",");
                }
                let _ = writeln!(out, "{pad}}}{suffix}");
            }
            Expr::Call(name, args) => {
                let _ = writeln!(out, "{pad}{prefix}{name}(");
                for a in args {
                    a.write(out, indent + INDENT, "", ",");
                }
                let _ = writeln!(out, "{pad}){suffix}");
            }
            Expr::Array(items) => {
                let _ = writeln!(out, "{pad}{prefix}[");
                for a in items {
                    a.write(out, indent + INDENT, "", ",");
                }
                let _ = writeln!(out, "{pad}]{suffix}");
            }
        }
    }
}

/// An `f32` literal that parses back to the same bits.
fn f(x: f32) -> anyhow::Result<Expr> {
    if !x.is_finite() {
        bail!("a parameter is not finite ({x}): the table holds only finite values");
    }
    let s = format!("{x:?}");
    debug_assert_eq!(s.parse::<f32>().map(f32::to_bits), Ok(x.to_bits()));
    Ok(Expr::Lit(s))
}

fn lit(x: impl std::fmt::Display) -> Expr {
    Expr::Lit(x.to_string())
}

fn v3(v: &Vector3<f32>) -> anyhow::Result<Expr> {
    Ok(Expr::Call("Vector3::new", vec![f(v.x)?, f(v.y)?, f(v.z)?]))
}

fn m3(m: &Matrix3<f32>) -> anyhow::Result<Expr> {
    // `Matrix3::new` takes its entries row by row.
    let mut args = Vec::with_capacity(9);
    for r in 0..3 {
        for c in 0..3 {
            args.push(f(m[(r, c)])?);
        }
    }
    Ok(Expr::Call("Matrix3::new", args))
}

fn array<T>(items: &[T], each: impl Fn(&T) -> anyhow::Result<Expr>) -> anyhow::Result<Expr> {
    Ok(Expr::Array(items.iter().map(each).collect::<anyhow::Result<_>>()?))
}

fn fault_aware(p: &FaultAwareParams<f32>) -> anyhow::Result<Expr> {
    let FaultAwareParams { base, fdi, table, dither, gyro, cmg_fdi, modes } = p;
    Ok(Expr::Struct(
        "FaultAwareParams",
        vec![
            ("base", fsw(base)?),
            ("fdi", fdi_params(fdi)?),
            ("table", reconfig(table)?),
            ("dither", lit(dither)),
            ("gyro", gyro_fdi(gyro)?),
            ("cmg_fdi", cmg_fdi_params(cmg_fdi)?),
            ("modes", mode_params(modes)?),
        ],
    ))
}

fn mode_params(p: &ModeParams<f32>) -> anyhow::Result<Expr> {
    let ModeParams { suspect_limit_ticks, estimator_stale_ticks, lost_axis_limit_rad, min_cmgs, momentum_limit_nms } = p;
    Ok(Expr::Struct(
        "ModeParams",
        vec![
            ("suspect_limit_ticks", lit(suspect_limit_ticks)),
            ("estimator_stale_ticks", lit(estimator_stale_ticks)),
            ("lost_axis_limit_rad", f(*lost_axis_limit_rad)?),
            ("min_cmgs", lit(min_cmgs)),
            ("momentum_limit_nms", f(*momentum_limit_nms)?),
        ],
    ))
}

fn gyro_fdi(p: &GyroFdiParams<f32>) -> anyhow::Result<Expr> {
    let GyroFdiParams {
        enabled,
        flatline_samples,
        star_repeat_samples,
        window_ticks,
        confirm_windows,
        disagree_rad_s,
        rate_fraction,
        tilt_rad_per_nm,
        arbitration_sigmas,
        arbitration_min_samples,
        arbitration_max_samples,
        rotation_per_length,
    } = p;
    Ok(Expr::Struct(
        "GyroFdiParams",
        vec![
            ("enabled", lit(enabled)),
            ("flatline_samples", lit(flatline_samples)),
            ("star_repeat_samples", lit(star_repeat_samples)),
            ("window_ticks", lit(window_ticks)),
            ("confirm_windows", lit(confirm_windows)),
            ("disagree_rad_s", f(*disagree_rad_s)?),
            ("rate_fraction", f(*rate_fraction)?),
            ("tilt_rad_per_nm", f(*tilt_rad_per_nm)?),
            ("arbitration_sigmas", f(*arbitration_sigmas)?),
            ("arbitration_min_samples", lit(arbitration_min_samples)),
            ("arbitration_max_samples", lit(arbitration_max_samples)),
            ("rotation_per_length", array(rotation_per_length, v3)?),
        ],
    ))
}

fn cmg_fdi_params(p: &CmgFdiParams<f32>) -> anyhow::Result<Expr> {
    let CmgFdiParams {
        base_period_s,
        gimbal_time_constant_s,
        window_ticks,
        persistence,
        angle_threshold_rad,
        rate_threshold_rad,
        rate_scale_threshold,
        inertia_total_bus_kg_m2,
        momentum_divisor,
        momentum_threshold_nms,
        momentum_persistence,
        momentum_reference_time_constant_s,
    } = p;
    Ok(Expr::Struct(
        "CmgFdiParams",
        vec![
            ("base_period_s", f(*base_period_s)?),
            ("gimbal_time_constant_s", f(*gimbal_time_constant_s)?),
            ("window_ticks", lit(window_ticks)),
            ("persistence", lit(persistence)),
            ("angle_threshold_rad", f(*angle_threshold_rad)?),
            ("rate_threshold_rad", f(*rate_threshold_rad)?),
            ("rate_scale_threshold", f(*rate_scale_threshold)?),
            ("inertia_total_bus_kg_m2", m3(inertia_total_bus_kg_m2)?),
            ("momentum_divisor", lit(momentum_divisor)),
            ("momentum_threshold_nms", f(*momentum_threshold_nms)?),
            ("momentum_persistence", lit(momentum_persistence)),
            ("momentum_reference_time_constant_s", f(*momentum_reference_time_constant_s)?),
        ],
    ))
}

fn fsw(p: &FswParams<f32>) -> anyhow::Result<Expr> {
    let FswParams {
        inertia_total_bus_kg_m2,
        bandwidth_hz,
        damping_ratio,
        rate_hz,
        base_rate_hz,
        star_tracker_rate_hz,
        estimator_time_constant_s,
        estimator_limits,
        cmg,
    } = p;
    let CmgParams { gimbal_axes_up, spin_axes_at_zero_up, rotor_momentum_nms, gimbal_rate_limit_rad_s, sr_lambda0, sr_mu } = cmg;
    let cmg = Expr::Struct(
        "CmgParams",
        vec![
            ("gimbal_axes_up", array(gimbal_axes_up, v3)?),
            ("spin_axes_at_zero_up", array(spin_axes_at_zero_up, v3)?),
            ("rotor_momentum_nms", f(*rotor_momentum_nms)?),
            ("gimbal_rate_limit_rad_s", f(*gimbal_rate_limit_rad_s)?),
            ("sr_lambda0", f(*sr_lambda0)?),
            ("sr_mu", f(*sr_mu)?),
        ],
    );
    Ok(Expr::Struct(
        "FswParams",
        vec![
            ("inertia_total_bus_kg_m2", m3(inertia_total_bus_kg_m2)?),
            ("bandwidth_hz", f(*bandwidth_hz)?),
            ("damping_ratio", f(*damping_ratio)?),
            ("rate_hz", f(*rate_hz)?),
            ("base_rate_hz", f(*base_rate_hz)?),
            ("star_tracker_rate_hz", f(*star_tracker_rate_hz)?),
            ("estimator_time_constant_s", f(*estimator_time_constant_s)?),
            ("estimator_limits", limits(estimator_limits)?),
            ("cmg", cmg),
        ],
    ))
}

fn limits(e: &EstimatorLimits<f32>) -> anyhow::Result<Expr> {
    let EstimatorLimits {
        gyro_rate_limit_rad_s,
        gyro_stale_limit_s,
        star_sigma_cross_rad,
        star_sigma_about_rad,
        star_boresight_bus,
        star_latency_s,
        star_gate_sigmas,
        gyro_angle_random_walk,
        gyro_bias_residual_rad_s,
        star_stale_limit_s,
    } = e;
    Ok(Expr::Struct(
        "EstimatorLimits",
        vec![
            ("gyro_rate_limit_rad_s", f(*gyro_rate_limit_rad_s)?),
            ("gyro_stale_limit_s", f(*gyro_stale_limit_s)?),
            ("star_sigma_cross_rad", f(*star_sigma_cross_rad)?),
            ("star_sigma_about_rad", f(*star_sigma_about_rad)?),
            ("star_boresight_bus", v3(star_boresight_bus)?),
            ("star_latency_s", f(*star_latency_s)?),
            ("star_gate_sigmas", f(*star_gate_sigmas)?),
            ("gyro_angle_random_walk", f(*gyro_angle_random_walk)?),
            ("gyro_bias_residual_rad_s", f(*gyro_bias_residual_rad_s)?),
            ("star_stale_limit_s", f(*star_stale_limit_s)?),
        ],
    ))
}

fn strut_fdi(s: &StrutFdiParams<f32>) -> anyhow::Result<Expr> {
    let StrutFdiParams { stiffness_n_m, damping_n_s_m, natural_length_m, stroke_limit_m, actuator_force_limit_n } = s;
    Ok(Expr::Struct(
        "StrutFdiParams",
        vec![
            ("stiffness_n_m", f(*stiffness_n_m)?),
            ("damping_n_s_m", f(*damping_n_s_m)?),
            ("natural_length_m", f(*natural_length_m)?),
            ("stroke_limit_m", f(*stroke_limit_m)?),
            ("actuator_force_limit_n", f(*actuator_force_limit_n)?),
        ],
    ))
}

fn fdi_params(p: &FdiParams<f32>) -> anyhow::Result<Expr> {
    let FdiParams {
        n_struts,
        struts,
        sample_rate_hz,
        length_noise_m,
        force_noise_n,
        scale_error,
        stiffness_tolerance,
        damping_tolerance,
        residual_window_ticks,
        isolation_window_ticks,
        debounce_ticks,
        stale_limit_ticks,
        tail_exponent,
        correlation_inflation,
        energy_threshold,
        matched_threshold,
        zero_force_threshold,
        frozen_length_threshold,
        length_range_margin_m,
        force_range_max_n,
        dither,
        preload,
        isolation,
    } = p;
    let DitherParams { amplitude_n, period_ticks } = dither;
    let PreloadParams { pattern_n, depth, period_ticks: preload_period } = preload;
    let IsolationParams {
        passive_law_threshold,
        offset_threshold,
        rotor_line_hz,
        held_line_threshold,
        held_dither_threshold,
        slow_window_ticks,
        slow_threshold,
        flatline_force_ticks,
        flatline_length_ticks,
        axes_up,
        max_inconclusive_rounds,
        platform_motion_threshold,
        spike_count,
    } = isolation;
    let preload = Expr::Struct(
        "PreloadParams",
        vec![("pattern_n", array(pattern_n, |x: &f32| f(*x))?), ("depth", f(*depth)?), ("period_ticks", lit(preload_period))],
    );
    let isolation = Expr::Struct(
        "IsolationParams",
        vec![
            ("passive_law_threshold", f(*passive_law_threshold)?),
            ("offset_threshold", f(*offset_threshold)?),
            ("rotor_line_hz", f(*rotor_line_hz)?),
            ("held_line_threshold", f(*held_line_threshold)?),
            ("held_dither_threshold", f(*held_dither_threshold)?),
            ("slow_window_ticks", lit(slow_window_ticks)),
            ("slow_threshold", f(*slow_threshold)?),
            ("flatline_force_ticks", lit(flatline_force_ticks)),
            ("flatline_length_ticks", lit(flatline_length_ticks)),
            ("axes_up", array(axes_up, |a: &[f32; 3]| array(a, |x: &f32| f(*x)))?),
            ("max_inconclusive_rounds", lit(max_inconclusive_rounds)),
            ("platform_motion_threshold", f(*platform_motion_threshold)?),
            ("spike_count", lit(spike_count)),
        ],
    );
    Ok(Expr::Struct(
        "FdiParams",
        vec![
            ("n_struts", lit(n_struts)),
            ("struts", array(struts, strut_fdi)?),
            ("sample_rate_hz", f(*sample_rate_hz)?),
            ("length_noise_m", f(*length_noise_m)?),
            ("force_noise_n", f(*force_noise_n)?),
            ("scale_error", f(*scale_error)?),
            ("stiffness_tolerance", f(*stiffness_tolerance)?),
            ("damping_tolerance", f(*damping_tolerance)?),
            ("residual_window_ticks", lit(residual_window_ticks)),
            ("isolation_window_ticks", lit(isolation_window_ticks)),
            ("debounce_ticks", lit(debounce_ticks)),
            ("stale_limit_ticks", lit(stale_limit_ticks)),
            ("tail_exponent", f(*tail_exponent)?),
            ("correlation_inflation", f(*correlation_inflation)?),
            ("energy_threshold", f(*energy_threshold)?),
            ("matched_threshold", f(*matched_threshold)?),
            ("zero_force_threshold", f(*zero_force_threshold)?),
            ("frozen_length_threshold", f(*frozen_length_threshold)?),
            ("length_range_margin_m", f(*length_range_margin_m)?),
            ("force_range_max_n", f(*force_range_max_n)?),
            ("dither", Expr::Struct("DitherParams", vec![("amplitude_n", f(*amplitude_n)?), ("period_ticks", lit(period_ticks))])),
            ("preload", preload),
            ("isolation", isolation),
        ],
    ))
}

fn fracture(g: &FractureGains<f32>) -> anyhow::Result<Expr> {
    let FractureGains {
        has_mechanism,
        torque_dir,
        lost_axis,
        rotation_dir,
        kp_nm_per_m,
        kd_nms_per_rad,
        stretch_per_lost_rad_m,
        reservoir_m,
        lost_axis_integral_per_s,
    } = g;
    Ok(Expr::Struct(
        "FractureGains",
        vec![
            ("has_mechanism", lit(has_mechanism)),
            ("torque_dir", v3(torque_dir)?),
            ("lost_axis", v3(lost_axis)?),
            ("rotation_dir", v3(rotation_dir)?),
            ("kp_nm_per_m", f(*kp_nm_per_m)?),
            ("kd_nms_per_rad", f(*kd_nms_per_rad)?),
            ("stretch_per_lost_rad_m", f(*stretch_per_lost_rad_m)?),
            ("reservoir_m", f(*reservoir_m)?),
            ("lost_axis_integral_per_s", f(*lost_axis_integral_per_s)?),
        ],
    ))
}

fn reconfig(t: &ReconfigTable<f32>) -> anyhow::Result<Expr> {
    let ReconfigTable { n_struts, natural_length_m, fractured, hold_torque_limit_nm } = t;
    Ok(Expr::Struct(
        "ReconfigTable",
        vec![
            ("n_struts", lit(n_struts)),
            ("natural_length_m", array(natural_length_m, |x| f(*x))?),
            ("fractured", array(fractured, fracture)?),
            ("hold_torque_limit_nm", f(*hold_torque_limit_nm)?),
        ],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn literals_round_trip_and_refuse_non_finite() {
        for x in [0.1f32, 1.0e-7, -0.0, f32::MIN_POSITIVE, 0.920_000_1, 1.0e30, f32::EPSILON] {
            let Ok(Expr::Lit(s)) = f(x) else { panic!("{x}") };
            assert_eq!(s.parse::<f32>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
        assert!(f(f32::NAN).is_err());
        assert!(f(f32::INFINITY).is_err());
    }

    #[test]
    fn layout_breaks_only_what_does_not_fit() {
        let short = Expr::Call("Vector3::new", vec![lit("1.0"), lit("0.0"), lit("0.0")]);
        let mut out = String::new();
        short.write(&mut out, 4, "a: ", ",");
        assert_eq!(out, "    a: Vector3::new(1.0, 0.0, 0.0),\n");
        let long = Expr::Array((0..20).map(|_| Expr::Call("Vector3::new", vec![lit("1.0"), lit("0.0"), lit("0.0")])).collect());
        let mut out = String::new();
        long.write(&mut out, 0, "", "");
        assert_eq!(out.lines().count(), 22);
        assert!(out.lines().all(|l| l.len() <= MAX_WIDTH));
    }
}
