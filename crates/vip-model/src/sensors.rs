//! The sensors: what the flight software sees of the plant.
//!
//! | sensor | reads | frame, unit | 1-sigma noise | rate |
//! |---|---|---|---|---|
//! | star tracker (bus) | `q_e_from_bus (x) exp(theta / 2)` | unit quaternion | `theta_k ~ N(0, sigma_st^2)` each bus axis, `sigma_st = star_tracker_noise_arcsec * pi / 648000` rad | `star_tracker_rate_hz` |
//! | bus gyro | `omega_q + n` | bus frame, rad/s | `n_k ~ N(0, sigma_g^2)`, `sigma_g = gyro_noise_density sqrt(gyro_rate_hz)` | `gyro_rate_hz` |
//! | up gyro (on the CMG cluster) | `omega_p + n` | up frame, rad/s | as the bus gyro | `gyro_rate_hz` |
//! | length encoder, strut `i` | `l_i + n` | m | `strut_length_noise` | `strut_sensor_rate_hz` |
//! | load cell, strut `i` | `f_i + n` (tension positive) | N | `strut_force_noise` | `strut_sensor_rate_hz` |
//! | gimbal angle / rate encoders | `delta_j`, `delta_j'` | rad, rad/s | none (exact) | base rate |
//!
//! `sigma_g`: a rate white noise of density `N = gyro_noise_density` (the angle random
//! walk, rad/s/sqrt(Hz)) averaged over one sample period `1/f_s` has variance
//! `N^2 f_s`; successive samples are independent. The star tracker's error is a small
//! rotation in the bus frame, independent per axis and per sample.
//!
//! **Timing.** The base tick runs at the fastest configured sensor rate `f_b`; every
//! other rate `f` must divide it: divider `n = f_b / f`, an integer >= 1 computed and
//! checked at construction ([`SensorError::NotADivisor`]). At tick `k` a sensor with
//! divider `n` samples if `k mod n = 0` (so tick 0 samples every sensor) and otherwise
//! holds its last value (sample and hold); [`Sample::fresh`] says which. The gimbal
//! encoders sample every base tick. All strut sensors share one rate and one flag.
//!
//! **Failed struts.** A fractured strut's (either kind's) encoder still reads the distance between its
//! two joints (the broken strut's pieces are assumed to stay on their joints and the
//! encoder to keep measuring the joint-to-joint distance, which is what
//! [`crate::StrutOutput::length_m`] reports); its load cell reads zero force plus
//! noise (a captive one's too: its stop loads go through the housing, not the load
//! cell). A stuck strut's load cell reads the constraint force, which
//! [`crate::Evaluation`] already reports as its `force_n`; the degraded kinds' load
//! cells read their (degraded) axial force.
//!
//! **Noise.** Deterministic: channel `c` draws from [`Rng::for_stream`]`(seed, c)`, the
//! channel ids in [`stream`]. A channel draws only when it samples, so adding a strut,
//! or changing another sensor's rate or noise, never changes a channel's sequence. With
//! the noise switched off every sensor reads the exact value.

use core::fmt;

use nalgebra::{UnitQuaternion, Vector3};

use crate::cmg::CmgState;
use crate::config::SensorConfig;
use crate::consts::{MAX_STRUTS, NUM_CMGS};
use crate::dynamics::Evaluation;
use crate::rng::Rng;
use crate::state::PlantState;

/// Radians per arcsecond.
pub const RAD_PER_ARCSEC: f64 = core::f64::consts::PI / 648_000.0;

/// Noise channel ids (the `stream` of [`Rng::for_stream`]).
pub mod stream {
    /// Star tracker (its three axes, in order x, y, z).
    pub const STAR_TRACKER: u64 = 1;
    /// Bus gyro (x, y, z).
    pub const BUS_GYRO: u64 = 2;
    /// Up platform gyro (x, y, z).
    pub const UP_GYRO: u64 = 3;
    /// Length encoder of strut index `i` is `STRUT_LENGTH + i`.
    pub const STRUT_LENGTH: u64 = 0x100;
    /// Load cell of strut index `i` is `STRUT_FORCE + i`.
    pub const STRUT_FORCE: u64 = 0x200;
}

/// Why a sensor configuration is refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SensorError {
    /// A rate is not a positive finite number.
    BadRate {
        /// The configuration key.
        key: &'static str,
        /// The value, Hz.
        rate_hz: f64,
    },
    /// A noise level is negative or not finite.
    BadNoise {
        /// The configuration key.
        key: &'static str,
        /// The noise level given, in the unit of that field of
        /// [`SensorConfig`] (arcsec, rad/s/sqrt(Hz), m or N).
        value: f64,
    },
    /// A rate does not divide the base (fastest) rate a whole number of times.
    NotADivisor {
        /// The configuration key.
        key: &'static str,
        /// The value, Hz.
        rate_hz: f64,
        /// The base rate, Hz.
        base_hz: f64,
    },
}

impl fmt::Display for SensorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SensorError::BadRate { key, rate_hz } => write!(f, "sensors.{key} = {rate_hz}: must be a positive finite rate"),
            SensorError::BadNoise { key, value } => write!(f, "sensors.{key} = {value}: must be a finite, non-negative noise level"),
            SensorError::NotADivisor { key, rate_hz, base_hz } => {
                write!(f, "sensors.{key} = {rate_hz}: must divide the {base_hz} Hz base rate a whole number of times")
            }
        }
    }
}

impl core::error::Error for SensorError {}

/// One sensor's last reading.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample<T> {
    /// The value (held between samples).
    pub value: T,
    /// True if the sensor sampled at this tick.
    pub fresh: bool,
    /// Time of the sample that gave `value`, s.
    pub sampled_at_s: f64,
}

/// What the sensors read at one tick (sample and hold).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurements {
    /// The base tick of this frame.
    pub tick: u64,
    /// Time of this frame, s.
    pub t_s: f64,
    /// Star tracker: measured `q_e_from_bus`.
    pub star_tracker: Sample<UnitQuaternion<f64>>,
    /// Bus gyro: bus rate, bus frame, rad/s.
    pub bus_gyro_rad_s: Sample<Vector3<f64>>,
    /// Up gyro: up platform rate, up frame, rad/s.
    pub up_gyro_rad_s: Sample<Vector3<f64>>,
    /// Number of struts (the first `n_struts` entries of the strut arrays are meaningful).
    pub n_struts: usize,
    /// Length encoders, by strut index, m.
    pub strut_length_m: Sample<[f64; MAX_STRUTS]>,
    /// Load cells, axial force, tension positive, by strut index, N.
    pub strut_force_n: Sample<[f64; MAX_STRUTS]>,
    /// Gimbal angle encoders, by CMG index, rad.
    pub gimbal_angle_rad: Sample<[f64; NUM_CMGS]>,
    /// Gimbal rate encoders, by CMG index, rad/s.
    pub gimbal_rate_rad_s: Sample<[f64; NUM_CMGS]>,
}

impl Default for Measurements {
    fn default() -> Self {
        Self {
            tick: 0,
            t_s: 0.0,
            star_tracker: Sample { value: UnitQuaternion::identity(), fresh: false, sampled_at_s: 0.0 },
            bus_gyro_rad_s: Sample::default(),
            up_gyro_rad_s: Sample::default(),
            n_struts: 0,
            strut_length_m: Sample::default(),
            strut_force_n: Sample::default(),
            gimbal_angle_rad: Sample::default(),
            gimbal_rate_rad_s: Sample::default(),
        }
    }
}

/// Sampling dividers: a sensor samples at base ticks that are multiples of its divider.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dividers {
    /// Star tracker.
    pub star_tracker: u64,
    /// Both gyros.
    pub gyro: u64,
    /// Strut length encoders and load cells.
    pub strut: u64,
    /// Gimbal encoders (always 1).
    pub gimbal: u64,
}

/// 1-sigma noise of each sensor (whether or not the noise is switched on).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseSigmas {
    /// Star tracker, each axis, rad.
    pub star_tracker_rad: f64,
    /// Gyros, each axis, rad/s.
    pub gyro_rad_s: f64,
    /// Length encoders, m.
    pub strut_length_m: f64,
    /// Load cells, N.
    pub strut_force_n: f64,
}

/// The sensor suite: rates, noise generators and the last readings.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    base_rate_hz: f64,
    dividers: Dividers,
    sigmas: NoiseSigmas,
    noise: bool,
    seed: u64,
    rng_star_tracker: Rng,
    rng_bus_gyro: Rng,
    rng_up_gyro: Rng,
    rng_length: [Rng; MAX_STRUTS],
    rng_force: [Rng; MAX_STRUTS],
    meas: Measurements,
}

fn check_rate(key: &'static str, rate_hz: f64) -> Result<f64, SensorError> {
    if rate_hz.is_finite() && rate_hz > 0.0 { Ok(rate_hz) } else { Err(SensorError::BadRate { key, rate_hz }) }
}

fn check_noise(key: &'static str, value: f64) -> Result<f64, SensorError> {
    if value.is_finite() && value >= 0.0 { Ok(value) } else { Err(SensorError::BadNoise { key, value }) }
}

/// `base_hz / rate_hz` as a whole number >= 1, or why not.
fn divider(key: &'static str, rate_hz: f64, base_hz: f64) -> Result<u64, SensorError> {
    let ratio = base_hz / rate_hz;
    let n = libm::round(ratio);
    // n < 2^53 keeps the conversion exact.
    if !(1.0..9.0e15).contains(&n) || (ratio - n).abs() > 1e-9 * ratio {
        return Err(SensorError::NotADivisor { key, rate_hz, base_hz });
    }
    Ok(n as u64)
}

/// `x` plus `sigma` times a standard normal draw of `rng`, if `noise`.
fn noisy(x: f64, sigma: f64, noise: bool, rng: &mut Rng) -> f64 {
    if noise { x + sigma * rng.gaussian() } else { x }
}

fn noisy3(x: &Vector3<f64>, sigma: f64, noise: bool, rng: &mut Rng) -> Vector3<f64> {
    if noise {
        let (a, b, c) = (rng.gaussian(), rng.gaussian(), rng.gaussian());
        x + Vector3::new(a, b, c) * sigma
    } else {
        *x
    }
}

impl SensorSuite {
    /// The suite for `cfg`, its noise seeded by `seed`, switched on or off.
    pub fn new(cfg: &SensorConfig, seed: u64, noise: bool) -> Result<Self, SensorError> {
        let st = check_rate("star_tracker_rate_hz", cfg.star_tracker_rate_hz)?;
        let gy = check_rate("gyro_rate_hz", cfg.gyro_rate_hz)?;
        let sr = check_rate("strut_sensor_rate_hz", cfg.strut_sensor_rate_hz)?;
        let st_noise = check_noise("star_tracker_noise_arcsec", cfg.star_tracker_noise_arcsec)?;
        let gy_noise = check_noise("gyro_noise_density", cfg.gyro_noise_density)?;
        let len_noise = check_noise("strut_length_noise", cfg.strut_length_noise_m)?;
        let f_noise = check_noise("strut_force_noise", cfg.strut_force_noise_n)?;
        let base = st.max(gy).max(sr);
        let dividers = Dividers {
            star_tracker: divider("star_tracker_rate_hz", st, base)?,
            gyro: divider("gyro_rate_hz", gy, base)?,
            strut: divider("strut_sensor_rate_hz", sr, base)?,
            gimbal: 1,
        };
        let sigmas = NoiseSigmas {
            star_tracker_rad: st_noise * RAD_PER_ARCSEC,
            gyro_rad_s: gy_noise * libm::sqrt(gy),
            strut_length_m: len_noise,
            strut_force_n: f_noise,
        };
        Ok(Self {
            base_rate_hz: base,
            dividers,
            sigmas,
            noise,
            seed,
            rng_star_tracker: Rng::for_stream(seed, stream::STAR_TRACKER),
            rng_bus_gyro: Rng::for_stream(seed, stream::BUS_GYRO),
            rng_up_gyro: Rng::for_stream(seed, stream::UP_GYRO),
            rng_length: core::array::from_fn(|i| Rng::for_stream(seed, stream::STRUT_LENGTH + i as u64)),
            rng_force: core::array::from_fn(|i| Rng::for_stream(seed, stream::STRUT_FORCE + i as u64)),
            meas: Measurements::default(),
        })
    }

    /// The base tick rate (the fastest sensor rate), Hz.
    pub fn base_rate_hz(&self) -> f64 {
        self.base_rate_hz
    }

    /// The sampling dividers.
    pub fn dividers(&self) -> Dividers {
        self.dividers
    }

    /// The 1-sigma noise of each sensor.
    pub fn sigmas(&self) -> NoiseSigmas {
        self.sigmas
    }

    /// Whether the noise is on.
    pub fn noise_enabled(&self) -> bool {
        self.noise
    }

    /// The seed of the noise.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The last readings.
    pub fn measurements(&self) -> &Measurements {
        &self.meas
    }

    /// Samples the sensors due at base tick `tick` (time `t_s`) from the plant `state`,
    /// its strut outputs `eval` (evaluated at `state`) and the gimbal state `cmg`; the
    /// others hold their last value.
    pub fn sample(&mut self, tick: u64, t_s: f64, state: &PlantState, eval: &Evaluation, cmg: &CmgState) -> &Measurements {
        let due = |n: u64| tick.checked_rem(n) == Some(0);
        let noise = self.noise;
        let sig = self.sigmas;
        let m = &mut self.meas;
        m.tick = tick;
        m.t_s = t_s;

        m.star_tracker.fresh = due(self.dividers.star_tracker);
        if m.star_tracker.fresh {
            let q = state.bus.unit_attitude();
            let theta = noisy3(&Vector3::zeros(), sig.star_tracker_rad, noise, &mut self.rng_star_tracker);
            m.star_tracker.value = if noise { q * UnitQuaternion::from_scaled_axis(theta) } else { q };
            m.star_tracker.sampled_at_s = t_s;
        }

        let gyro = due(self.dividers.gyro);
        m.bus_gyro_rad_s.fresh = gyro;
        m.up_gyro_rad_s.fresh = gyro;
        if gyro {
            m.bus_gyro_rad_s.value = noisy3(&state.bus.omega_rad_s, sig.gyro_rad_s, noise, &mut self.rng_bus_gyro);
            m.bus_gyro_rad_s.sampled_at_s = t_s;
            m.up_gyro_rad_s.value = noisy3(&state.up.omega_rad_s, sig.gyro_rad_s, noise, &mut self.rng_up_gyro);
            m.up_gyro_rad_s.sampled_at_s = t_s;
        }

        let strut = due(self.dividers.strut);
        m.strut_length_m.fresh = strut;
        m.strut_force_n.fresh = strut;
        if strut {
            let n = eval.n_struts.min(MAX_STRUTS);
            m.n_struts = n;
            let outs = eval.struts.iter().zip(self.rng_length.iter_mut()).zip(self.rng_force.iter_mut());
            let reads = m.strut_length_m.value.iter_mut().zip(m.strut_force_n.value.iter_mut());
            for (i, (((out, rl), rf), (len, force))) in outs.zip(reads).enumerate() {
                if i >= n {
                    *len = 0.0;
                    *force = 0.0;
                    continue;
                }
                let true_force = if out.status.is_fractured() { 0.0 } else { out.force_n };
                *len = noisy(out.length_m, sig.strut_length_m, noise, rl);
                *force = noisy(true_force, sig.strut_force_n, noise, rf);
            }
            m.strut_length_m.sampled_at_s = t_s;
            m.strut_force_n.sampled_at_s = t_s;
        }

        let gimbal = due(self.dividers.gimbal);
        m.gimbal_angle_rad.fresh = gimbal;
        m.gimbal_rate_rad_s.fresh = gimbal;
        if gimbal {
            m.gimbal_angle_rad = Sample { value: cmg.gimbal_angle_rad, fresh: true, sampled_at_s: t_s };
            m.gimbal_rate_rad_s = Sample { value: cmg.gimbal_rate_rad_s, fresh: true, sampled_at_s: t_s };
        }
        &self.meas
    }
}
