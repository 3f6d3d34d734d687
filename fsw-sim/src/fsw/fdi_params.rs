//! The configuration into the strut FDI's parameters, and the host-side decoder of the
//! flight software's events (the onboard build sends numbers; text is made here).

use std::fmt;

use nalgebra::RealField;
use nalgebra::Vector3;
use vip_fsw::consts::MAX_STRUTS;
use vip_fsw::events::{Event, EventCode, NO_STRUT};
use vip_fsw::fdi::{DitherParams, FaultKind, FdiParams, SensorFaultKind, StrutFdiParams};
use vip_fsw::{CmgFinding, EstimateStatus, Opcode, Reject, SafeCause, SensorFinding, SensorRef};
use vip_model::VipConfig;

/// Suggested dither amplitude, N: large enough that a failed strut's residual clears
/// the energy threshold within two samples (`A^2 / 2 >> 208 sigma_r^2 / W`, i.e.
/// `A >> 0.05 N`), small against the actuator limit (1000 N) and the bus jitter budget
/// (see `docs/fdi.md`).
pub const SUGGESTED_DITHER_AMPLITUDE_N: f64 = 0.5;
/// Suggested dither period, base ticks (250 Hz at 1 kHz).
pub const SUGGESTED_DITHER_PERIOD_TICKS: u32 = 4;
/// Suggested mean preload of a strut, N: the force its spring carries when the preload
/// is on, 30 load-cell sigmas, so an actuator loss (the spring's force appears on the
/// load cell) tells itself from a fracture (no force, the spring's deflection stays)
/// within the isolation window; 0.03 % of the actuator limit; the static heave it
/// makes, 3 micrometres, is 0.03 % of the stroke (see `docs/fdi.md`).
pub const SUGGESTED_PRELOAD_N: f64 = 0.3;
/// Modulation depth of the preload: the spring's force swings between 0.5 and 1.5 of
/// the mean, never through zero, enough for the slow regression to tell a stiffness
/// loss (residual moves with the spring's force) from an offset (it does not).
pub const SUGGESTED_PRELOAD_DEPTH: f64 = 0.5;
/// Modulation period, base ticks (1 Hz at 1 kHz: below the platform's modes, 4.5 Hz and
/// up, so the platform follows quasi-statically and the bus feels nothing but the
/// platform's small inertial reaction).
pub const SUGGESTED_PRELOAD_PERIOD_TICKS: u32 = 1000;

/// Exact repeats of a healthy sensor's reading within which the flatline test must not
/// fire on any of the `2 n` strut sensors in an hour at rate `rate_hz`, given its noise
/// `sigma` and the step it is read with `q` (the larger of its quantum and the float
/// type's resolution at the reading's size): two successive readings of a sensor whose
/// noise spans many steps coincide with probability about `q / (sigma sqrt(4 pi))`
/// (the difference of two readings is normal with deviation `sqrt 2 sigma`), so `R`
/// repeats in a row are `p^R`; `R` is the least with `2 n rate 3600 p^R < 1e-3`. 0 (test
/// off) when `p` is not small (a sensor that rarely changes cannot show a flatline).
pub fn flatline_ticks(sigma: f64, step: f64, n_struts: usize, rate_hz: f64) -> u32 {
    let p = step / (sigma * (4.0 * std::f64::consts::PI).sqrt());
    if !(p > 0.0 && p < 0.5) {
        return 0;
    }
    let per_hour = 2.0 * n_struts as f64 * rate_hz * 3600.0;
    let r = ((1e-3 / per_hour).ln() / p.ln()).ceil();
    if r.is_finite() && r > 0.0 { r.min(1000.0) as u32 } else { 0 }
}

/// The strut sensors' 1-sigma errors as the FDI's white-noise model takes them, from the
/// configured error models (`vip_model::sensors::struts`): `(sigma_l, sigma_f)`, m and N.
///
/// ```text
///   sigma_l^2 = n_l^2 + q_l^2 / 12
///   sigma_f^2 = n_f^2 + q_f^2 / 12 + b_f^2 + (k_max b_l)^2
/// ```
///
/// `n` the white noise, `q` the steps (uniform rounding error), `b` the biases' 1-sigma.
/// A constant bias is not white, but in the residual `r = f - k (l_bar - l0) - ...` it
/// adds `b_f - k b_l` to every sample; counting its variance in `sigma_f` keeps the
/// energy statistic's mean at `W` (its variance at most the chi-square's), and a
/// fractured strut's load cell, which reads `b_f + n_f`, still passes the zero-force
/// test. The length bias does not enter `sigma_l`: the frozen-length test removes the
/// mean. Scale-factor errors grow with the force and are counted per sample instead
/// ([`scale_error_bound`]). With the errors off (`sensor_noise = false`) the FDI keeps
/// these thresholds.
pub fn strut_sensor_sigmas(cfg: &VipConfig) -> (f64, f64) {
    let s = &cfg.sensors;
    let m = &s.models.strut;
    let k_max = cfg.struts.iter().map(|t| t.params.stiffness_n_m).fold(0.0, f64::max);
    let sl = (s.strut_length_noise_m.powi(2) + m.length_quantisation_m.powi(2) / 12.0).sqrt();
    let sf = (s.strut_force_noise_n.powi(2)
        + m.force_quantisation_n.powi(2) / 12.0
        + m.force_bias_n.powi(2)
        + (k_max * m.length_bias_m).powi(2))
    .sqrt();
    (sl, sf)
}

/// The bound on the strut sensors' scale-factor error the FDI allows for, a fraction of
/// the measured force: three times the RSS of the load cell's and the encoder's
/// configured 1-sigma (a unit's realisation lies within it with 99.7 % probability; the
/// encoder's error on the stroke acts on the elastic force `k (l - l0)`, which is most of
/// the measured force). Reference: `3 sqrt(1000^2 + 500^2) ppm = 0.34 %`: at the 81 N a
/// 3 deg slew puts on a strut, 0.27 N, 26 residual sigmas.
pub fn scale_error_bound(cfg: &VipConfig) -> f64 {
    let m = &cfg.sensors.models.strut;
    3.0 * 1e-6 * m.force_scale_factor_ppm.hypot(m.length_scale_factor_ppm)
}

/// The relative tolerance of every strut's stiffness and damping the FDI's thresholds
/// allow for (`FdiParams::stiffness_tolerance`, `damping_tolerance`): 10 %, two sigmas
/// of the shipped campaigns' stiffness dispersion (5 %) and one of their damping's (10 %).
/// It is a variance, not a hard bound: a law off by `e` times the tolerance makes a
/// residual sample's energy term at most about `e^2`, so the energy threshold
/// (`E_thr / W = 17`) holds to some 4 tolerances when the law's error dominates.
pub const STRUT_MODEL_TOLERANCE: f64 = 0.1;

/// The FDI parameters for `cfg` in the float type `T`: per-strut law from the
/// configuration, noise from the strut sensors' error models ([`strut_sensor_sigmas`]),
/// the scale-factor bound ([`scale_error_bound`]), the model tolerance
/// ([`STRUT_MODEL_TOLERANCE`]), the strut sensor rate as the sample
/// rate, suggested windows and derived thresholds ([`FdiParams::suggested`]), and a dither of `dither_amplitude_n` (0: none) at the
/// suggested period.
pub fn fdi_params<T: RealField + Copy>(cfg: &VipConfig, dither_amplitude_n: f64) -> FdiParams<T> {
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    let mut struts = [StrutFdiParams::<T>::default(); MAX_STRUTS];
    for (slot, s) in struts.iter_mut().zip(cfg.struts.iter()) {
        *slot = StrutFdiParams {
            stiffness_n_m: c(s.params.stiffness_n_m),
            damping_n_s_m: c(s.params.damping_n_s_m),
            natural_length_m: c(cfg.natural_length_m(s)),
            stroke_limit_m: c(s.params.stroke_limit_m),
            actuator_force_limit_n: c(s.params.actuator_force_limit_n),
        };
    }
    let n = u8::try_from(cfg.n_struts()).unwrap_or(u8::MAX);
    let (sigma_l, sigma_f) = strut_sensor_sigmas(cfg);
    let mut p = FdiParams::suggested(n, struts, c(cfg.sensors.strut_sensor_rate_hz), c(sigma_l), c(sigma_f));
    p.scale_error = c(scale_error_bound(cfg));
    p.stiffness_tolerance = c(STRUT_MODEL_TOLERANCE);
    p.damping_tolerance = c(STRUT_MODEL_TOLERANCE);
    p.dither = DitherParams { amplitude_n: c(dither_amplitude_n), period_ticks: SUGGESTED_DITHER_PERIOD_TICKS };
    // The preload goes with the dither: both are the monitor's excitation.
    let axes: Vec<Vector3<f64>> = cfg.struts.iter().map(|s| (cfg.up.position_bus_m + s.p_up_m - s.q_bus_m).normalize()).collect();
    let (k_mean, nz_mean) = (
        cfg.struts.iter().map(|s| s.params.stiffness_n_m).sum::<f64>() / cfg.struts.len().max(1) as f64,
        axes.iter().map(|a| a.z).sum::<f64>() / axes.len().max(1) as f64,
    );
    let heave_m = if dither_amplitude_n > 0.0 && k_mean > 0.0 && nz_mean > 0.0 { SUGGESTED_PRELOAD_N / (k_mean * nz_mean) } else { 0.0 };
    for ((slot, s), a) in p.preload.pattern_n.iter_mut().zip(cfg.struts.iter()).zip(axes.iter()) {
        // A rigid heave `delta_0` stretches strut i by `n_i . z delta_0`: its own spring
        // carries the preload, so a healthy platform's load cells read no static force
        // (also on the eight-strut platform: the pattern is one of the platform's motions).
        *slot = c(s.params.stiffness_n_m * a.z * heave_m);
    }
    p.preload.depth = c(SUGGESTED_PRELOAD_DEPTH);
    p.preload.period_ticks = SUGGESTED_PRELOAD_PERIOD_TICKS;
    for (slot, a) in p.isolation.axes_up.iter_mut().zip(axes.iter()) {
        *slot = [c(a.x), c(a.y), c(a.z)];
    }
    // The rotors' mean speed: their imbalance is the line a held strut's load cell
    // carries (a few rpm apart, they stay in phase over the signature's 8 ms).
    let rpm = cfg.cmg.cmgs.iter().map(|g| g.rotor_speed_rpm).sum::<f64>() / cfg.cmg.cmgs.len().max(1) as f64;
    let line_hz = rpm / 60.0;
    p.isolation.rotor_line_hz = c(if line_hz > 0.0 && 2.0 * line_hz < cfg.sensors.strut_sensor_rate_hz { line_hz } else { 0.0 });
    let m = &cfg.sensors.models.strut;
    // The float type's relative resolution (f32: 1.2e-7, f64: 2.2e-16).
    let eps = if T::default_epsilon() > nalgebra::convert::<f64, T>(1e-10) { f64::from(f32::EPSILON) } else { f64::EPSILON };
    let l0_max = cfg.struts.iter().map(|s| cfg.natural_length_m(s)).fold(0.0, f64::max);
    let rate = cfg.sensors.strut_sensor_rate_hz;
    let n = cfg.n_struts();
    // The load cell reads about zero, where the float type resolves far below its step.
    p.isolation.flatline_force_ticks = flatline_ticks(cfg.sensors.strut_force_noise_n, m.force_quantisation_n, n, rate);
    p.isolation.flatline_length_ticks =
        flatline_ticks(cfg.sensors.strut_length_noise_m, m.length_quantisation_m.max(eps * l0_max), n, rate);
    p
}

/// The name a sensor has in scenario files (`vip_model::sensors::SensorId`): `bus-gyro`,
/// `load-cell-3`, `gimbal-rate-2`, ...
pub fn sensor_name(s: SensorRef) -> String {
    use vip_model::sensors::SensorId as Id;
    match s {
        SensorRef::BusGyro => Id::BusGyro,
        SensorRef::UpGyro => Id::UpGyro,
        SensorRef::StarTracker => Id::StarTracker,
        SensorRef::LoadCell(i) => Id::LoadCell(i),
        SensorRef::Length(i) => Id::Length(i),
        SensorRef::GimbalAngle(j) => Id::GimbalAngle(j),
        SensorRef::GimbalRate(j) => Id::GimbalRate(j),
    }
    .to_string()
}

/// An event as text, e.g. `t=0.5240 s tick 524 critical fault-isolated strut 3: fractured (load-cell statistic 4.1)`.
pub struct EventText<'a> {
    /// The event.
    pub event: &'a Event<f64>,
    /// Base rate, Hz (turns the tick into a time).
    pub base_rate_hz: f64,
}

impl fmt::Display for EventText<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let e = self.event;
        let t = e.tick as f64 / self.base_rate_hz;
        write!(f, "t={t:.4} s tick {} {} {}", e.tick, e.severity.name(), e.code.name())?;
        match e.code {
            EventCode::SensorIsolated => write!(f, " {}", SensorRef::from_code(e.strut).map_or("unknown-sensor".into(), sensor_name))?,
            EventCode::CmgFault => write!(f, " cmg {}", e.strut)?,
            _ if e.strut != NO_STRUT => write!(f, " strut {}", e.strut)?,
            _ => {}
        }
        let [a, b] = e.values;
        let code = |x: f64| if (0.0..=255.0).contains(&x) { x as u8 } else { 0 };
        match e.code {
            EventCode::FaultDetected => write!(f, ": residual energy {a:.1}, matched filter {b:.1} sigma"),
            EventCode::FaultIsolated => {
                let kind = FaultKind::from_code(code(a)).map_or("unknown kind", FaultKind::name);
                write!(f, ": {kind} (load-cell statistic {b:.1})")
            }
            EventCode::FaultCleared => write!(f, ": tests pass again (energy {a:.1})"),
            EventCode::SensorFault => {
                let kind = SensorFaultKind::from_code(code(a)).map_or("unknown", SensorFaultKind::name);
                write!(f, ": {kind}, reading {b}")
            }
            EventCode::SensorRecovered => Ok(()),
            EventCode::ModeChange => {
                let name = |x: f64| vip_fsw::Mode::from_code(code(x)).map_or("unknown", vip_fsw::Mode::name);
                write!(f, ": mode {} -> {}", name(b), name(a))
            }
            EventCode::AxisLost => write!(f, ": axis x {a:.3}, y {b:.3} (bus frame; z in the telemetry)"),
            EventCode::Overrun => write!(f, ": {a} ticks missed"),
            EventCode::EstimatorRejected => match code(a) {
                1 => write!(f, ": gyro implausible, reading {b} rad/s"),
                2 => write!(f, ": star-tracker outlier, {b:.1} sigma"),
                _ => write!(f, ": star-tracker quaternion malformed"),
            },
            EventCode::EstimatorStatus => {
                let name = |x: f64| EstimateStatus::from_code(code(x)).map_or("unknown", EstimateStatus::name);
                write!(f, ": estimate {} -> {}", name(b), name(a))
            }
            EventCode::SensorIsolated => {
                write!(f, ": {} ({b})", SensorFinding::from_code(code(a)).map_or("unknown finding", SensorFinding::name))
            }
            EventCode::CmgFault => write!(f, ": {} ({b})", CmgFinding::from_code(code(a)).map_or("unknown finding", CmgFinding::name)),
            EventCode::SafeEntry => write!(f, ": {} ({b})", SafeCause::from_code(code(a)).map_or("unknown cause", SafeCause::name)),
            EventCode::CommandRejected => {
                let op = Opcode::from_code(code(a)).map_or("unknown opcode", Opcode::name);
                write!(f, ": {op}: {}", Reject::from_code(code(b)).map_or("unknown reason", Reject::name))
            }
            EventCode::CommandExecuted => write!(f, ": {} ({b})", Opcode::from_code(code(a)).map_or("unknown opcode", Opcode::name)),
            EventCode::TableActivated => write!(f, ": table {a} (CRC low 16 bits {b:04x})", b = b as u32),
        }
    }
}

#[cfg(test)]
mod tests {
    use vip_fsw::events::Severity;

    use super::*;

    #[test]
    fn text_of_an_isolation() {
        let e = Event::new(524, Severity::Critical, EventCode::FaultIsolated, 3, [1.0, 4.125]);
        let s = EventText { event: &e, base_rate_hz: 1000.0 }.to_string();
        assert_eq!(s, "t=0.5240 s tick 524 critical fault-isolated strut 3: fractured (load-cell statistic 4.1)");
    }

    #[test]
    fn text_of_the_estimator_events() {
        let text = |code, values| {
            EventText { event: &Event::new(1500, Severity::Warning, code, NO_STRUT, values), base_rate_hz: 1000.0 }.to_string()
        };
        assert_eq!(
            text(EventCode::EstimatorRejected, [2.0, 11.14]),
            "t=1.5000 s tick 1500 warning estimator-rejected: star-tracker outlier, 11.1 sigma"
        );
        assert_eq!(
            text(EventCode::EstimatorStatus, [4.0, 1.0]),
            "t=1.5000 s tick 1500 warning estimator-status: estimate valid -> gyro-stale"
        );
    }
}
