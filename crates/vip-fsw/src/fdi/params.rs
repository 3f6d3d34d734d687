//! The strut FDI's parameters: the struts as the FDI sees them, the noise model, the
//! windows, the thresholds derived from them (equations in the [parent module](super))
//! and the dither; their validation.

use core::fmt;

use nalgebra::RealField;

use super::isolation::held_window;
use super::{c, from_usize};
use crate::consts::{
    FDI_HELD_TAIL_PROBABILITY, FDI_MAX_WINDOW, FDI_RATE_FIT_LEN, FDI_SUGGESTED_CORRELATION_INFLATION, FDI_SUGGESTED_TAIL_EXPONENT,
    MAX_STRUTS, MIN_STRUTS,
};

/// One strut as the FDI sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrutFdiParams<T> {
    /// Axial stiffness `k`, N/m.
    pub stiffness_n_m: T,
    /// Axial damping `c`, N s/m.
    pub damping_n_s_m: T,
    /// Natural length `l0`, m.
    pub natural_length_m: T,
    /// Stroke before the end stops, `+/-` m.
    pub stroke_limit_m: T,
    /// Saturation of the actuator force, `+/-` N.
    pub actuator_force_limit_n: T,
}

impl<T: RealField + Copy> Default for StrutFdiParams<T> {
    fn default() -> Self {
        let z = T::zero();
        Self { stiffness_n_m: z, damping_n_s_m: z, natural_length_m: z, stroke_limit_m: z, actuator_force_limit_n: z }
    }
}

/// The dither through the strut actuators (see the [module docs](super)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DitherParams<T> {
    /// Amplitude `A`, N (0: no dither).
    pub amplitude_n: T,
    /// Period `P`, base ticks (>= 3).
    pub period_ticks: u32,
}

/// The slowly modulated preload through the strut actuators: a static prestress that
/// makes each strut's own spring carry a known force, so a passive strut (actuator lost)
/// tells itself apart from a fractured one at once, and whose modulation lets a stiffness
/// loss tell itself apart from a sensor offset (see the [parent module](super)).
/// `u_i(tick) = pattern_i (1 + depth sin(2 pi (tick mod P) / P))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreloadParams<T> {
    /// Mean preload of each strut, N (positive: extending); zeros: no preload. The host
    /// derives it from a rigid heave of the up platform, `k_i (n_i . z) delta_0`, which
    /// every strut's spring absorbs (the load cells of a healthy platform read no
    /// static force).
    pub pattern_n: [T; MAX_STRUTS],
    /// Modulation depth, `0 <= depth < 1` (the preload never crosses zero).
    pub depth: T,
    /// Modulation period, base ticks (>= 4).
    pub period_ticks: u32,
}

impl<T: RealField + Copy> Default for PreloadParams<T> {
    fn default() -> Self {
        Self { pattern_n: [T::zero(); MAX_STRUTS], depth: T::zero(), period_ticks: 1000 }
    }
}

/// What the isolation step needs beyond the detection's parameters (see the
/// [parent module](super)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsolationParams<T> {
    /// Passive-law threshold on `sum (r - u)^2 / sigma_r^2` over `K` samples: below it
    /// the strut behaves as a spring and damper without its actuator.
    pub passive_law_threshold: T,
    /// Constant-offset threshold on `sum (r - r_mean)^2 / sigma_r^2` over `K` samples.
    pub offset_threshold: T,
    /// Frequency of the CMG rotors' imbalance, Hz (0: no line): a held strut's load cell
    /// carries the imbalance force the suspension kept from the bus.
    pub rotor_line_hz: T,
    /// Threshold on the held-strut signature's `F` statistic of the rotor line (two
    /// regressors), from [`FDI_HELD_TAIL_PROBABILITY`](crate::consts::FDI_HELD_TAIL_PROBABILITY).
    pub held_line_threshold: T,
    /// Threshold on the square of the held-strut signature's `t` of the actuator force.
    pub held_dither_threshold: T,
    /// Samples of the slow regression that separates a stiffness or damping loss from a
    /// sensor offset or drift (a multiple of the preload period is best), `>= 16`.
    pub slow_window_ticks: u32,
    /// Significance of a slow-regression coefficient, sigmas.
    pub slow_threshold: T,
    /// Exact repeats of a load-cell reading that mark it dead or frozen (0: test off,
    /// e.g. for noise-free sensors, which repeat by nature).
    pub flatline_force_ticks: u32,
    /// The same for a length encoder.
    pub flatline_length_ticks: u32,
    /// Unit vector of each strut, down joint to up joint, up frame (the force balance
    /// that tells a load cell's offset from an encoder's).
    pub axes_up: [[T; 3]; MAX_STRUTS],
    /// Inconclusive isolation rounds after which a strut's sensors are declared noisy
    /// (counted across clears until `slow_window_ticks` quiet samples have passed).
    pub max_inconclusive_rounds: u32,
    /// Platform-motion threshold on another strut's `sum (l - l_mean)^2 / sigma_l^2` over
    /// the rate-fit window: above it the platform moves, so a strut whose own length
    /// stays within its noise is held (stuck) whatever its residual's shape.
    pub platform_motion_threshold: T,
    /// Single residual terms `r^2 / sigma_r^2` above the detection's energy threshold
    /// within `slow_window_ticks` that mark the load cell as spiking (a load cell's
    /// spike moves one residual; an encoder's moves every fit that holds it).
    pub spike_count: u32,
}

impl<T: RealField + Copy> Default for IsolationParams<T> {
    fn default() -> Self {
        let z = T::zero();
        Self {
            passive_law_threshold: z,
            offset_threshold: z,
            rotor_line_hz: z,
            held_line_threshold: z,
            held_dither_threshold: z,
            slow_window_ticks: 1000,
            slow_threshold: c(11.0),
            flatline_force_ticks: 0,
            flatline_length_ticks: 0,
            axes_up: [[z; 3]; MAX_STRUTS],
            max_inconclusive_rounds: 3,
            platform_motion_threshold: z,
            spike_count: 3,
        }
    }
}

/// Everything the FDI needs. Build with [`FdiParams::suggested`] (thresholds derived
/// from the noise) and check with [`FdiParams::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FdiParams<T> {
    /// Struts in use, `MIN_STRUTS..=MAX_STRUTS`.
    pub n_struts: u8,
    /// The struts (first `n_struts` used).
    pub struts: [StrutFdiParams<T>; MAX_STRUTS],
    /// Strut sample rate = the rate the FDI is stepped at, Hz.
    pub sample_rate_hz: T,
    /// Length encoder noise, 1 sigma, m.
    pub length_noise_m: T,
    /// Load cell noise, 1 sigma, N.
    pub force_noise_n: T,
    /// Bound on the sensors' scale-factor error, as a fraction of the measured force
    /// (0: none): a residual sample whose load cell reads `f` counts with the variance
    /// `sigma_r^2 + (scale_error f)^2` (module docs).
    pub scale_error: T,
    /// Relative tolerance of the struts' stiffness the thresholds allow for, `dk`, a
    /// fraction of `stiffness_n_m` in `0..1` (0: the law is exact): a residual sample
    /// counts with the added variance `(dk k l_bar)^2` (module docs).
    pub stiffness_tolerance: T,
    /// Relative tolerance of the struts' damping, `dc`, a fraction of `damping_n_s_m`
    /// in `0..1`: adds `(dc c l'_hat)^2` to a residual sample's variance.
    pub damping_tolerance: T,
    /// Residual window `W`, ticks, `2..=FDI_MAX_WINDOW`.
    pub residual_window_ticks: usize,
    /// Isolation window `K`, fresh samples, `3..=FDI_MAX_WINDOW`.
    pub isolation_window_ticks: usize,
    /// Consecutive failed tests to detect, `D >= 1`.
    pub debounce_ticks: u32,
    /// Ticks without a fresh strut sample before the sensors are stale, >= 1.
    pub stale_limit_ticks: u32,
    /// Tail exponent `x` the thresholds were derived from (telemetry of the design).
    pub tail_exponent: T,
    /// Correlation inflation `alpha` the residual thresholds were derived with.
    pub correlation_inflation: T,
    /// Energy threshold `E_thr` (dimensionless).
    pub energy_threshold: T,
    /// Matched-filter threshold `z_thr`, sigmas.
    pub matched_threshold: T,
    /// Zero-force threshold on `sum f^2 / sigma_f^2` over `K` samples.
    pub zero_force_threshold: T,
    /// Frozen-length threshold on `sum (l - l_mean)^2 / sigma_l^2` over `K` samples.
    pub frozen_length_threshold: T,
    /// `|l - l0|` beyond `stroke_limit_m + this` is a sensor fault, m.
    pub length_range_margin_m: T,
    /// `|f|` beyond this is a sensor fault, N.
    pub force_range_max_n: T,
    /// The known dither through the strut actuators that makes the failures
    /// observable (amplitude N, period base ticks; see the [module docs](super)).
    pub dither: DitherParams<T>,
    /// The modulated preload (zeros: none).
    pub preload: PreloadParams<T>,
    /// The isolation step's thresholds and windows.
    pub isolation: IsolationParams<T>,
}

/// Why FDI parameters were refused. `name` is the field, as written in [`FdiParams`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FdiParamError {
    /// NaN or infinite.
    NotFinite {
        /// Path of the offending field in [`FdiParams`], e.g. `"force_noise_n"` or
        /// `"dither.amplitude_n"`.
        name: &'static str,
    },
    /// Must be strictly positive.
    NotPositive {
        /// Path of the offending field in [`FdiParams`], e.g. `"force_noise_n"` or
        /// `"dither.amplitude_n"`.
        name: &'static str,
    },
    /// Must not be negative.
    Negative {
        /// Path of the offending field in [`FdiParams`], e.g. `"force_noise_n"` or
        /// `"dither.amplitude_n"`.
        name: &'static str,
    },
    /// A field of strut index `strut` (0-based) is not finite or not in range.
    BadStrut {
        /// Strut index, 0-based.
        strut: u8,
        /// The field of [`StrutFdiParams`].
        name: &'static str,
    },
    /// `n_struts` outside `MIN_STRUTS..=MAX_STRUTS`.
    StrutCount,
    /// A window or count outside its range.
    OutOfRange {
        /// Path of the offending field in [`FdiParams`], e.g. `"residual_window_ticks"`
        /// or `"dither.period_ticks"`.
        name: &'static str,
    },
    /// The dither amplitude exceeds a strut's actuator limit.
    DitherAboveActuatorLimit,
}

impl fmt::Display for FdiParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FdiParamError::NotFinite { name } => write!(f, "{name}: must be finite"),
            FdiParamError::NotPositive { name } => write!(f, "{name}: must be greater than zero"),
            FdiParamError::Negative { name } => write!(f, "{name}: must not be negative"),
            FdiParamError::BadStrut { strut, name } => write!(f, "struts[{strut}].{name}: must be finite and positive"),
            FdiParamError::StrutCount => write!(f, "n_struts: must be {MIN_STRUTS} to {MAX_STRUTS}"),
            FdiParamError::OutOfRange { name } => {
                write!(f, "{name}: out of range (windows 2 or 3 to {FDI_MAX_WINDOW}, counts >= 1, tolerances below 1)")
            }
            FdiParamError::DitherAboveActuatorLimit => {
                write!(f, "dither.amplitude_n: with the preload, exceeds a strut's actuator_force_limit_n")
            }
        }
    }
}

impl core::error::Error for FdiParamError {}

/// Laurent-Massart chi-square tail bound: `P(chi2_n > n + 2 sqrt(n x) + 2 x) <= exp(-x)`,
/// with the deviation terms scaled by `inflation`.
pub fn chi_square_bound<T: RealField + Copy>(dof: usize, tail_exponent: T, inflation: T) -> T {
    let n = from_usize::<T>(dof);
    let two = c::<T>(2.0);
    n + inflation * (two * (n * tail_exponent).sqrt() + two * tail_exponent)
}

fn check<T: RealField + Copy>(x: T, name: &'static str, positive: bool) -> Result<(), FdiParamError> {
    if !x.is_finite() {
        Err(FdiParamError::NotFinite { name })
    } else if positive && x <= T::zero() {
        Err(FdiParamError::NotPositive { name })
    } else if x < T::zero() {
        Err(FdiParamError::Negative { name })
    } else {
        Ok(())
    }
}

impl<T: RealField + Copy> FdiParams<T> {
    /// Parameters with the suggested windows (`W = 12`, `K = 6`, `D = 3`, stale after 5
    /// ticks), margins (length: 20 % of the stroke; force: 10 `k` strokes), no dither,
    /// and thresholds derived from the noise by [`derive_thresholds`](Self::derive_thresholds).
    pub fn suggested(
        n_struts: u8,
        struts: [StrutFdiParams<T>; MAX_STRUTS],
        sample_rate_hz: T,
        length_noise_m: T,
        force_noise_n: T,
    ) -> Self {
        let n = usize::from(n_struts).min(MAX_STRUTS);
        let used = struts.iter().take(n);
        let stroke = used.clone().map(|s| s.stroke_limit_m).fold(T::zero(), |a, b| a.max(b));
        let k_stroke = used.map(|s| s.stiffness_n_m * s.stroke_limit_m).fold(T::zero(), |a, b| a.max(b));
        let mut p = Self {
            n_struts,
            struts,
            sample_rate_hz,
            length_noise_m,
            force_noise_n,
            scale_error: T::zero(),
            stiffness_tolerance: T::zero(),
            damping_tolerance: T::zero(),
            residual_window_ticks: 12,
            isolation_window_ticks: 6,
            debounce_ticks: 3,
            stale_limit_ticks: 5,
            tail_exponent: c(FDI_SUGGESTED_TAIL_EXPONENT),
            correlation_inflation: c(FDI_SUGGESTED_CORRELATION_INFLATION),
            energy_threshold: T::zero(),
            matched_threshold: T::zero(),
            zero_force_threshold: T::zero(),
            frozen_length_threshold: T::zero(),
            length_range_margin_m: stroke * c(0.2),
            force_range_max_n: k_stroke * c(10.0),
            dither: DitherParams { amplitude_n: T::zero(), period_ticks: 4 },
            preload: PreloadParams::default(),
            isolation: IsolationParams::default(),
        };
        p.derive_thresholds();
        p
    }

    /// Sets the four thresholds from the windows, `tail_exponent` and
    /// `correlation_inflation` (equations in the [module docs](super)).
    pub fn derive_thresholds(&mut self) {
        let (x, a) = (self.tail_exponent, self.correlation_inflation);
        let k = self.isolation_window_ticks;
        self.energy_threshold = chi_square_bound(self.residual_window_ticks, x, a);
        self.matched_threshold = (c::<T>(2.0) * x * a).sqrt();
        self.zero_force_threshold = chi_square_bound(k, x, T::one());
        self.frozen_length_threshold = chi_square_bound(k.saturating_sub(1), x, T::one());
        // Residual statistics count the fits' correlation, as the detection's do.
        self.isolation.passive_law_threshold = chi_square_bound(k, x, a);
        self.isolation.offset_threshold = chi_square_bound(k.saturating_sub(1), x, a);
        self.isolation.slow_threshold = (c::<T>(2.0) * x * a).sqrt();
        // The held-strut fit's tails under white noise (docs of `isolation`): with `d`
        // residual degrees of freedom, P(F(2, d) > f) = (1 + 2 f / d)^(-d/2) and
        // P(t^2 > x) <= (1 + x / d)^(-d/2).
        let d = from_usize::<T>(held_window(k).saturating_sub(4).max(1));
        let tail = c::<T>(FDI_HELD_TAIL_PROBABILITY).powf(-c::<T>(2.0) / d) - T::one();
        self.isolation.held_line_threshold = d / c(2.0) * tail;
        self.isolation.held_dither_threshold = d * tail;
        // Motion of 10 sigma_l RMS over the rate-fit window: far beyond the noise's
        // chi-square bound, far below a held strut's ringing (module docs of `isolation`).
        self.isolation.platform_motion_threshold = c::<T>(100.0) * from_usize::<T>(FDI_RATE_FIT_LEN.saturating_sub(1));
    }

    /// The preload of base tick `tick`, N, by strut index (zeros without a preload).
    /// Exact phase for any tick (`tick mod P` in integers).
    pub fn preload_command(&self, tick: u64) -> [T; MAX_STRUTS] {
        let p = &self.preload;
        let mut u = p.pattern_n;
        let n = usize::from(self.n_struts).min(MAX_STRUTS);
        for x in u.iter_mut().skip(n) {
            *x = T::zero();
        }
        let period = u64::from(p.period_ticks);
        if p.depth == T::zero() || period == 0 {
            return u;
        }
        let k = tick.checked_rem(period).unwrap_or(0);
        // `trig::sin`: in f64 the float type's own sine; in f32 without libm's
        // soft-float f64 kernel (about 1 000 instructions a call on the Cortex-M4F).
        let m = T::one() + p.depth * crate::trig::sin(T::two_pi() * c::<T>(k as f64) / c::<T>(period as f64));
        for x in u.iter_mut() {
            *x *= m;
        }
        u
    }

    /// The parameters of the struts in use, the first `n_struts` of `struts`.
    pub fn used_struts(&self) -> &[StrutFdiParams<T>] {
        self.struts.get(..usize::from(self.n_struts)).unwrap_or(&self.struts)
    }

    /// Encoder noise of strut index `i` including the float type's rounding of `l`,
    /// `sqrt(sigma_l^2 + (eps l0)^2 / 3)`, m.
    pub fn effective_length_sigma_m(&self, i: usize) -> T {
        let l0 = self.struts.get(i).map_or(T::zero(), |s| s.natural_length_m);
        let q = T::default_epsilon() * l0;
        (self.length_noise_m * self.length_noise_m + q * q / c(3.0)).sqrt()
    }

    /// Residual noise `sigma_r` of strut index `i` with every sample of the fit present
    /// and the law exact, N (module docs).
    pub fn residual_sigma_n(&self, i: usize) -> T {
        let Some(s) = self.struts.get(i) else { return T::one() };
        let sl = self.effective_length_sigma_m(i);
        let m = from_usize::<T>(FDI_RATE_FIT_LEN);
        let stt = m * (m * m - T::one()) / c(12.0);
        let dt = T::one() / self.sample_rate_hz;
        let (k, d) = (s.stiffness_n_m * sl, s.damping_n_s_m * sl);
        (self.force_noise_n * self.force_noise_n + k * k / m + d * d / (stt * dt * dt)).sqrt()
    }

    /// The dither command of base tick `tick`, N, by strut index (zeros beyond
    /// `n_struts`, or with the dither off). Exact phase for any tick (`tick mod P` in
    /// integers), so f32 does not drift.
    pub fn dither_command(&self, tick: u64) -> [T; MAX_STRUTS] {
        let mut u = [T::zero(); MAX_STRUTS];
        let d = &self.dither;
        let p = u64::from(d.period_ticks);
        if d.amplitude_n == T::zero() || !d.amplitude_n.is_finite() || p == 0 {
            return u;
        }
        let n = usize::from(self.n_struts).clamp(1, MAX_STRUTS);
        let k = tick.checked_rem(p).unwrap_or(0);
        let base = T::two_pi() * c::<T>(k as f64) / c::<T>(p as f64) + T::frac_pi_4();
        for (i, ui) in u.iter_mut().enumerate().take(n) {
            *ui = d.amplitude_n * (base + T::two_pi() * from_usize::<T>(i) / from_usize::<T>(n)).sin();
        }
        u
    }

    /// The whole excitation of base tick `tick`, N: the dither plus the preload, what
    /// the fault-aware law adds to each strut's command (see `StrutFdi::excitation_command`,
    /// the same values with the dither looked up).
    pub fn excitation_command(&self, tick: u64) -> [T; MAX_STRUTS] {
        let mut u = self.dither_command(tick);
        for (x, p) in u.iter_mut().zip(self.preload_command(tick).iter()) {
            *x += *p;
        }
        u
    }

    /// Checks every field: strut count; per used strut finite, `k`, `l0`, stroke and
    /// actuator limit positive, `c` not negative; rate and noises positive; windows in
    /// range; scale error and model tolerances not negative, tolerances below 1;
    /// thresholds positive; dither amplitude within every actuator limit, period >= 3.
    pub fn validate(&self) -> Result<(), FdiParamError> {
        let n = usize::from(self.n_struts);
        if !(MIN_STRUTS..=MAX_STRUTS).contains(&n) {
            return Err(FdiParamError::StrutCount);
        }
        for (i, s) in (0u8..).zip(self.used_struts()) {
            let bad = |name| Err(FdiParamError::BadStrut { strut: i, name });
            let pos = |x: T| x.is_finite() && x > T::zero();
            if !pos(s.stiffness_n_m) {
                return bad("stiffness_n_m");
            }
            if !(s.damping_n_s_m.is_finite() && s.damping_n_s_m >= T::zero()) {
                return bad("damping_n_s_m");
            }
            if !pos(s.natural_length_m) {
                return bad("natural_length_m");
            }
            if !pos(s.stroke_limit_m) {
                return bad("stroke_limit_m");
            }
            if !pos(s.actuator_force_limit_n) {
                return bad("actuator_force_limit_n");
            }
            if self.dither.amplitude_n > s.actuator_force_limit_n {
                return Err(FdiParamError::DitherAboveActuatorLimit);
            }
            let pre = self.preload.pattern_n.get(usize::from(i)).copied().unwrap_or(T::zero());
            if !pre.is_finite() {
                return Err(FdiParamError::NotFinite { name: "preload.pattern_n" });
            }
            if pre.abs() * (T::one() + self.preload.depth.abs()) + self.dither.amplitude_n > s.actuator_force_limit_n {
                return Err(FdiParamError::DitherAboveActuatorLimit);
            }
            let axis = self.isolation.axes_up.get(usize::from(i)).copied().unwrap_or([T::zero(); 3]);
            if !axis.iter().all(|x| x.is_finite()) {
                return Err(FdiParamError::NotFinite { name: "isolation.axes_up" });
            }
        }
        check(self.sample_rate_hz, "sample_rate_hz", true)?;
        check(self.length_noise_m, "length_noise_m", true)?;
        check(self.force_noise_n, "force_noise_n", true)?;
        check(self.scale_error, "scale_error", false)?;
        check(self.stiffness_tolerance, "stiffness_tolerance", false)?;
        check(self.damping_tolerance, "damping_tolerance", false)?;
        if self.stiffness_tolerance >= T::one() {
            return Err(FdiParamError::OutOfRange { name: "stiffness_tolerance" });
        }
        if self.damping_tolerance >= T::one() {
            return Err(FdiParamError::OutOfRange { name: "damping_tolerance" });
        }
        check(self.tail_exponent, "tail_exponent", true)?;
        check(self.correlation_inflation, "correlation_inflation", true)?;
        check(self.energy_threshold, "energy_threshold", true)?;
        check(self.matched_threshold, "matched_threshold", true)?;
        check(self.zero_force_threshold, "zero_force_threshold", true)?;
        check(self.frozen_length_threshold, "frozen_length_threshold", true)?;
        check(self.length_range_margin_m, "length_range_margin_m", false)?;
        check(self.force_range_max_n, "force_range_max_n", true)?;
        check(self.dither.amplitude_n, "dither.amplitude_n", false)?;
        let range =
            |x: usize, lo: usize, name| if (lo..=FDI_MAX_WINDOW).contains(&x) { Ok(()) } else { Err(FdiParamError::OutOfRange { name }) };
        range(self.residual_window_ticks, 2, "residual_window_ticks")?;
        range(self.isolation_window_ticks, 3, "isolation_window_ticks")?;
        if self.debounce_ticks == 0 {
            return Err(FdiParamError::OutOfRange { name: "debounce_ticks" });
        }
        if self.stale_limit_ticks == 0 {
            return Err(FdiParamError::OutOfRange { name: "stale_limit_ticks" });
        }
        if self.dither.period_ticks < 3 {
            return Err(FdiParamError::OutOfRange { name: "dither.period_ticks" });
        }
        check(self.preload.depth, "preload.depth", false)?;
        if self.preload.depth >= T::one() {
            return Err(FdiParamError::OutOfRange { name: "preload.depth" });
        }
        if self.preload.period_ticks < 4 {
            return Err(FdiParamError::OutOfRange { name: "preload.period_ticks" });
        }
        let iso = &self.isolation;
        check(iso.passive_law_threshold, "isolation.passive_law_threshold", true)?;
        check(iso.offset_threshold, "isolation.offset_threshold", true)?;
        check(iso.rotor_line_hz, "isolation.rotor_line_hz", false)?;
        check(iso.held_line_threshold, "isolation.held_line_threshold", true)?;
        check(iso.held_dither_threshold, "isolation.held_dither_threshold", true)?;
        if iso.rotor_line_hz * c(2.0) >= self.sample_rate_hz {
            return Err(FdiParamError::OutOfRange { name: "isolation.rotor_line_hz" });
        }
        check(iso.slow_threshold, "isolation.slow_threshold", true)?;
        check(iso.platform_motion_threshold, "isolation.platform_motion_threshold", true)?;
        if iso.slow_window_ticks < 16 {
            return Err(FdiParamError::OutOfRange { name: "isolation.slow_window_ticks" });
        }
        Ok(())
    }
}
