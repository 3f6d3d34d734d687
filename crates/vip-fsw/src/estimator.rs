//! Bus attitude estimate: gyro propagation at the base rate, complementary-filter
//! correction toward each fresh star-tracker sample.
//!
//! **Propagation.** `q' = 1/2 q (x) [0, w]` with `q = q_inertial_from_bus` and `w` the bus
//! rate in the bus frame. The gyro integrates: its sample is the mean rate over the
//! period that ends at the sample, so over the `n` base periods since the last frame
//! the rate is the current sample (held between samples) less the bias estimate `b`,
//! and the step is the exact exponential `q <- q (x) exp(w dt / 2)` ([`rotation_exp`]),
//! renormalised. (Not nalgebra's `UnitQuaternion::from_scaled_axis`: it returns the
//! identity for a rotation vector shorter than twice the float's epsilon, which in f32
//! drops every increment below 2.4e-4 rad/s at 1 kHz.)
//!
//! **Precision.** The estimate is held as `q = q_anchor (x) dq`: the increments go into
//! `dq`, which stays near the identity, and `dq` is folded into the anchor at every
//! star-tracker sample (or once its half angle passes [`ANCHOR_FOLD_HALF_ANGLE`]). In
//! f32 a 1 ms increment (1e-6 rad at 1 mrad/s) is only some ten rounding steps of a
//! quaternion component near 1, so multiplying it straight into `q` loses about a tenth
//! of it each tick (measured in `tests/val_controller.rs`: the f32 loop then strays
//! 3.4e-3 deg from the linear reference, against 8.4e-4 deg with the anchor, as in f64);
//! near the identity the vector part is small and the increment keeps its digits. One
//! rounding per fold and per correction remains, about 1e-7 rad; with the filter's memory
//! the f32 estimate stays within about 2e-6 rad (0.4 arcsec) of the truth.
//!
//! **Gyro bias.** A constant gyro bias `b` would leave the estimate `b tau` behind the
//! star tracker. Each fresh star sample also corrects the bias estimate (integral
//! action, a second-order complementary filter):
//!
//! ```text
//!     b <- b - K_I T_star theta,     K_I = 1 / (tau tau_b),   tau_b = ESTIMATOR_BIAS_TIME_FACTOR tau
//! ```
//!
//! whose characteristic equation `s^2 + s / tau + K_I = 0` has, for `tau_b >> tau`, the
//! attitude root near `-1 / tau` and the bias root near `-1 / tau_b` (108 s for the
//! suggested `tau`): the bias converges over `tau_b`, the attitude correction keeps its
//! time constant, and the estimate has no steady error under a constant bias.
//!
//! **Correction.** With `theta = log(q^-1 (x) q_star)` (bus frame, shortest rotation),
//! each fresh sample moves the estimate by the fraction `k` of it:
//! `q <- q (x) exp(k theta / 2)`. An error the gyro does not see (its bias, noise,
//! an initial offset) decays as `(1 - k)^m` over `m` samples, that is as `exp(-t / tau)`,
//! with
//!
//! ```text
//!     k = 1 - exp(-T_star / tau),   T_star = 1 / star_tracker_rate_hz.
//! ```
//!
//! In the frequency domain this is the complementary pair: the star tracker enters
//! through `1 / (tau s + 1)`, the integrated gyro through `tau s / (tau s + 1)`, so true
//! motion passes without lag at any `tau`; `tau` only chooses which sensor's error is
//! kept at which frequency. The star tracker's white noise `sigma` leaves
//! `sigma^2 k / (2 - k) ~ sigma^2 T_star / (2 tau)` in the estimate, the gyro's angle
//! random walk `N` adds about `N^2 tau`; they balance at `tau = sigma sqrt(T_star / 2) / N`,
//! 5.4 s for the reference sensors (5 arcsec at 10 Hz, 1e-6 rad/s/sqrt(Hz)), hence
//! [`SUGGESTED_ESTIMATOR_TIME_CONSTANT_S`]. The first valid sample sets the estimate
//! outright (no estimate exists before it).
//!
//! **Plausibility.** A fresh gyro sample with a component not finite or beyond
//! `gyro_rate_limit_rad_s` (the gyro's range: a healthy gyro saturates there) is refused
//! and the last good rate held. A star-tracker quaternion with a non-finite component or
//! a norm off by more than [`QUATERNION_NORM_TOLERANCE`] is refused as malformed.
//!
//! **Innovation gate.** The innovation `theta` of a star sample is split into its
//! component about the boresight `b` and the rest, and normalised (chi-square, 3 degrees
//! of freedom):
//!
//! ```text
//!     d^2 = |theta - (theta.b) b|^2 / s_c^2 + (theta.b)^2 / s_a^2
//!     s^2 = sigma^2 + N^2 t + (b_r t)^2 + (L |w|)^2      (s_c from sigma_c, s_a from sigma_a)
//! ```
//!
//! with `sigma_c`, `sigma_a` the innovation sigmas, `t` the time since the last accepted
//! sample (the gyro-only error grows with the angle random walk `N` and the residual
//! bias `b_r`: the gate widens so that a long dropout does not lock the star tracker
//! out) and `L |w|` the lag of the uncompensated latency at the current rate. A sample
//! with `d > star_gate_sigmas` is refused and counted, and the estimate is not moved.
//! For Gaussian innovations the false refusal probability is the chi-square tail
//! `P(chi2_3 > k^2)`: 7.6e-8 at the suggested `k = 6` (one false refusal in some 4
//! years at 10 Hz, each costing only that sample).
//!
//! **Release.** If [`STAR_GATE_RELEASE_SAMPLES`] samples in a row are refused and each
//! agrees with the previous refused one (their innovations differ by less than the gate
//! in the tracker's own sigmas, `sqrt 2` wider for the difference of two samples), the
//! tracker is consistent with itself and the gyro while the estimate is off (a gyro bias
//! beyond `b_r` over a long dropout): the last one re-anchors the estimate, counted.
//! Outliers (misidentified stars, spikes) fall in random directions and are isolated,
//! so they never form such a run.
//!
//! **Staleness.** `t_g`, the time since the last valid gyro sample, and `t`, since the
//! last accepted star sample, give the [`EstimateStatus`]:
//!
//! | condition | status | the estimate |
//! |---|---|---|
//! | `t_g > gyro_stale_limit_s` | `GyroStale` | not propagated, [`AttitudeEstimator::attitude`] `None`; the next star sample after the gyro is back re-anchors |
//! | `t > star_stale_limit_s` | `StarStale` | gyro-only propagation, flagged stale (its error bound passed) |
//! | `t > 2 T_star` (a sample missed) | `GyroOnly` | gyro-only propagation |
//! | otherwise | `Valid` | |
//!
//! A tick gap longer than [`MAX_PROPAGATION_GAP_TICKS`] (a lost link) is not bridged:
//! no estimate ([`EstimateStatus::NoEstimate`]) until the next star sample re-anchors.
//! A re-anchoring sample is taken without the gate (there is nothing to gate it
//! against), as the first sample is. Every refusal and status change is reported as an
//! [`EstimatorNotice`] of the update, which the fault-aware controller logs.
//!
//! [`SUGGESTED_ESTIMATOR_TIME_CONSTANT_S`]: crate::consts::SUGGESTED_ESTIMATOR_TIME_CONSTANT_S

use nalgebra::{Quaternion, RealField, UnitQuaternion, Vector3};

use crate::consts::{
    ANCHOR_FOLD_HALF_ANGLE, ESTIMATOR_BIAS_TIME_FACTOR, MAX_PROPAGATION_GAP_TICKS, QUATERNION_NORM_TOLERANCE, STAR_GATE_RELEASE_SAMPLES,
};
use crate::frame::SensorFrame;
use crate::params::FswParams;

/// Counters of the estimator (saturating).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EstimatorTelemetry {
    /// Star-tracker samples used.
    pub star_accepted: u64,
    /// Star-tracker samples refused as malformed (non-finite, or not unit).
    pub star_rejected: u64,
    /// Star-tracker samples refused by the innovation gate (outliers).
    pub star_gated: u64,
    /// Re-anchors to the star tracker after [`STAR_GATE_RELEASE_SAMPLES`] consistent
    /// refusals in a row (the estimate, not the tracker, was off).
    pub star_released: u64,
    /// Gyro samples refused (non-finite or beyond the rate limit); the last good rate
    /// was held.
    pub gyro_rejected: u64,
    /// Ticks propagated with a held rate (no fresh, valid gyro sample).
    pub gyro_held: u64,
    /// Tick gaps longer than [`MAX_PROPAGATION_GAP_TICKS`], not propagated across.
    pub gaps_not_bridged: u64,
    /// Ticks with the gyro stale (no propagation, no estimate).
    pub gyro_stale_ticks: u64,
    /// Ticks of gyro-only propagation (a star sample missed, or refused).
    pub gyro_only_ticks: u64,
}

/// How far the estimate can be trusted (module docs, **Staleness**).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum EstimateStatus {
    /// No estimate: before the first star sample, or after an unbridged gap until the
    /// next one re-anchors.
    #[default]
    NoEstimate = 0,
    /// Gyro and star tracker current.
    Valid = 1,
    /// Propagated on the gyro alone since a star sample was missed.
    GyroOnly = 2,
    /// Propagated on the gyro alone for longer than `star_stale_limit_s`: flagged stale.
    StarStale = 3,
    /// No valid gyro sample for longer than `gyro_stale_limit_s`: no estimate.
    GyroStale = 4,
}

impl EstimateStatus {
    /// The wire code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// Its name (a static string).
    pub fn name(self) -> &'static str {
        match self {
            EstimateStatus::NoEstimate => "no-estimate",
            EstimateStatus::Valid => "valid",
            EstimateStatus::GyroOnly => "gyro-only",
            EstimateStatus::StarStale => "star-stale",
            EstimateStatus::GyroStale => "gyro-stale",
        }
    }

    /// The status from its wire code.
    pub fn from_code(code: u8) -> Option<Self> {
        [Self::NoEstimate, Self::Valid, Self::GyroOnly, Self::StarStale, Self::GyroStale].into_iter().find(|s| s.code() == code)
    }
}

/// Something an update refused or changed, for the event log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EstimatorNotice<T> {
    /// The first gyro sample of a run of refused ones: its largest component magnitude,
    /// rad/s (NaN if not finite).
    GyroRejected {
        /// The reading, rad/s.
        reading_rad_s: T,
    },
    /// A star sample refused by the gate.
    StarGated {
        /// Its normalised innovation `d`, sigmas.
        sigmas: T,
        /// Its innovation angle, rad.
        angle_rad: T,
    },
    /// A malformed star sample (non-finite or not unit).
    StarMalformed,
    /// The status changed.
    Status {
        /// The new status.
        new: EstimateStatus,
        /// The old status.
        old: EstimateStatus,
    },
}

/// The gate and staleness limits in the estimator's units (ticks, variances).
#[derive(Debug, Clone, Copy)]
struct Limits<T> {
    rate_limit: T,
    gyro_stale_ticks: u64,
    star_missed_ticks: u64,
    star_stale_ticks: u64,
    var_cross: T,
    var_about: T,
    boresight: Vector3<T>,
    latency_s: T,
    gate2: T,
    arw2: T,
    bias2: T,
}

/// `ceil(x)` as ticks, saturating (0 for a non-finite or negative `x`).
fn ticks<T: RealField + Copy>(x: T) -> u64 {
    match nalgebra::try_convert::<T, f64>(x.ceil()) {
        Some(t) if t.is_finite() && t >= 0.0 => {
            if t >= u64::MAX as f64 {
                u64::MAX
            } else {
                t as u64
            }
        }
        _ => 0,
    }
}

/// The bus attitude estimator.
#[derive(Debug, Clone, Copy)]
pub struct AttitudeEstimator<T> {
    /// The anchor of `q_inertial_from_bus`, once a star-tracker sample has set it.
    anchor: Option<UnitQuaternion<T>>,
    /// Rotation since the anchor, bus frame: `q = anchor (x) delta`.
    delta: UnitQuaternion<T>,
    /// The next valid star-tracker sample resets the estimate (after an unbridged gap).
    reanchor: bool,
    /// Last valid bus rate, bus frame, rad/s.
    omega_rad_s: Vector3<T>,
    /// A valid gyro sample has been seen (until then the rate is zero).
    has_rate: bool,
    /// Base period, s.
    dt_s: T,
    /// Fraction of the star-tracker error removed per sample, `k`.
    gain: T,
    /// Gyro bias estimate, bus frame, rad/s.
    bias_rad_s: Vector3<T>,
    /// `K_I T_star`, 1/s.
    bias_gain: T,
    limits: Limits<T>,
    /// Base ticks since the last valid gyro sample and since the last accepted star
    /// sample.
    since_gyro: u64,
    since_star: u64,
    /// The last fresh gyro sample was refused (a notice only at the first of a run).
    gyro_refusing: bool,
    /// Consecutive gated star samples consistent with each other, and the innovation of
    /// the last one.
    gated_run: (u32, Vector3<T>),
    status: EstimateStatus,
    notices: [Option<EstimatorNotice<T>>; 3],
    telemetry: EstimatorTelemetry,
}

/// The rotation `exp([0, phi / 2])` by the rotation vector `phi`, rad, for any length
/// including the tiny ones of one base tick (a series below 1e-2 rad: its first dropped
/// term, `|phi|^6 / 46080`, is below f64 rounding there).
pub fn rotation_exp<T: RealField + Copy>(phi: &Vector3<T>) -> UnitQuaternion<T> {
    let n2 = phi.norm_squared();
    let small: T = nalgebra::convert(1.0e-4);
    let (w, s) = if n2 < small {
        let c = |x: f64| -> T { nalgebra::convert(x) };
        // cos(n/2) and sin(n/2)/n as series in n^2.
        (T::one() - n2 / c(8.0) + n2 * n2 / c(384.0), c(0.5) - n2 / c(48.0) + n2 * n2 / c(3840.0))
    } else {
        let n = n2.sqrt();
        let half: T = nalgebra::convert(0.5);
        ((n * half).cos(), (n * half).sin() / n)
    };
    UnitQuaternion::new_unchecked(Quaternion::from_parts(w, phi * s))
}

/// The star-tracker sample as a unit quaternion, if it is finite and unit to
/// [`QUATERNION_NORM_TOLERANCE`].
pub fn star_quaternion<T: RealField + Copy>(wxyz: &[T; 4]) -> Option<UnitQuaternion<T>> {
    let [w, x, y, z] = *wxyz;
    let q = Quaternion::new(w, x, y, z);
    let tol: T = nalgebra::convert(QUATERNION_NORM_TOLERANCE);
    (wxyz.iter().all(|c| c.is_finite()) && (q.norm() - T::one()).abs() <= tol).then(|| UnitQuaternion::new_normalize(q))
}

impl<T: RealField + Copy> AttitudeEstimator<T> {
    /// An estimator with no estimate yet. `params` must have passed
    /// [`FswParams::validate`] (otherwise the gain may be non-finite; it is then
    /// replaced by 1, a plain reset to each sample).
    pub fn new(params: &FswParams<T>) -> Self {
        let t_star = T::one() / params.star_tracker_rate_hz;
        let gain = T::one() - (-t_star / params.estimator_time_constant_s).exp();
        let gain = if gain.is_finite() && gain > T::zero() && gain <= T::one() { gain } else { T::one() };
        let tau = params.estimator_time_constant_s;
        let bias_gain = t_star / (tau * tau * nalgebra::convert::<f64, T>(ESTIMATOR_BIAS_TIME_FACTOR));
        let bias_gain = if bias_gain.is_finite() && bias_gain >= T::zero() { bias_gain } else { T::zero() };
        let e = &params.estimator_limits;
        let base = params.base_rate_hz;
        let limits = Limits {
            rate_limit: e.gyro_rate_limit_rad_s,
            gyro_stale_ticks: ticks(e.gyro_stale_limit_s * base),
            // One sample missed: more than two periods since the last one.
            star_missed_ticks: ticks(t_star * base * nalgebra::convert(2.0)),
            star_stale_ticks: ticks(e.star_stale_limit_s * base),
            var_cross: e.star_sigma_cross_rad * e.star_sigma_cross_rad,
            var_about: e.star_sigma_about_rad * e.star_sigma_about_rad,
            boresight: e.star_boresight_bus,
            latency_s: e.star_latency_s,
            gate2: e.star_gate_sigmas * e.star_gate_sigmas,
            arw2: e.gyro_angle_random_walk * e.gyro_angle_random_walk,
            bias2: e.gyro_bias_residual_rad_s * e.gyro_bias_residual_rad_s,
        };
        Self {
            anchor: None,
            delta: UnitQuaternion::identity(),
            reanchor: false,
            omega_rad_s: Vector3::zeros(),
            has_rate: false,
            dt_s: T::one() / base,
            gain,
            bias_rad_s: Vector3::zeros(),
            bias_gain,
            limits,
            since_gyro: 0,
            since_star: 0,
            gyro_refusing: false,
            gated_run: (0, Vector3::zeros()),
            status: EstimateStatus::NoEstimate,
            notices: [None; 3],
            telemetry: EstimatorTelemetry::default(),
        }
    }

    /// The gyro bias estimate, bus frame, rad/s.
    pub fn gyro_bias_rad_s(&self) -> Vector3<T> {
        self.bias_rad_s
    }

    /// The correction gain per star-tracker sample, `k = 1 - exp(-T_star / tau)`.
    pub fn gain(&self) -> T {
        self.gain
    }

    /// The estimate `q_inertial_from_bus`, when there is a usable one (status
    /// `Valid`, `GyroOnly` or `StarStale`).
    pub fn attitude(&self) -> Option<UnitQuaternion<T>> {
        match self.status {
            EstimateStatus::NoEstimate | EstimateStatus::GyroStale => None,
            _ => self.held(),
        }
    }

    /// Whether [`Self::attitude`] has an estimate (without forming it).
    pub fn has_estimate(&self) -> bool {
        !matches!(self.status, EstimateStatus::NoEstimate | EstimateStatus::GyroStale) && self.anchor.is_some()
    }

    /// The estimate as held, whatever its status.
    fn held(&self) -> Option<UnitQuaternion<T>> {
        self.anchor.map(|a| a * self.delta)
    }

    /// How far the estimate can be trusted.
    pub fn status(&self) -> EstimateStatus {
        self.status
    }

    /// What the last update refused or changed (at most one gyro, one star and one
    /// status notice), taken: a second call returns none.
    pub fn take_notices(&mut self) -> [Option<EstimatorNotice<T>>; 3] {
        core::mem::take(&mut self.notices)
    }

    /// Folds the increment into the anchor.
    fn fold(&mut self) {
        if let Some(a) = self.anchor {
            let mut q = a * self.delta;
            q.renormalize();
            self.anchor = Some(q);
        }
        self.delta = UnitQuaternion::identity();
    }

    /// The last valid bus rate less the bias estimate, bus frame, rad/s (zero before
    /// the first sample).
    pub fn omega_bus_rad_s(&self) -> Vector3<T> {
        if self.has_rate { self.omega_rad_s - self.bias_rad_s } else { self.omega_rad_s }
    }

    /// Counters of the samples the estimator used, refused and bridged (saturating).
    pub fn telemetry(&self) -> &EstimatorTelemetry {
        &self.telemetry
    }

    /// The normalised innovation `d^2` of `theta` (module docs, **Innovation gate**).
    fn innovation_d2(&self, theta: &Vector3<T>) -> T {
        let l = &self.limits;
        let t = self.dt_s * nalgebra::convert::<f64, T>(self.since_star as f64);
        let lag = l.latency_s * self.omega_bus_rad_s().norm();
        let grow = l.arw2 * t + l.bias2 * t * t + lag * lag;
        let about = theta.dot(&l.boresight);
        let cross2 = (theta.norm_squared() - about * about).max(T::zero());
        cross2 / (l.var_cross + grow) + about * about / (l.var_about + grow)
    }

    /// The fresh gyro sample, if plausible (finite, each axis within the limit).
    fn plausible_rate(&self, w: &[T; 3]) -> Option<Vector3<T>> {
        let lim = self.limits.rate_limit;
        w.iter().all(|x| x.is_finite() && x.abs() <= lim).then(|| Vector3::from(*w))
    }

    fn notice(&mut self, slot: usize, n: EstimatorNotice<T>) {
        if let Some(s) = self.notices.get_mut(slot) {
            *s = Some(n);
        }
    }

    /// Advances the estimate to `frame`, `elapsed_ticks` base periods after the
    /// previous call (0 for the first frame, or a repeated tick: no propagation).
    /// Returns the usable estimate, if there is one.
    pub fn update(&mut self, frame: &SensorFrame<T>, elapsed_ticks: u64) -> Option<UnitQuaternion<T>> {
        self.notices = [None; 3];
        self.since_gyro = self.since_gyro.saturating_add(elapsed_ticks);
        self.since_star = self.since_star.saturating_add(elapsed_ticks);
        // Rate: the fresh sample if plausible, else the last good one. Before the first
        // valid sample the mean uses the new one alone.
        if frame.bus_gyro_fresh {
            match self.plausible_rate(&frame.omega_bus_rad_s) {
                Some(w) => {
                    self.omega_rad_s = w;
                    self.has_rate = true;
                    self.since_gyro = 0;
                    self.gyro_refusing = false;
                }
                None => {
                    inc(&mut self.telemetry.gyro_rejected);
                    inc(&mut self.telemetry.gyro_held);
                    if !self.gyro_refusing {
                        let w = &frame.omega_bus_rad_s;
                        let reading =
                            w.iter().find(|x| !x.is_finite()).copied().unwrap_or_else(|| w.iter().fold(T::zero(), |m, x| m.max(x.abs())));
                        self.notice(0, EstimatorNotice::GyroRejected { reading_rad_s: reading });
                    }
                    self.gyro_refusing = true;
                }
            }
        } else {
            inc(&mut self.telemetry.gyro_held);
        }
        // Counted from the first frame: until a first valid sample the rate is zero.
        let gyro_stale = self.since_gyro > self.limits.gyro_stale_ticks;

        // Propagation.
        if elapsed_ticks > MAX_PROPAGATION_GAP_TICKS {
            inc(&mut self.telemetry.gaps_not_bridged);
            self.reanchor = true;
        } else if gyro_stale && self.anchor.is_some() {
            // Nothing to propagate with: the held estimate is frozen, not used, and
            // replaced by the first star sample once the gyro is back.
            inc(&mut self.telemetry.gyro_stale_ticks);
            self.reanchor = true;
        } else if let (Some(_), true) = (self.anchor, elapsed_ticks > 0) {
            let dt = self.dt_s * nalgebra::convert::<f64, T>(elapsed_ticks as f64);
            let mut next = self.delta * rotation_exp(&(self.omega_bus_rad_s() * dt));
            next.renormalize();
            // The limit keeps `w dt` small; this guards a non-finite product anyway.
            if next.coords.iter().all(|c| c.is_finite()) {
                self.delta = next;
                if self.delta.imag().norm() > nalgebra::convert(ANCHOR_FOLD_HALF_ANGLE) {
                    self.fold();
                }
            } else {
                inc(&mut self.telemetry.gyro_rejected);
            }
        }

        // Correction.
        if frame.star_fresh && !gyro_stale {
            self.correct(frame);
        }

        let status = self.classify(gyro_stale);
        if status != self.status {
            self.notice(2, EstimatorNotice::Status { new: status, old: self.status });
            self.status = status;
        }
        if matches!(status, EstimateStatus::GyroOnly | EstimateStatus::StarStale) {
            inc(&mut self.telemetry.gyro_only_ticks);
        }
        self.attitude()
    }

    /// Takes a fresh star sample: malformed, gated, a re-anchor or a correction.
    fn correct(&mut self, frame: &SensorFrame<T>) {
        let Some(q_star) = star_quaternion(&frame.star_q_inertial_from_bus) else {
            inc(&mut self.telemetry.star_rejected);
            self.notice(1, EstimatorNotice::StarMalformed);
            return;
        };
        let corrected = match self.held() {
            Some(q) if !self.reanchor => 'gate: {
                let theta = (q.inverse() * q_star).scaled_axis();
                let d2 = self.innovation_d2(&theta);
                if d2 > self.limits.gate2 || !d2.is_finite() {
                    inc(&mut self.telemetry.star_gated);
                    self.notice(1, EstimatorNotice::StarGated { sigmas: d2.sqrt(), angle_rad: theta.norm() });
                    // Is the tracker consistent with itself (and the gyro) since the last
                    // refusal? Then the estimate, not the tracker, is off.
                    let (run, last) = self.gated_run;
                    let diff = theta - last;
                    let l = &self.limits;
                    let about = diff.dot(&l.boresight);
                    let cross2 = (diff.norm_squared() - about * about).max(T::zero());
                    let consistent = cross2 / l.var_cross + about * about / l.var_about <= l.gate2 * nalgebra::convert(2.0);
                    let run = if run > 0 && consistent { run.saturating_add(1) } else { 1 };
                    self.gated_run = (run, theta);
                    if run < STAR_GATE_RELEASE_SAMPLES {
                        return;
                    }
                    inc(&mut self.telemetry.star_released);
                    break 'gate q_star;
                }
                let b = self.bias_rad_s - theta * self.bias_gain;
                if b.iter().all(|x| x.is_finite()) {
                    self.bias_rad_s = b;
                }
                let mut c = q * rotation_exp(&(theta * self.gain));
                c.renormalize();
                c
            }
            _ => q_star,
        };
        inc(&mut self.telemetry.star_accepted);
        self.gated_run = (0, Vector3::zeros());
        self.anchor = Some(corrected);
        self.delta = UnitQuaternion::identity();
        self.reanchor = false;
        self.since_star = 0;
    }

    fn classify(&self, gyro_stale: bool) -> EstimateStatus {
        let l = &self.limits;
        if self.anchor.is_none() || (self.reanchor && !gyro_stale) {
            EstimateStatus::NoEstimate
        } else if gyro_stale {
            EstimateStatus::GyroStale
        } else if self.since_star > l.star_stale_ticks {
            EstimateStatus::StarStale
        } else if self.since_star > l.star_missed_ticks {
            EstimateStatus::GyroOnly
        } else {
            EstimateStatus::Valid
        }
    }
}

fn inc(x: &mut u64) {
    *x = x.saturating_add(1);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{ARCSEC, c, f, reference_params, v};

    extern crate std;

    fn frame<T: RealField + Copy>(tick: u64, q: Option<UnitQuaternion<T>>, omega: Vector3<T>) -> SensorFrame<T> {
        let mut fr = SensorFrame::<T> { tick, ..SensorFrame::default() };
        if let Some(q) = q {
            let q = q.into_inner();
            fr.star_q_inertial_from_bus = [q.w, q.i, q.j, q.k];
            fr.star_fresh = true;
        }
        fr.omega_bus_rad_s = omega.into();
        fr.bus_gyro_fresh = true;
        fr
    }

    /// A constant rate for 1 s (1000 ticks) turns the estimate by `w * 1 s`.
    fn propagates<T: RealField + Copy>(tol: f64) {
        let mut est = AttitudeEstimator::new(&reference_params::<T>());
        let q0 = UnitQuaternion::from_scaled_axis(v::<T>(0.1, -0.2, 0.3));
        let w = v::<T>(0.01, 0.02, -0.015);
        assert_eq!(est.update(&frame(0, Some(q0), w), 0), Some(q0));
        for k in 1..=1000 {
            est.update(&frame(k, None, w), 1);
        }
        let expect = q0 * UnitQuaternion::from_scaled_axis(w);
        let err = f(est.attitude().unwrap().angle_to(&expect));
        assert!(err < tol, "propagation error {err:e} rad");
        assert_eq!(est.telemetry().gyro_held, 0);
    }

    #[test]
    fn propagates_f64() {
        propagates::<f64>(1e-12);
    }

    #[test]
    fn propagates_f32() {
        // 1000 f32 products: rounding ~1e-7 each, a random walk.
        propagates::<f32>(2e-5);
    }

    /// An error the gyro does not see decays as the documented second-order filter says.
    /// Reference: the scalar recursion of the module docs' update, per star sample `m`
    /// (all rotations are about x, so they commute and the recursion is exact): the
    /// estimate `x` (minus the truth) moves by `-b T_star`, then `b <- b + g x`,
    /// `x <- (1 - k) x`, with `k = 1 - exp(-T_star / tau)` and `g = T_star / (20 tau^2)`.
    /// Without the bias loop the error left after `tau` would be `e^-1`; the loop takes
    /// part of the offset for a bias, so it is less.
    fn corrects_with_time_constant<T: RealField + Copy>(tol: f64) {
        let mut p = reference_params::<T>();
        // The 0.01 rad offset is some 400 innovation sigmas: this test is of the filter's
        // dynamics, so the gate is opened.
        p.estimator_limits.star_gate_sigmas = c(1e6);
        let mut est = AttitudeEstimator::new(&p);
        let tau = f(p.estimator_time_constant_s);
        let k = f(est.gain());
        assert!((k - (1.0 - (-0.1f64 / tau).exp())).abs() < 1e-6, "k = {k}");
        let zero = Vector3::zeros();
        est.update(&frame(0, Some(UnitQuaternion::identity()), zero), 0);
        // The truth is 0.01 rad about x away from the estimate and stays there.
        let truth = UnitQuaternion::from_scaled_axis(v::<T>(0.01, 0.0, 0.0));
        let ticks_per_star = 100;
        let n = (tau * 1000.0).round() as u64;
        for t in 1..=n {
            let q = (t % ticks_per_star == 0).then_some(truth);
            est.update(&frame(t, q, zero), 1);
        }
        let (t_star, g) = (0.1, 0.1 / (20.0 * tau * tau));
        let (mut x, mut b) = (-0.01f64, 0.0f64);
        for _ in 0..n / ticks_per_star {
            x -= b * t_star;
            b += g * x;
            x *= 1.0 - k;
        }
        let left = f(est.attitude().unwrap().angle_to(&truth)) / 0.01;
        let want = x.abs() / 0.01;
        assert!(want < (-1.0f64).exp(), "the bias loop speeds the correction up");
        assert!((left - want).abs() < tol, "error left after tau: {left}, expected {want}");
    }

    /// A constant gyro bias is estimated: after five bias time constants (`20 tau` each)
    /// the estimate is within `e^-5` (0.7 %, 2 % allowed for the attitude root's share) of
    /// it, and the attitude estimate sits on the truth.
    #[test]
    fn estimates_gyro_bias() {
        let p = reference_params::<f64>();
        let mut est = AttitudeEstimator::new(&p);
        let tau = p.estimator_time_constant_s;
        let bias = Vector3::new(2e-6, -1e-6, 5e-7);
        est.update(&frame(0, Some(UnitQuaternion::identity()), bias), 0);
        let n = (5.0 * 20.0 * tau * 1000.0) as u64;
        for t in 1..=n {
            let q = (t % 100 == 0).then(UnitQuaternion::identity);
            est.update(&frame(t, q, bias), 1);
        }
        let err = (est.gyro_bias_rad_s() - bias).norm() / bias.norm();
        assert!(err < 0.02, "bias estimate {:?} vs {bias:?}", est.gyro_bias_rad_s());
        let angle = est.attitude().unwrap().angle();
        assert!(angle < 0.02 * bias.norm() * tau, "attitude offset {angle:e} rad");
    }

    /// A constant gyro bias under star-tracker noise (5 arcsec across, 30 arcsec about
    /// the z boresight, seeded): after 1000 s (nine bias time constants: the initial
    /// error is down to 1e-4 of the bias) each axis of the bias estimate is within 5
    /// sigma of the bias, sigma the steady spread the noise leaves through the filter.
    /// Reference: that spread from the scalar recursion per star sample (the module
    /// docs' update with `x` the estimate's error, `e` the bias estimate's, `n` the
    /// sample's noise: `theta = n - x`, `e <- e + g theta`, `x <- x + k theta`, then
    /// `x <- x + e T_star`), its 2x2 covariance iterated to the fixed point.
    #[test]
    fn estimates_gyro_bias_under_star_noise() {
        let p = reference_params::<f64>();
        let mut est = AttitudeEstimator::new(&p);
        let (k, g, t) = (est.gain(), est.bias_gain, 0.1);
        // Steady variance of `e` per unit noise variance.
        let (mut cxx, mut cxe, mut cee) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..100_000 {
            // Correction: x' = (1 - k) x + k n, e' = e - g x + g n.
            let (xx, xe, ee) =
                ((1.0 - k) * (1.0 - k) * cxx + k * k, (1.0 - k) * (cxe - g * cxx) + k * g, cee - 2.0 * g * cxe + g * g * cxx + g * g);
            // Propagation: x'' = x' + e' T.
            (cxx, cxe, cee) = (xx + 2.0 * t * xe + t * t * ee, xe + t * ee, ee);
        }
        let spread = cee.sqrt();
        let (n_c, n_a) = (5.0 * ARCSEC, 30.0 * ARCSEC);
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut gauss = || {
            (0..12)
                .map(|_| {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    (seed >> 11) as f64 / (1u64 << 53) as f64
                })
                .sum::<f64>()
                - 6.0
        };
        let bias = Vector3::new(2e-6, -1e-6, 5e-7);
        est.update(&frame(0, Some(UnitQuaternion::identity()), bias), 0);
        for tick in 1..=1_000_000u64 {
            let q = (tick % 100 == 0).then(|| UnitQuaternion::from_scaled_axis(Vector3::new(gauss() * n_c, gauss() * n_c, gauss() * n_a)));
            est.update(&frame(tick, q, bias), 1);
        }
        let err = est.gyro_bias_rad_s() - bias;
        let allowed = Vector3::new(n_c, n_c, n_a) * (5.0 * spread) + bias.abs() * 1e-4;
        std::println!("bias estimate error {err:?} rad/s, allowed {allowed:?} (spread {spread:e} per rad of noise)");
        assert!(err.iter().zip(allowed.iter()).all(|(e, a)| e.abs() < *a), "error {err:?} vs {allowed:?}");
        assert_eq!(est.telemetry().star_gated, 0);
    }

    #[test]
    fn corrects_with_time_constant_f64() {
        corrects_with_time_constant::<f64>(1e-9);
    }

    #[test]
    fn corrects_with_time_constant_f32() {
        corrects_with_time_constant::<f32>(1e-3);
    }

    /// The exponential agrees with nalgebra's for ordinary angles, on both sides of the
    /// series threshold.
    #[test]
    fn rotation_exp_matches_closed_form() {
        for n in [1e-9f64, 1e-5, 3e-3, 9.99e-3, 1.001e-2, 0.1, 1.0, 3.0] {
            let phi = Vector3::new(0.3, -0.5, 0.8).normalize() * n;
            let a = rotation_exp(&phi);
            let b = UnitQuaternion::from_scaled_axis(phi);
            assert!((a.coords - b.coords).norm() < 1e-15, "n = {n}");
            assert!((a.coords.norm() - 1.0).abs() < 1e-15);
        }
    }

    /// Slow rates are not lost in f32 (nalgebra's `from_scaled_axis` returns the identity
    /// below twice the epsilon, 2.4e-7 rad, which is 2.4e-4 rad/s at 1 kHz).
    #[test]
    fn slow_rate_not_lost_f32() {
        let w = v::<f32>(1e-4, -5e-5, 2e-5);
        assert_eq!(UnitQuaternion::from_scaled_axis(w * 1e-3), UnitQuaternion::identity(), "the pitfall");
        let mut est = AttitudeEstimator::new(&reference_params::<f32>());
        let q0 = UnitQuaternion::from_euler_angles(0.3f32, -0.2, 1.0);
        est.update(&frame(0, Some(q0), w), 0);
        for k in 1..=10_000 {
            est.update(&frame(k, None, w), 1);
        }
        let turned = q0.inverse() * est.attitude().unwrap();
        let expect = w * 10.0;
        let err = f((turned.scaled_axis() - expect).norm()) / f(expect.norm());
        assert!(err < 1e-3, "10 s at 1e-4 rad/s: relative error {err:e}");
    }

    #[test]
    fn rejects_bad_samples_without_panicking() {
        let mut est = AttitudeEstimator::new(&reference_params::<f32>());
        let mut fr = frame::<f32>(0, None, Vector3::zeros());
        fr.star_fresh = true;
        for q in [[f32::NAN, 0.0, 0.0, 0.0], [0.0; 4], [2.0, 0.0, 0.0, 0.0], [1.0, f32::INFINITY, 0.0, 0.0]] {
            fr.star_q_inertial_from_bus = q;
            assert_eq!(est.update(&fr, 0), None);
        }
        assert_eq!(est.telemetry().star_rejected, 4);
        // A gyro NaN is refused and the last good rate held.
        let w = v::<f32>(0.01, 0.0, 0.0);
        est.update(&frame(1, Some(UnitQuaternion::identity()), w), 1);
        let mut bad = frame::<f32>(2, None, Vector3::zeros());
        bad.omega_bus_rad_s = [f32::NAN, 0.0, 0.0];
        let q = est.update(&bad, 1).unwrap();
        assert!(q.coords.iter().all(|x| x.is_finite()));
        assert_eq!(est.omega_bus_rad_s(), w);
        assert_eq!(est.telemetry().gyro_rejected, 1);
        // An absurd (finite) rate does not make the estimate non-finite.
        let mut absurd = frame::<f32>(3, None, Vector3::zeros());
        absurd.omega_bus_rad_s = [f32::MAX, f32::MAX, f32::MAX];
        let q = est.update(&absurd, 1).unwrap();
        assert!(q.coords.iter().all(|x| x.is_finite()));
        // A long gap is not bridged; the next sample re-anchors.
        let target = UnitQuaternion::from_scaled_axis(v::<f32>(0.0, 0.5, 0.0));
        est.update(&frame(1000, None, Vector3::zeros()), 997);
        assert_eq!(est.telemetry().gaps_not_bridged, 1);
        assert_eq!(est.update(&frame(1001, Some(target), Vector3::zeros()), 1), Some(target));
    }

    fn star<T: RealField + Copy>(fr: &mut SensorFrame<T>, q: UnitQuaternion<T>) {
        let q = q.into_inner();
        fr.star_q_inertial_from_bus = [q.w, q.i, q.j, q.k];
        fr.star_fresh = true;
    }

    /// Implausible gyro samples (1e30 rad/s, NaN, one just past the 0.35 rad/s range)
    /// are refused and the last good rate held. Reference: the truth turns at the
    /// constant `w`, so with the bad samples replaced by `w` the estimate is
    /// `q0 (x) exp(w t)` (closed form); had one 1e30 sample been integrated the estimate
    /// would be anywhere. Stars (of the truth) every 100 ticks keep the status valid.
    fn implausible_gyro_refused<T: RealField + Copy>(tol: f64) {
        let mut est = AttitudeEstimator::new(&reference_params::<T>());
        let q0 = UnitQuaternion::from_scaled_axis(v::<T>(0.2, 0.1, -0.3));
        let w = v::<T>(2e-3, -1e-3, 5e-4);
        est.update(&frame(0, Some(q0), w), 0);
        let bad: [[T; 3]; 3] = [[c(1e30), c(0.0), c(0.0)], [c(0.0), c(f64::NAN), c(0.0)], [c(0.0), c(0.0), c(-0.3501)]];
        let mut refused = 0;
        for k in 1..=1000u64 {
            let truth = q0 * UnitQuaternion::from_scaled_axis(w * c::<T>(k as f64 * 1e-3));
            let mut fr = frame(k, (k % 100 == 0).then_some(truth), w);
            if k % 7 == 0 {
                fr.omega_bus_rad_s = bad[((k / 7 - 1) % 3) as usize];
                refused += 1;
            }
            est.update(&fr, 1);
            let notices = est.take_notices();
            if k % 7 == 0 {
                assert!(matches!(notices[0], Some(EstimatorNotice::GyroRejected { .. })), "tick {k}: {notices:?}");
            }
            if k == 7 {
                assert_eq!(notices[0], Some(EstimatorNotice::GyroRejected { reading_rad_s: c(1e30) }));
            }
            assert_eq!(est.status(), EstimateStatus::Valid, "tick {k}");
        }
        let expect = q0 * UnitQuaternion::from_scaled_axis(w);
        let err = f(est.attitude().unwrap().angle_to(&expect));
        assert!(err < tol, "estimate off the held-rate propagation by {err:e} rad");
        assert_eq!(est.telemetry().gyro_rejected, refused);
        assert_eq!(est.telemetry().star_gated, 0);
        assert!((est.omega_bus_rad_s() - w).norm() < c(1e-6));
    }

    #[test]
    fn implausible_gyro_refused_f64() {
        implausible_gyro_refused::<f64>(1e-9);
    }

    #[test]
    fn implausible_gyro_refused_f32() {
        // 1000 f32 steps, ~1e-7 rounding each, as in `propagates_f32`.
        implausible_gyro_refused::<f32>(2e-5);
    }

    /// Star-tracker outliers are gated, counted and not pulled toward. The truth is at
    /// rest at the identity, with stars of it every 100 ticks. Reference (by hand, the
    /// module docs' `d` with the reference sigmas 5.4 arcsec across and 30 about the z
    /// boresight, `t` = 0.1 s adding 1e-13 rad^2, nothing): a 180 deg flip is some 2e4
    /// sigmas; a 60 arcsec misidentification about x is 60 / 5.4 = 11.1 sigmas; a spike
    /// of 60 arcsec about every axis `sqrt(2 (60/5.4)^2 + (60/30)^2)` = 15.8 sigmas: all
    /// beyond 6, refused, and the estimate stays at the identity. A 10 arcsec offset
    /// about x (1.85 sigmas) passes and moves the estimate by `k` of it.
    fn star_outliers_gated<T: RealField + Copy>(tol: f64) {
        let p = reference_params::<T>();
        let mut est = AttitudeEstimator::new(&p);
        let zero = Vector3::zeros();
        est.update(&frame(0, Some(UnitQuaternion::identity()), zero), 0);
        let a = 60.0 * ARCSEC;
        let outliers = [
            (10u64, UnitQuaternion::from_scaled_axis(v::<T>(core::f64::consts::PI, 0.0, 0.0))),
            (20, UnitQuaternion::from_scaled_axis(v::<T>(a, 0.0, 0.0))),
            (30, UnitQuaternion::from_scaled_axis(v::<T>(a, a, a))),
        ];
        let mut seen = 0;
        for k in 1..=3500u64 {
            let mut fr = frame::<T>(k, None, zero);
            if k % 100 == 0 {
                let m = k / 100;
                let q = outliers.iter().find(|(at, _)| *at == m).map_or(UnitQuaternion::identity(), |(_, q)| *q);
                star(&mut fr, q);
            }
            est.update(&fr, 1);
            if let Some(EstimatorNotice::StarGated { sigmas, .. }) = est.take_notices()[1] {
                let want = [2.0e4, 60.0 / 5.4, (2.0 * (60.0f64 / 5.4).powi(2) + 4.0).sqrt()];
                let w = want.get(seen).copied().unwrap();
                assert!(f(sigmas) > 6.0 && (seen == 0 || (f(sigmas) / w - 1.0).abs() < 0.01), "d = {} vs {w}", f(sigmas));
                seen += 1;
            }
            assert!(f(est.attitude().unwrap().angle()) < tol, "tick {k}: pulled toward an outlier");
        }
        assert_eq!((seen, est.telemetry().star_gated, est.telemetry().star_accepted), (3, 3, 33));
        assert_eq!(est.telemetry().star_released, 0);
        // An inlier moves the estimate by k of it.
        let mut fr = frame::<T>(3600, None, zero);
        star(&mut fr, UnitQuaternion::from_scaled_axis(v::<T>(10.0 * ARCSEC, 0.0, 0.0)));
        est.update(&fr, 100);
        let moved = f(est.attitude().unwrap().angle());
        let k = 1.0 - (-0.1f64 / 5.0).exp();
        assert!((moved / (k * 10.0 * ARCSEC) - 1.0).abs() < 1e-3, "moved {moved:e}");
    }

    #[test]
    fn star_outliers_gated_f64() {
        star_outliers_gated::<f64>(1e-12);
    }

    #[test]
    fn star_outliers_gated_f32() {
        // The identity stays exact in f32 too, but for the renormalisations' rounding.
        star_outliers_gated::<f32>(1e-6);
    }

    /// A stale gyro: after the last valid sample at tick 10 the estimate stays usable for
    /// the limit (0.1 s = 100 ticks, so through tick 110) and is flagged `GyroStale`, with
    /// no attitude, from tick 111; stars meanwhile are not taken. Back at tick 350, the
    /// gyro alone does not restore it (the held estimate is frozen): the next star
    /// (tick 400) re-anchors it, at that sample.
    #[test]
    fn stale_gyro_flags_the_estimate() {
        let mut est = AttitudeEstimator::new(&reference_params::<f64>());
        let w = Vector3::new(1e-3, 0.0, 0.0);
        est.update(&frame(0, Some(UnitQuaternion::identity()), w), 0);
        let target = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 0.4));
        let mut stale_at = None;
        for k in 1..=500u64 {
            let mut fr = frame(k, None, w);
            fr.bus_gyro_fresh = !(11..350).contains(&k);
            if k % 100 == 0 {
                star(&mut fr, target);
            }
            est.update(&fr, 1);
            if let Some(EstimatorNotice::Status { new: EstimateStatus::GyroStale, .. }) = est.take_notices()[2] {
                stale_at = Some(k);
            }
            let usable = est.attitude().is_some();
            if k == 400 {
                assert_eq!(est.attitude(), Some(target), "re-anchored to the star");
            }
            match k {
                ..=110 => assert!(usable && est.status() != EstimateStatus::GyroStale, "tick {k}"),
                111..350 => assert_eq!((usable, est.status()), (false, EstimateStatus::GyroStale), "tick {k}"),
                350..400 => assert_eq!((usable, est.status()), (false, EstimateStatus::NoEstimate), "tick {k}"),
                _ => assert!(usable && est.status() == EstimateStatus::Valid, "tick {k}"),
            }
        }
        assert_eq!(stale_at, Some(111));
        assert_eq!(est.telemetry().gyro_stale_ticks, 350 - 111);
    }

    /// Star-tracker dropouts with the truth turning at `w` and the gyro biased by `b`
    /// (not yet estimated), so the gyro-only estimate drifts by `b t`.
    /// Returns the statuses seen (with their first tick), the counters and the
    /// estimate's error from the truth at the end.
    fn dropout(from_s: f64, to_s: f64, end_s: f64, b: f64) -> (std::vec::Vec<(u64, EstimateStatus)>, EstimatorTelemetry, f64) {
        let mut est = AttitudeEstimator::new(&reference_params::<f64>());
        let w = Vector3::new(0.0, 1e-4, 0.0);
        let bias = Vector3::new(b, 0.0, 0.0);
        let truth = |k: u64| UnitQuaternion::from_scaled_axis(w * (k as f64 * 1e-3));
        est.update(&frame(0, Some(truth(0)), w + bias), 0);
        let mut seen = std::vec![(0, est.status())];
        let n = (end_s * 1000.0) as u64;
        for k in 1..=n {
            let t = k as f64 * 1e-3;
            let has_star = k % 100 == 0 && !(from_s..to_s).contains(&t);
            est.update(&frame(k, has_star.then(|| truth(k)), w + bias), 1);
            if seen.last().map(|s| s.1) != Some(est.status()) {
                seen.push((k, est.status()));
            }
        }
        let err = est.attitude().unwrap().angle_to(&truth(n));
        (seen, *est.telemetry(), err)
    }

    /// A short dropout (2 s from t = 1 s): gyro-only from the first missed sample's
    /// period on (more than 2 T_star = 200 ticks after the last star at tick 900: tick
    /// 1101), never stale, valid again at the first sample back (tick 3000), nothing gated.
    #[test]
    fn short_star_dropout_is_gyro_only() {
        let (seen, tm, err) = dropout(0.95, 2.95, 4.0, 1e-7);
        assert_eq!(seen, [(0, EstimateStatus::Valid), (1101, EstimateStatus::GyroOnly), (3000, EstimateStatus::Valid)]);
        assert_eq!((tm.star_gated, tm.gyro_only_ticks), (0, 1899));
        // The unestimated bias leaves the filter `b tau` (5e-7 rad) behind at most, the
        // dropout adds `b t` (2e-7 rad), which the second of samples since only reduces.
        assert!(err < 1e-7 * (5.0 + 2.0), "err {err:e}");
    }

    /// A long dropout (400 s): gyro-only, then flagged stale once the star-stale limit
    /// (300 s of the test parameters: tick 900 + 300 000 + 1) has passed. The gyro bias
    /// (1e-6 rad/s, twenty times the residual the gate assumes) has taken the estimate
    /// 400 urad (82 arcsec) off: the gate, widened to
    /// `sqrt(sigma^2 + N^2 t + (b_r t)^2)` = 38 urad, still refuses it (10.5 sigmas), but
    /// the tracker agrees with itself, so the tenth refused sample (1 s later) re-anchors.
    #[test]
    fn long_star_dropout_goes_stale_and_recovers() {
        let (seen, tm, err) = dropout(0.95, 400.95, 405.0, 1e-6);
        assert_eq!(
            seen,
            [
                (0, EstimateStatus::Valid),
                (1101, EstimateStatus::GyroOnly),
                (300_901, EstimateStatus::StarStale),
                (401_900, EstimateStatus::Valid)
            ]
        );
        assert_eq!((tm.star_gated, tm.star_released), (10, 1));
        // Re-anchored 3.1 s before the end and propagated with the biased gyro since
        // (the bias estimate is still small): b 3.1 s.
        assert!(err < 1e-6 * 3.2, "err {err:e}");
    }

    /// The same run in f32 and f64: noisy stars (5 arcsec, a seeded generator), the
    /// outliers and implausible gyro samples of the tests above. Reference: the f64 run;
    /// the f32 estimate stays within 2e-6 rad of it (the module docs' f32 precision, plus
    /// margin) and every sample is accepted or refused alike.
    #[test]
    fn f32_and_f64_agree() {
        fn run<T: RealField + Copy>() -> (UnitQuaternion<f64>, EstimatorTelemetry) {
            let mut est = AttitudeEstimator::new(&reference_params::<T>());
            let w = Vector3::new(3e-4, -2e-4, 1e-4);
            let mut seed = 0x2545_f491_4f6c_dd1du64;
            let mut gauss = || {
                // Sum of 12 uniforms less 6: unit variance, near Gaussian.
                (0..12)
                    .map(|_| {
                        seed ^= seed << 13;
                        seed ^= seed >> 7;
                        seed ^= seed << 17;
                        (seed >> 11) as f64 / (1u64 << 53) as f64
                    })
                    .sum::<f64>()
                    - 6.0
            };
            let cv = |x: Vector3<f64>| x.map(c::<T>);
            for k in 0..=20_000u64 {
                let truth = UnitQuaternion::from_scaled_axis(w * (k as f64 * 1e-3));
                let mut fr = frame::<T>(k, None, cv(w));
                if k % 100 == 0 {
                    let noise = Vector3::new(gauss(), gauss(), gauss() * 6.0) * (5.0 * ARCSEC);
                    let m = k / 100;
                    let off = if m % 37 == 5 { Vector3::new(60.0 * ARCSEC, 0.0, 0.0) } else { Vector3::zeros() };
                    let q = truth * UnitQuaternion::from_scaled_axis(noise + off);
                    let q = q.into_inner();
                    star(&mut fr, UnitQuaternion::new_unchecked(Quaternion::new(c(q.w), c(q.i), c(q.j), c(q.k))));
                }
                if k % 501 == 3 {
                    fr.omega_bus_rad_s = [c(1e30), c(0.0), c(0.0)];
                }
                est.update(&fr, u64::from(k > 0));
            }
            let q = est.attitude().unwrap().into_inner();
            let q = Quaternion::new(f(q.w), f(q.i), f(q.j), f(q.k));
            (UnitQuaternion::new_normalize(q), *est.telemetry())
        }
        let (q64, t64) = run::<f64>();
        let (q32, t32) = run::<f32>();
        assert!(q64.angle_to(&q32) < 2e-6, "f32 off f64 by {:e} rad", q64.angle_to(&q32));
        assert_eq!(t32, t64);
        assert_eq!(t64.star_gated, 6);
        assert_eq!(t64.gyro_rejected, 40);
    }
}
