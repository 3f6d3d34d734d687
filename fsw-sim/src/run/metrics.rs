//! Figures of merit of a closed-loop run, computed online at the monitor rate.
//!
//! Filters are second-order Butterworth sections discretised by the bilinear
//! transform with frequency prewarping, run at the sampling rate `fs`:
//!
//! - rate jitter: the true bus rate high-passed at 1 Hz (removes the attitude loop's
//!   0.08 Hz motion, keeps platform modes, rotor band and noise-driven motion);
//! - rotor band: the torque the struts apply to the bus, high-passed at 80 Hz then
//!   low-passed at 120 Hz (the band around the 100 Hz rotors);
//! - disturbance torque: the same torque high-passed at 1 Hz (all but the control torque).
//!
//! Windowed figures (`*_rms`, `pointing_error_*`, `max_bus_disturbance_torque_nm`) are
//! taken over the last 20 % of the run, after any failure of the shipped scenarios. Definitions of `stable` and `settling_time_s` are in `docs/results.md` and
//! [`Metrics::finish`].

use nalgebra::Vector3;

use crate::run::summary::nan_if_null;

/// A biquad section `y = (b0 x + b1 x1 + b2 x2 - a1 y1 - a2 y2)`.
#[derive(Debug, Clone, Copy)]
pub struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    x: [f64; 2],
    y: [f64; 2],
}

impl Biquad {
    fn from_analog(num: [f64; 3], den: [f64; 3], wc: f64, fs: f64) -> Self {
        // Bilinear s = k (1 - z^-1)/(1 + z^-1) with k prewarped so that wc maps exactly.
        let k = wc / (wc / (2.0 * fs)).tan();
        let (n0, n1, n2) = (num[0] * k * k, num[1] * k, num[2]);
        let (d0, d1, d2) = (den[0] * k * k, den[1] * k, den[2]);
        let b = [(n0 + n1 + n2), 2.0 * (n2 - n0), (n0 - n1 + n2)];
        let a0 = d0 + d1 + d2;
        let a = [2.0 * (d2 - d0) / a0, (d0 - d1 + d2) / a0];
        Self { b: [b[0] / a0, b[1] / a0, b[2] / a0], a, x: [0.0; 2], y: [0.0; 2] }
    }

    /// Second-order Butterworth high-pass at `f_hz`, sampled at `fs_hz`.
    pub fn high_pass(f_hz: f64, fs_hz: f64) -> Self {
        let wc = 2.0 * std::f64::consts::PI * f_hz;
        // H(s) = s^2 / (s^2 + sqrt2 wc s + wc^2)
        Self::from_analog([1.0, 0.0, 0.0], [1.0, std::f64::consts::SQRT_2 * wc, wc * wc], wc, fs_hz)
    }

    /// Second-order Butterworth low-pass at `f_hz`, sampled at `fs_hz`.
    pub fn low_pass(f_hz: f64, fs_hz: f64) -> Self {
        let wc = 2.0 * std::f64::consts::PI * f_hz;
        Self::from_analog([0.0, 0.0, wc * wc], [1.0, std::f64::consts::SQRT_2 * wc, wc * wc], wc, fs_hz)
    }

    /// Filters one sample.
    pub fn push(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.b[1] * self.x[0] + self.b[2] * self.x[1] - self.a[0] * self.y[0] - self.a[1] * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

/// A filter chain applied to each axis of a 3-vector.
#[derive(Debug, Clone)]
pub struct VecFilter {
    axes: [Vec<Biquad>; 3],
}

impl VecFilter {
    /// The same chain on the three axes.
    pub fn new(chain: Vec<Biquad>) -> Self {
        Self { axes: [chain.clone(), chain.clone(), chain] }
    }

    /// Filters one sample.
    pub fn push(&mut self, v: &Vector3<f64>) -> Vector3<f64> {
        let mut out = Vector3::zeros();
        for (k, chain) in self.axes.iter_mut().enumerate() {
            out[k] = chain.iter_mut().fold(v[k], |x, f| f.push(x));
        }
        out
    }
}

/// Accumulates a root-mean-square.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rms {
    sum_sq: f64,
    n: u64,
}

impl Rms {
    /// Adds a sample.
    pub fn push(&mut self, x: f64) {
        self.sum_sq += x * x;
        self.n += 1;
    }

    /// The RMS so far (0 with no samples).
    pub fn value(&self) -> f64 {
        if self.n == 0 { 0.0 } else { (self.sum_sq / self.n as f64).sqrt() }
    }
}

/// Settling threshold on each axis, deg.
pub const SETTLING_THRESHOLD_DEG: f64 = 0.01;
/// Fraction of the run at its end over which the windowed figures are taken.
pub const WINDOW_FRACTION: f64 = 0.2;

/// Online figures of merit.
#[derive(Debug, Clone)]
pub struct Metrics {
    duration_s: f64,
    jitter: VecFilter,
    band: VecFilter,
    disturbance: VecFilter,
    initial_error_deg: Option<f64>,
    last_above_s: Option<f64>,
    last_sample_above: bool,
    pointing: Rms,
    pointing_max: f64,
    jitter_rms: Rms,
    band_rms: Rms,
    max_disturbance: f64,
    // Growth test: maxima of the error over the last two tenths of the run.
    max_ninth: f64,
    max_tenth: f64,
    all_finite: bool,
    last_t: f64,
    // The error at the last sample, and the largest platform rotation relative to the bus.
    last_error_deg: f64,
    max_relative_rotation_deg: f64,
}

/// Per-sample filtered quantities, for the time series.
#[derive(Debug, Clone, Copy)]
pub struct Filtered {
    /// Norm of the high-passed (> 1 Hz) bus rate, rad/s.
    pub rate_jitter_rad_s: f64,
    /// Norm of the rotor-band (80-120 Hz) bus torque, N m.
    pub rotor_band_torque_nm: f64,
}

/// The figures of a finished run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Figures {
    /// See `docs/results.md`.
    pub stable: bool,
    /// Last time an axis error exceeded 0.01 deg; `None` if it still does at the end.
    pub settling_time_s: Option<f64>,
    /// RMS of the error norm over the last 20 %, deg.
    #[serde(deserialize_with = "nan_if_null")]
    pub pointing_error_rms_deg: f64,
    /// Maximum of the error norm over the last 20 %, deg.
    #[serde(deserialize_with = "nan_if_null")]
    pub pointing_error_max_deg: f64,
    /// RMS of the > 1 Hz bus rate norm over the last 20 %, rad/s.
    #[serde(deserialize_with = "nan_if_null")]
    pub rate_jitter_rms_rad_s: f64,
    /// RMS of the 80-120 Hz bus torque norm over the last 20 %, N m.
    #[serde(deserialize_with = "nan_if_null")]
    pub rotor_band_torque_rms_nm: f64,
    /// Maximum of the > 1 Hz bus torque norm over the last 20 %, N m.
    #[serde(deserialize_with = "nan_if_null")]
    pub max_bus_disturbance_torque_nm: f64,
    /// Norm of the bus attitude error at the last sample, deg.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub final_attitude_error_deg: f64,
    /// Largest rotation angle of the up platform relative to the bus over the whole run
    /// (the angle of `q_bus^-1 q_up`; zero at the reference pose), deg.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
    pub max_platform_rotation_deg: f64,
}

/// What a summary written before a figure existed reads as.
fn nan() -> f64 {
    f64::NAN
}

impl Metrics {
    /// Metrics of a run of `duration_s`, sampled at `fs_hz`.
    pub fn new(duration_s: f64, fs_hz: f64) -> Self {
        Self {
            duration_s,
            jitter: VecFilter::new(vec![Biquad::high_pass(1.0, fs_hz)]),
            band: VecFilter::new(vec![Biquad::high_pass(80.0, fs_hz), Biquad::low_pass(120.0, fs_hz)]),
            disturbance: VecFilter::new(vec![Biquad::high_pass(1.0, fs_hz)]),
            initial_error_deg: None,
            last_above_s: None,
            last_sample_above: false,
            pointing: Rms::default(),
            pointing_max: 0.0,
            jitter_rms: Rms::default(),
            band_rms: Rms::default(),
            max_disturbance: 0.0,
            max_ninth: 0.0,
            max_tenth: 0.0,
            all_finite: true,
            last_t: 0.0,
            last_error_deg: f64::NAN,
            max_relative_rotation_deg: 0.0,
        }
    }

    /// Adds the up platform's rotation angle relative to the bus at one sample, deg (a
    /// non-finite angle makes the figure NaN).
    pub fn push_platform_rotation(&mut self, angle_deg: f64) {
        self.max_relative_rotation_deg = if angle_deg.is_nan() || self.max_relative_rotation_deg.is_nan() {
            f64::NAN
        } else {
            self.max_relative_rotation_deg.max(angle_deg)
        };
    }

    /// Adds one sample: attitude error (deg, rotation vector), true bus rate (rad/s)
    /// and the struts' torque on the bus (N m).
    pub fn push(&mut self, t_s: f64, error_deg: &Vector3<f64>, rate_rad_s: &Vector3<f64>, bus_torque_nm: &Vector3<f64>) -> Filtered {
        let finite = error_deg.iter().chain(rate_rad_s.iter()).chain(bus_torque_nm.iter()).all(|x| x.is_finite());
        self.all_finite &= finite;
        self.last_t = t_s;
        let e = error_deg.norm();
        self.last_error_deg = e;
        self.initial_error_deg.get_or_insert(e);
        let above = error_deg.amax() > SETTLING_THRESHOLD_DEG || !finite;
        if above {
            self.last_above_s = Some(t_s);
        }
        self.last_sample_above = above;
        let jitter = self.jitter.push(rate_rad_s).norm();
        let band = self.band.push(bus_torque_nm).norm();
        let dist = self.disturbance.push(bus_torque_nm).norm();
        if t_s >= (1.0 - WINDOW_FRACTION) * self.duration_s {
            self.max_disturbance = self.max_disturbance.max(dist);
            self.pointing.push(e);
            self.pointing_max = self.pointing_max.max(e);
            self.jitter_rms.push(jitter);
            self.band_rms.push(band);
        }
        if t_s >= 0.9 * self.duration_s {
            self.max_tenth = self.max_tenth.max(e);
        } else if t_s >= 0.8 * self.duration_s {
            self.max_ninth = self.max_ninth.max(e);
        }
        Filtered { rate_jitter_rad_s: jitter, rotor_band_torque_nm: band }
    }

    /// The figures. `stable` holds when every sample was finite, the error over the
    /// last 20 % stays below `max(10 % of the largest commanded error, 0.05 deg)`, and
    /// it does not grow: its maximum over the last tenth is at most 1.05 times that over
    /// the tenth before, plus 0.001 deg. `reference_error_deg` is the larger of the
    /// initial error and any slew angle.
    pub fn finish(&self, reference_error_deg: f64) -> Figures {
        let bound = (0.1 * reference_error_deg.max(self.initial_error_deg.unwrap_or(0.0))).max(0.05);
        let bounded = self.pointing_max <= bound;
        let not_growing = self.max_tenth <= 1.05 * self.max_ninth + 1e-3;
        let settling_time_s = if self.last_sample_above { None } else { Some(self.last_above_s.unwrap_or(0.0)) };
        Figures {
            stable: self.all_finite && bounded && not_growing,
            settling_time_s,
            pointing_error_rms_deg: self.pointing.value(),
            pointing_error_max_deg: self.pointing_max,
            rate_jitter_rms_rad_s: self.jitter_rms.value(),
            rotor_band_torque_rms_nm: self.band_rms.value(),
            max_bus_disturbance_torque_nm: self.max_disturbance,
            final_attitude_error_deg: self.last_error_deg,
            max_platform_rotation_deg: self.max_relative_rotation_deg,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gain(mut f: impl FnMut(f64) -> f64, freq: f64, fs: f64) -> f64 {
        let n = (fs * 20.0) as usize;
        let mut rms = Rms::default();
        for i in 0..n {
            let y = f((2.0 * std::f64::consts::PI * freq * i as f64 / fs).sin());
            if i > n / 2 {
                rms.push(y);
            }
        }
        rms.value() * std::f64::consts::SQRT_2
    }

    /// Butterworth: -3 dB at the corner, 40 dB/decade beyond.
    #[test]
    fn butterworth_corner_and_slope() {
        let fs = 1000.0;
        let mut hp = Biquad::high_pass(1.0, fs);
        assert!((gain(|x| hp.push(x), 1.0, fs) - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01);
        let mut hp = Biquad::high_pass(1.0, fs);
        assert!((gain(|x| hp.push(x), 0.1, fs) - 0.01).abs() < 0.001);
        let mut lp = Biquad::low_pass(120.0, fs);
        assert!((gain(|x| lp.push(x), 120.0, fs) - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01);
        let mut hp = Biquad::high_pass(1.0, fs);
        assert!((gain(|x| hp.push(x), 100.0, fs) - 1.0).abs() < 0.01);
    }
}
