//! The configuration into the strut FDI's parameters, and the host-side decoder of the
//! flight software's events (the onboard build sends numbers; text is made here).

use std::fmt;

use nalgebra::RealField;
use vip_fsw::consts::MAX_STRUTS;
use vip_fsw::events::{Event, EventCode, NO_STRUT};
use vip_fsw::fdi::{DitherParams, FaultKind, FdiParams, SensorFaultKind, StrutFdiParams};
use vip_model::VipConfig;

/// Suggested dither amplitude, N: large enough that a failed strut's residual clears
/// the energy threshold within two samples (`A^2 / 2 >> 208 sigma_r^2 / W`, i.e.
/// `A >> 0.05 N`), small against the actuator limit (1000 N) and the bus jitter budget
/// (see `docs/fdi.md`).
pub const SUGGESTED_DITHER_AMPLITUDE_N: f64 = 0.5;
/// Suggested dither period, base ticks (250 Hz at 1 kHz).
pub const SUGGESTED_DITHER_PERIOD_TICKS: u32 = 4;

/// The FDI parameters for `cfg` in the float type `T`: per-strut law from the
/// configuration, noise from `[sensors]`, the strut sensor rate as the sample rate,
/// suggested windows and derived thresholds ([`FdiParams::suggested`]), and a dither of
/// `dither_amplitude_n` (0: none) at the suggested period.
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
    let sensors = &cfg.sensors;
    let mut p =
        FdiParams::suggested(n, struts, c(sensors.strut_sensor_rate_hz), c(sensors.strut_length_noise_m), c(sensors.strut_force_noise_n));
    p.dither = DitherParams { amplitude_n: c(dither_amplitude_n), period_ticks: SUGGESTED_DITHER_PERIOD_TICKS };
    p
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
        if e.strut != NO_STRUT {
            write!(f, " strut {}", e.strut)?;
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
            EventCode::ModeChange => write!(f, ": mode {b} -> {a}"),
            EventCode::AxisLost => write!(f, ": axis {a}"),
            EventCode::Overrun => write!(f, ": {a} ticks missed"),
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
}
