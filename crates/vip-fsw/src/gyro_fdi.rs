//! The monitor of the attitude sensors (bus gyro, up-platform gyro, star tracker) by
//! their redundancy, and the frame repair that keeps an isolated sensor out of the law.
//!
//! **Flatline.** A healthy gyro's sample carries its white noise (`N sqrt(f_g)`, 3.2e-5
//! rad/s for the reference, three angle quanta), so the same three components twice in
//! a row are unlikely and `n_f` times in a row are a sure sign: all zero is `Dead`, any
//! other value `Frozen`. The same for the star tracker's quaternion (all four
//! components equal, `n_s` fresh samples in a row; the all-zero quaternion is `Dead`).
//! The host chooses `n_f` from the probability of a chance repeat (0: test off).
//!
//! **Gyro comparison.** The up platform hangs on stiff struts, so the up gyro (up frame,
//! parallel to the bus frame at the reference pose) reads the bus rate plus the relative
//! rate of the platform. Both gyros integrate, so the mean of `w_bus - w_up` over a
//! window of `W` base ticks (`T_w = W dt`) is the change of the relative rotation over the
//! window divided by `T_w`, plus the gyros' errors:
//!
//! ```text
//!   d     = mean(w_bus - w_up)                                  rad/s, bus frame
//!   |d_i| > e_0 + e_s mean|w_bus| + c_tilt |tau(t1) - tau(t0)| / T_w    (any axis i)
//! ```
//!
//! `e_0` holds the white noise of the window mean (`sqrt(2) N / sqrt(T_w)`), the
//! difference of the gyros' biases and the platform's vibration (250 Hz dither, 100 Hz
//! rotors: their relative rotation is bounded, so its mean rate over the window is at
//! most twice its amplitude over `T_w`); `e_s` the scale factors and misalignments; the
//! last term the quasi-static tilt of the platform under the change of the CMG torque
//! `tau` (N m, the law's command) with the platform's rotational compliance `c_tilt`
//! (rad/(N m)). `confirm` windows in a row over it start the arbitration. The window
//! is a multiple of 20 ms, so the 100 Hz and 250 Hz lines average out exactly.
//!
//! **Arbitration by the star tracker.** From the next fresh star sample `q_0` on, the bus
//! gyro's rate is integrated (`dq`) and each star sample gives the residual rotation
//! `r_k = log(dq^-1 (x) q_0^-1 (x) q_k)` (bus frame, rad) at time `t_k`. A bus-gyro error
//! `b` makes `r` turn at `-b`; an up-gyro error leaves it still. With the least-squares
//! slope `s` of `r(t)`, the disagreement `d` over the same span and the star tracker's
//! per-sample covariance `S` (cross- and about-boresight sigmas of the estimator's
//! gate):
//!
//! ```text
//!   x   = -(s^T S^-1 d) / (d^T S^-1 d)          1: the bus gyro is off, 0: the up gyro
//!   s_x = sqrt(n / D / (d^T S^-1 d)),  D = n sum t^2 - (sum t)^2
//! ```
//!
//! and the bus gyro is isolated once `x > 1/2 + k s_x`, the up gyro once
//! `x < 1/2 - k s_x` (`k` the arbitration sigmas; a wrong choice needs a `k`-sigma
//! error), provided the disagreement over the span still exceeds `e_0` on an axis (a
//! passing one, the platform's tilt in a manoeuvre, would leave `x` near 0). A large fault is decided within a second, a small one over longer spans; no
//! decision within the longest span drops the arbitration (counted) and the comparison
//! starts again. The finding: `Noisy` if the disagreement changed sign between its
//! first window and the arbitration, `Drift` if it grew by half, `Bias` otherwise.
//!
//! **Reaction (frame repair).** An isolated bus gyro is replaced by the up gyro less the
//! platform's rate relative to the bus, `w_rel = sum_i g_i dl_i / dt` from the strut
//! length increments (`g_i` the rotational rows of the strut Jacobian's pseudo-inverse
//! at the reference pose). Without it the law's rate feedback acts on the platform's
//! rocking mode (2.4 kg m^2 on the struts, a few Hz) and excites it: measured, the loop
//! went unstable. The frames are parallel at the reference pose; the platform's tilt,
//! micro-radians, rotates the rate by that much: 1e-6 of it, below the gyros' scale-
//! factor error. The length noise enters the rate as `|g| sigma_l sqrt 2 / dt` a sample
//! but the attitude only as `|g| sigma_l` (the increments telescope). An
//! isolated up gyro by the bus gyro, an isolated star tracker is marked not fresh (the
//! estimator propagates on the gyro alone). Each isolation is latched and logged once
//! (`SensorIsolated`). What the estimator handles itself is left to it: dropouts
//! (staleness), star outliers and steps (innovation gate), noise (the filter).

use nalgebra::{Matrix3, RealField, UnitQuaternion, Vector3};

use crate::consts::MAX_STRUTS;
use crate::estimator::{rotation_exp, star_quaternion};
use crate::events::{Event, EventCode, EventLog, Severity};
use crate::frame::SensorFrame;
use crate::params::FswParams;
use crate::sensor_ref::{SensorFinding, SensorRef};

/// The monitor's parameters (derived on the host from the sensor error models).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroFdiParams<T> {
    /// Run the monitor at all.
    pub enabled: bool,
    /// Fresh gyro samples in a row, every axis exactly equal to the one before, that
    /// make a flatline (0: test off).
    pub flatline_samples: u32,
    /// Fresh star samples in a row, exactly equal to the one before (0: test off).
    pub star_repeat_samples: u32,
    /// Comparison window, base ticks (a multiple of 20 ms).
    pub window_ticks: u32,
    /// Windows in a row over the threshold that start the arbitration (at least 1).
    pub confirm_windows: u32,
    /// Constant part of the threshold on each axis of the window mean, rad/s.
    pub disagree_rad_s: T,
    /// Part proportional to the mean rate (scale factors, misalignments).
    pub rate_fraction: T,
    /// Rotational compliance of the platform, rad/(N m).
    pub tilt_rad_per_nm: T,
    /// Arbitration: distance of the decision from 1/2 in its own sigmas.
    pub arbitration_sigmas: T,
    /// Arbitration: fewest star samples before a decision (at least 3).
    pub arbitration_min_samples: u32,
    /// Arbitration: most star samples before it is dropped.
    pub arbitration_max_samples: u32,
    /// Rotation of the up platform relative to the bus per unit length change of each
    /// strut (the rotational rows of the strut Jacobian's pseudo-inverse at the
    /// reference pose), rad/m, bus frame: the relative rate taken out of the up gyro's
    /// sample when it stands in for the bus gyro.
    pub rotation_per_length: [Vector3<T>; MAX_STRUTS],
}

impl<T: RealField + Copy> Default for GyroFdiParams<T> {
    /// Off.
    fn default() -> Self {
        Self {
            enabled: false,
            flatline_samples: 0,
            star_repeat_samples: 0,
            window_ticks: 1000,
            confirm_windows: 2,
            disagree_rad_s: T::one(),
            rate_fraction: T::zero(),
            tilt_rad_per_nm: T::zero(),
            arbitration_sigmas: nalgebra::convert(5.0),
            arbitration_min_samples: 10,
            arbitration_max_samples: 600,
            rotation_per_length: [Vector3::zeros(); MAX_STRUTS],
        }
    }
}

/// Why the monitor's parameters were refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GyroFdiParamError {
    /// A threshold is negative or not finite (named).
    BadThreshold(&'static str),
    /// A count is out of its range (named).
    BadCount(&'static str),
    /// A signed parameter is not finite (named).
    BadFinite(&'static str),
}

impl core::fmt::Display for GyroFdiParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::BadThreshold(n) => write!(f, "{n}: must be finite and not negative"),
            Self::BadCount(n) => write!(f, "{n}: out of range"),
            Self::BadFinite(n) => write!(f, "{n}: must be finite"),
        }
    }
}

impl core::error::Error for GyroFdiParamError {}

impl<T: RealField + Copy> GyroFdiParams<T> {
    /// Checks the thresholds and counts.
    pub fn validate(&self) -> Result<(), GyroFdiParamError> {
        for (name, x) in [
            ("disagree_rad_s", self.disagree_rad_s),
            ("rate_fraction", self.rate_fraction),
            ("tilt_rad_per_nm", self.tilt_rad_per_nm),
            ("arbitration_sigmas", self.arbitration_sigmas),
        ] {
            if !x.is_finite() || x < T::zero() {
                return Err(GyroFdiParamError::BadThreshold(name));
            }
        }
        // Signed (a direction per strut): only finiteness is required.
        if !self.rotation_per_length.iter().all(|g| g.iter().all(|x| x.is_finite())) {
            return Err(GyroFdiParamError::BadFinite("rotation_per_length"));
        }
        if self.window_ticks == 0 {
            return Err(GyroFdiParamError::BadCount("window_ticks"));
        }
        if self.confirm_windows == 0 {
            return Err(GyroFdiParamError::BadCount("confirm_windows"));
        }
        if self.arbitration_min_samples < 3 || self.arbitration_max_samples < self.arbitration_min_samples {
            return Err(GyroFdiParamError::BadCount("arbitration_min_samples"));
        }
        Ok(())
    }
}

/// What the monitor reports (counters saturate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroFdiTelemetry<T> {
    /// Isolations of the bus gyro, the up gyro and the star tracker, in that order.
    pub isolated: [Option<SensorFinding>; 3],
    /// Comparison windows closed.
    pub windows: u64,
    /// Windows over the threshold.
    pub windows_over: u64,
    /// Largest ratio of a window's disagreement to its threshold (any axis).
    pub max_ratio: T,
    /// Arbitrations started, and dropped without a decision.
    pub arbitrations: u64,
    /// Arbitrations dropped without a decision.
    pub arbitrations_dropped: u64,
}

impl<T: RealField + Copy> Default for GyroFdiTelemetry<T> {
    fn default() -> Self {
        Self { isolated: [None; 3], windows: 0, windows_over: 0, max_ratio: T::zero(), arbitrations: 0, arbitrations_dropped: 0 }
    }
}

/// Exact repeats of a sample.
#[derive(Debug, Clone, Copy)]
struct Repeats<const N: usize, T> {
    last: Option<[T; N]>,
    run: u32,
}

impl<const N: usize, T: RealField + Copy> Repeats<N, T> {
    fn new() -> Self {
        Self { last: None, run: 0 }
    }

    /// Takes a sample; the finding once `limit` repeats in a row are seen (0: never).
    fn push(&mut self, x: &[T; N], limit: u32) -> Option<SensorFinding> {
        self.run = if self.last.as_ref() == Some(x) { self.run.saturating_add(1) } else { 0 };
        self.last = Some(*x);
        if limit == 0 || self.run < limit {
            return None;
        }
        Some(if x.iter().all(|v| *v == T::zero()) { SensorFinding::Dead } else { SensorFinding::Frozen })
    }
}

/// The comparison window's sums.
#[derive(Debug, Clone, Copy)]
struct Window<T> {
    start_tick: Option<u64>,
    diff: Vector3<T>,
    rate_abs: T,
    count: u32,
    torque0: Vector3<T>,
}

impl<T: RealField + Copy> Window<T> {
    fn new() -> Self {
        Self { start_tick: None, diff: Vector3::zeros(), rate_abs: T::zero(), count: 0, torque0: Vector3::zeros() }
    }
}

/// The star-tracker arbitration's state.
#[derive(Debug, Clone, Copy)]
struct Arbitration<T> {
    /// The first star sample (`q_inertial_from_bus`), once there is one.
    anchor: Option<UnitQuaternion<T>>,
    /// The bus gyro's rotation since the anchor, bus frame.
    dq: UnitQuaternion<T>,
    /// Time since the anchor, s.
    t: T,
    /// Least-squares sums of `r(t)`: n, sum t, sum t^2, sum r, sum t r.
    n: u32,
    st: T,
    stt: T,
    sr: Vector3<T>,
    str_: Vector3<T>,
    /// Sum of `w_bus - w_up` since the anchor and its count.
    diff: Vector3<T>,
    diff_n: u32,
    /// The disagreement of the first window over the threshold.
    first: Vector3<T>,
}

/// The monitor. See the [module docs](self).
#[derive(Debug, Clone, Copy)]
pub struct GyroFdi<T> {
    p: GyroFdiParams<T>,
    dt: T,
    /// Inverse of the star tracker's per-sample covariance, 1/rad^2, bus frame.
    star_info: Matrix3<T>,
    bus: Repeats<3, T>,
    up: Repeats<3, T>,
    star: Repeats<4, T>,
    window: Window<T>,
    over: u32,
    first_over: Vector3<T>,
    arbitration: Option<Arbitration<T>>,
    /// Last held gyro readings (used between fresh samples).
    last_bus: Vector3<T>,
    last_torque: Vector3<T>,
    /// The last strut lengths and their tick, and the relative rate of the platform
    /// they give (bus frame, rad/s; zero until two samples).
    lengths: Option<(u64, [T; MAX_STRUTS])>,
    relative_rate: Vector3<T>,
    /// The gyro comparison is off: the platform is a mechanism (a fractured strut), so
    /// the up gyro no longer reads the bus rate plus a bounded relative rate.
    comparison_off: bool,
    /// Bus gyro, up gyro, star tracker: isolation inhibited by command.
    inhibited: [bool; 3],
    telemetry: GyroFdiTelemetry<T>,
}

fn finite3<T: RealField + Copy>(w: &[T; 3]) -> bool {
    w.iter().all(|x| x.is_finite())
}

impl<T: RealField + Copy> GyroFdi<T> {
    /// A monitor for validated `params` (checked again: refused ones turn it off), with
    /// the star tracker's sigmas and the base rate of `base`.
    pub fn new(params: &GyroFdiParams<T>, base: &FswParams<T>) -> Self {
        let mut p = *params;
        if p.validate().is_err() {
            p.enabled = false;
        }
        let e = &base.estimator_limits;
        let b = e.star_boresight_bus;
        let bb = b * b.transpose();
        let inv = |s: T| if s > T::zero() && s.is_finite() { T::one() / (s * s) } else { T::zero() };
        let star_info = (Matrix3::identity() - bb) * inv(e.star_sigma_cross_rad) + bb * inv(e.star_sigma_about_rad);
        let dt = if base.base_rate_hz > T::zero() { T::one() / base.base_rate_hz } else { T::zero() };
        Self {
            p,
            dt,
            star_info,
            bus: Repeats::new(),
            up: Repeats::new(),
            star: Repeats::new(),
            window: Window::new(),
            over: 0,
            first_over: Vector3::zeros(),
            arbitration: None,
            last_bus: Vector3::zeros(),
            last_torque: Vector3::zeros(),
            lengths: None,
            relative_rate: Vector3::zeros(),
            comparison_off: false,
            inhibited: [false; 3],
            telemetry: GyroFdiTelemetry::default(),
        }
    }

    /// The slot of an attitude sensor (bus gyro, up gyro, star tracker).
    fn slot(sensor: SensorRef) -> Option<usize> {
        match sensor {
            SensorRef::BusGyro => Some(0),
            SensorRef::UpGyro => Some(1),
            SensorRef::StarTracker => Some(2),
            _ => None,
        }
    }

    /// Clears `sensor`'s isolation by command (the frame repair stops; its flatline
    /// count and any comparison in progress start again). False for a sensor this
    /// monitor does not judge.
    pub fn reset_sensor(&mut self, sensor: SensorRef) -> bool {
        let Some(k) = Self::slot(sensor) else { return false };
        if let Some(s) = self.telemetry.isolated.get_mut(k) {
            *s = None;
        }
        match k {
            0 => self.bus = Repeats::new(),
            1 => self.up = Repeats::new(),
            _ => self.star = Repeats::new(),
        }
        self.window = Window::new();
        self.arbitration = None;
        self.over = 0;
        true
    }

    /// Inhibits (`true`) or allows again `sensor`'s isolation by command. False for a
    /// sensor this monitor does not judge.
    pub fn inhibit_sensor(&mut self, sensor: SensorRef, inhibit: bool) -> bool {
        let Some(x) = Self::slot(sensor).and_then(|k| self.inhibited.get_mut(k)) else { return false };
        *x = inhibit;
        true
    }

    /// Turns the gyro comparison on again (the failure that stopped it was reset).
    pub fn resume_comparison(&mut self) {
        self.comparison_off = false;
    }

    /// What is isolated and counted.
    pub fn telemetry(&self) -> &GyroFdiTelemetry<T> {
        &self.telemetry
    }

    /// The finding on `sensor`, if it is isolated.
    pub fn isolated(&self, sensor: SensorRef) -> Option<SensorFinding> {
        let i = match sensor {
            SensorRef::BusGyro => 0,
            SensorRef::UpGyro => 1,
            SensorRef::StarTracker => 2,
            _ => return None,
        };
        self.telemetry.isolated.get(i).copied().flatten()
    }

    /// The CMG torque the law commanded (up frame, N m), for the next tick's tilt term.
    pub fn note_torque(&mut self, torque_up_nm: &[T; 3]) {
        if finite3(torque_up_nm) {
            self.last_torque = Vector3::from(*torque_up_nm);
        }
    }

    fn isolate<const LOG: usize>(&mut self, tick: u64, sensor: SensorRef, finding: SensorFinding, size: T, log: &mut EventLog<T, LOG>) {
        let slot = Self::slot(sensor).unwrap_or(2);
        if self.inhibited.get(slot).copied().unwrap_or(false) {
            return;
        }
        if let Some(s) = self.telemetry.isolated.get_mut(slot).filter(|s| s.is_none()) {
            *s = Some(finding);
            let code: T = nalgebra::convert(f64::from(finding.code()));
            log.push(Event::new(tick, Severity::Warning, EventCode::SensorIsolated, sensor.code(), [code, size]));
        }
    }

    /// One base tick: the tests on `frame`, new isolations into `log`; returns the frame
    /// the law should see (module docs, **Reaction**).
    pub fn step<const LOG: usize>(&mut self, frame: &SensorFrame<T>, log: &mut EventLog<T, LOG>) -> SensorFrame<T> {
        if self.p.enabled {
            self.monitor(frame, log);
            self.relative(frame);
        }
        self.repair(frame)
    }

    /// The platform's rate relative to the bus from the strut length increments since
    /// the last strut sample: `w_rel = sum_i g_i (l_i - l_i,prev) / (n dt)`. A sample
    /// with a non-finite length restarts it (zero until the next pair).
    fn relative(&mut self, frame: &SensorFrame<T>) {
        if !frame.struts_fresh {
            return;
        }
        let n = usize::from(frame.n_struts).min(MAX_STRUTS);
        let l = frame.strut_length_m;
        if !l.iter().take(n).all(|x| x.is_finite()) {
            self.lengths = None;
            self.relative_rate = Vector3::zeros();
            return;
        }
        if let Some((t0, l0)) = self.lengths {
            let span = self.dt * nalgebra::convert::<f64, T>(frame.tick.saturating_sub(t0) as f64);
            let mut w = Vector3::zeros();
            for ((g, a), b) in self.p.rotation_per_length.iter().zip(l.iter()).zip(l0.iter()).take(n) {
                w += *g * (*a - *b);
            }
            self.relative_rate = if span > T::zero() { w / span } else { Vector3::zeros() };
        }
        self.lengths = Some((frame.tick, l));
    }

    fn monitor<const LOG: usize>(&mut self, frame: &SensorFrame<T>, log: &mut EventLog<T, LOG>) {
        let n_flat = self.p.flatline_samples;
        let tick = frame.tick;
        if frame.bus_gyro_fresh
            && let Some(k) = self.bus.push(&frame.omega_bus_rad_s, n_flat)
        {
            self.isolate(tick, SensorRef::BusGyro, k, T::zero(), log);
        }
        if frame.up_gyro_fresh
            && let Some(k) = self.up.push(&frame.omega_up_rad_s, n_flat)
        {
            self.isolate(tick, SensorRef::UpGyro, k, T::zero(), log);
        }
        if frame.star_fresh
            && let Some(k) = self.star.push(&frame.star_q_inertial_from_bus, self.p.star_repeat_samples)
        {
            self.isolate(tick, SensorRef::StarTracker, k, T::zero(), log);
        }
        if frame.bus_gyro_fresh && finite3(&frame.omega_bus_rad_s) {
            self.last_bus = Vector3::from(frame.omega_bus_rad_s);
        }
        let gyros_in = self.isolated(SensorRef::BusGyro).is_none() && self.isolated(SensorRef::UpGyro).is_none();
        if !gyros_in {
            self.arbitration = None;
            return;
        }
        let both = frame.bus_gyro_fresh && frame.up_gyro_fresh && finite3(&frame.omega_bus_rad_s) && finite3(&frame.omega_up_rad_s);
        let diff = if both { Some(Vector3::from(frame.omega_bus_rad_s) - Vector3::from(frame.omega_up_rad_s)) } else { None };
        self.compare(tick, diff);
        self.arbitrate(frame, diff, log);
    }

    /// Turns the gyro comparison and any arbitration in progress off for good: a
    /// fractured strut leaves the up platform a mechanism that turns freely about its
    /// lost axis relative to the bus, so the two gyros disagree by the platform's drift
    /// and the comparison's premise (stiff struts) is gone. The flatline tests stay.
    pub fn stop_comparison(&mut self) {
        self.comparison_off = true;
        self.window = Window::new();
        self.arbitration = None;
        self.over = 0;
    }

    /// The comparison window (module docs, **Gyro comparison**).
    fn compare(&mut self, tick: u64, diff: Option<Vector3<T>>) {
        if self.comparison_off {
            return;
        }
        let w = &mut self.window;
        let start = *w.start_tick.get_or_insert(tick);
        if start == tick {
            w.torque0 = self.last_torque;
        }
        if let Some(d) = diff {
            w.diff += d;
            w.rate_abs += self.last_bus.norm();
            w.count = w.count.saturating_add(1);
        }
        let span = tick.saturating_sub(start).saturating_add(1);
        if span < u64::from(self.p.window_ticks) {
            return;
        }
        let done = core::mem::replace(w, Window::new());
        self.telemetry.windows = self.telemetry.windows.saturating_add(1);
        // A window with half its samples missing (a dropout) is not judged.
        if done.count < self.p.window_ticks / 2 {
            self.over = 0;
            return;
        }
        let n: T = nalgebra::convert(f64::from(done.count));
        let mean = done.diff / n;
        let t_w = self.dt * nalgebra::convert::<f64, T>(f64::from(self.p.window_ticks));
        let tilt = if t_w > T::zero() { self.p.tilt_rad_per_nm * (self.last_torque - done.torque0).norm() / t_w } else { T::zero() };
        let thr = self.p.disagree_rad_s + self.p.rate_fraction * done.rate_abs / n + tilt;
        let worst = mean.iter().fold(T::zero(), |m, x| m.max(x.abs()));
        if thr > T::zero() {
            let ratio = worst / thr;
            if ratio > self.telemetry.max_ratio {
                self.telemetry.max_ratio = ratio;
            }
        }
        if worst > thr {
            self.telemetry.windows_over = self.telemetry.windows_over.saturating_add(1);
            if self.over == 0 {
                self.first_over = mean;
            }
            self.over = self.over.saturating_add(1);
        } else {
            self.over = 0;
        }
        if self.over >= self.p.confirm_windows && self.arbitration.is_none() {
            self.telemetry.arbitrations = self.telemetry.arbitrations.saturating_add(1);
            self.arbitration = Some(Arbitration {
                anchor: None,
                dq: UnitQuaternion::identity(),
                t: T::zero(),
                n: 0,
                st: T::zero(),
                stt: T::zero(),
                sr: Vector3::zeros(),
                str_: Vector3::zeros(),
                diff: Vector3::zeros(),
                diff_n: 0,
                first: self.first_over,
            });
        }
    }

    /// The star tracker's arbitration (module docs).
    fn arbitrate<const LOG: usize>(&mut self, frame: &SensorFrame<T>, diff: Option<Vector3<T>>, log: &mut EventLog<T, LOG>) {
        let star_ok = frame.star_fresh && self.isolated(SensorRef::StarTracker).is_none();
        let q_star = if star_ok { star_quaternion(&frame.star_q_inertial_from_bus) } else { None };
        let (dt, last_bus) = (self.dt, self.last_bus);
        let Some(a) = self.arbitration.as_mut() else { return };
        let Some(anchor) = a.anchor else {
            if let Some(q) = q_star {
                a.anchor = Some(q);
            }
            return;
        };
        let mut dq = a.dq * rotation_exp(&(last_bus * dt));
        dq.renormalize();
        if dq.coords.iter().all(|c| c.is_finite()) {
            a.dq = dq;
        }
        a.t += dt;
        if let Some(d) = diff {
            a.diff += d;
            a.diff_n = a.diff_n.saturating_add(1);
        }
        let Some(q) = q_star else { return };
        let r = (a.dq.inverse() * (anchor.inverse() * q)).scaled_axis();
        a.n = a.n.saturating_add(1);
        a.st += a.t;
        a.stt += a.t * a.t;
        a.sr += r;
        a.str_ += r * a.t;
        if a.n < self.p.arbitration_min_samples || a.diff_n == 0 {
            return;
        }
        let n: T = nalgebra::convert(f64::from(a.n));
        let den = n * a.stt - a.st * a.st;
        let d = a.diff / nalgebra::convert::<f64, T>(f64::from(a.diff_n));
        let info = d.dot(&(self.star_info * d));
        // The disagreement must hold over the span too: a passing one (the platform's
        // tilt in a manoeuvre) would otherwise be blamed on the up gyro, which then
        // disagrees with a star tracker that agrees with the bus gyro.
        let holds = d.iter().any(|x| x.abs() > self.p.disagree_rad_s);
        let mut decided = None;
        if den > T::zero() && info > T::zero() && holds {
            let slope = (a.str_ * n - a.sr * a.st) / den;
            let x = -slope.dot(&(self.star_info * d)) / info;
            let sx = (n / den / info).sqrt();
            let half: T = nalgebra::convert(0.5);
            let k = self.p.arbitration_sigmas;
            let sensor = if x > half + k * sx {
                Some(SensorRef::BusGyro)
            } else if x < half - k * sx {
                Some(SensorRef::UpGyro)
            } else {
                None
            };
            if let Some(s) = sensor {
                let grew: T = nalgebra::convert(1.5);
                let finding = if d.dot(&a.first) < T::zero() {
                    SensorFinding::Noisy
                } else if d.norm() > grew * a.first.norm() {
                    SensorFinding::Drift
                } else {
                    SensorFinding::Bias
                };
                decided = Some((s, finding, d.norm()));
            }
        }
        let timed_out = a.n >= self.p.arbitration_max_samples;
        if let Some((s, finding, size)) = decided {
            self.arbitration = None;
            self.isolate(frame.tick, s, finding, size, log);
        } else if timed_out {
            self.arbitration = None;
            self.over = 0;
            self.telemetry.arbitrations_dropped = self.telemetry.arbitrations_dropped.saturating_add(1);
        }
    }

    /// The frame with the isolated sensors replaced or marked not fresh.
    pub fn repair(&self, frame: &SensorFrame<T>) -> SensorFrame<T> {
        let mut f = *frame;
        let bus_out = self.isolated(SensorRef::BusGyro).is_some();
        let up_out = self.isolated(SensorRef::UpGyro).is_some();
        match (bus_out, up_out) {
            (true, false) => {
                // The platform rocks on its struts (a few Hz, milliradians when
                // excited): its rate relative to the bus comes out, or the law's rate
                // feedback would act on the light platform's mode instead of the bus.
                f.omega_bus_rad_s = (Vector3::from(frame.omega_up_rad_s) - self.relative_rate).into();
                f.bus_gyro_fresh = frame.up_gyro_fresh;
            }
            (false, true) => {
                f.omega_up_rad_s = frame.omega_bus_rad_s;
                f.up_gyro_fresh = frame.bus_gyro_fresh;
            }
            (true, true) => {
                f.bus_gyro_fresh = false;
                f.up_gyro_fresh = false;
            }
            (false, false) => {}
        }
        if self.isolated(SensorRef::StarTracker).is_some() {
            f.star_fresh = false;
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{ARCSEC, c, f, reference_params};

    /// Parameters like the host's for the reference sensors (`fsw_sim::fsw::gyro_fdi_params`).
    fn params<T: RealField + Copy>() -> GyroFdiParams<T> {
        GyroFdiParams {
            enabled: true,
            flatline_samples: 5,
            star_repeat_samples: 3,
            window_ticks: 1000,
            confirm_windows: 2,
            disagree_rad_s: c(1.1e-5),
            rate_fraction: c(7e-4),
            tilt_rad_per_nm: c(8e-4),
            arbitration_sigmas: c(5.0),
            arbitration_min_samples: 10,
            arbitration_max_samples: 600,
            rotation_per_length: [Vector3::zeros(); MAX_STRUTS],
        }
    }

    /// A seeded stream of roughly Gaussian numbers (sum of 12 uniforms less 6).
    struct Noise(u64);

    impl Noise {
        fn next(&mut self) -> f64 {
            let mut s = 0.0;
            for _ in 0..12 {
                self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                s += (self.0 >> 11) as f64 / (1u64 << 53) as f64;
            }
            s - 6.0
        }
    }

    /// What is done to the sensors from `onset` ticks on.
    #[derive(Clone, Copy, PartialEq)]
    enum Fault {
        None,
        BusDead,
        UpFrozen,
        BusBias(f64),
        UpBias(f64),
        StarFrozen,
        StarDead,
    }

    /// A still spacecraft: both gyros white noise (3.2e-5 rad/s a sample, the reference),
    /// the tracker 5 arcsec across and 30 about z at 10 Hz. Returns the monitor and the
    /// last repaired frame.
    fn run<T: RealField + Copy>(fault: Fault, ticks: u64, onset: u64) -> (GyroFdi<T>, SensorFrame<T>, EventLog<T, 16>) {
        let base = reference_params::<T>();
        let mut m = GyroFdi::new(&params::<T>(), &base);
        let mut log = EventLog::<T, 16>::new();
        let mut noise = Noise(7);
        let sigma_w = 1e-6 * 1000f64.sqrt();
        let mut held = ([0.0; 3], [0.0; 3], [1.0, 0.0, 0.0, 0.0]);
        let mut out = SensorFrame::default();
        for tick in 0..ticks {
            let on = tick >= onset;
            let mut bus = [0.0; 3].map(|_: f64| sigma_w * noise.next());
            let mut up = [0.0; 3].map(|_: f64| sigma_w * noise.next());
            let star_fresh = tick.is_multiple_of(100);
            let (ex, ey, ez) = (5.0 * ARCSEC * noise.next(), 5.0 * ARCSEC * noise.next(), 30.0 * ARCSEC * noise.next());
            let mut q = [1.0, ex / 2.0, ey / 2.0, ez / 2.0];
            let nq = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            q = q.map(|x| x / nq);
            match fault {
                Fault::BusDead if on => bus = [0.0; 3],
                Fault::UpFrozen if on => up = held.1,
                Fault::BusBias(b) if on => bus = bus.map(|x| x + b),
                Fault::UpBias(b) if on => up = up.map(|x| x + b),
                Fault::StarFrozen if on => q = held.2,
                Fault::StarDead if on => q = [0.0; 4],
                _ => {}
            }
            if !on {
                held = (bus, up, if star_fresh { q } else { held.2 });
            }
            let frame = SensorFrame {
                tick,
                time_s: c(tick as f64 * 1e-3),
                star_q_inertial_from_bus: q.map(c),
                star_fresh,
                omega_bus_rad_s: bus.map(c),
                bus_gyro_fresh: true,
                omega_up_rad_s: up.map(c),
                up_gyro_fresh: true,
                n_struts: 6,
                ..SensorFrame::default()
            };
            out = m.step(&frame, &mut log);
            m.note_torque(&[c(1e-3 * noise.next()), T::zero(), T::zero()]);
        }
        (m, out, log)
    }

    fn sensor_events<T: RealField + Copy>(log: &mut EventLog<T, 16>) -> std::vec::Vec<(u64, u8, u8)> {
        let mut buf = [Event::<T>::blank(); 16];
        let n = log.drain(&mut buf);
        buf.iter().take(n).filter(|e| e.code == EventCode::SensorIsolated).map(|e| (e.tick, e.strut, f(e.values[0]) as u8)).collect()
    }

    extern crate std;

    fn healthy_stays_quiet<T: RealField + Copy>() {
        // 60 s: 60 windows; with the 5-sigma threshold and two windows in a row, a
        // chance alarm has odds of some 1e-10 over the run.
        let (m, out, mut log) = run::<T>(Fault::None, 60_000, u64::MAX);
        let t = m.telemetry();
        assert_eq!(t.isolated, [None; 3]);
        assert_eq!(t.windows, 60);
        assert_eq!(t.windows_over, 0, "{t:?}");
        assert!(f(t.max_ratio) < 1.0 && f(t.max_ratio) > 0.05, "ratio {}", f(t.max_ratio));
        assert!(sensor_events(&mut log).is_empty());
        assert!(out.bus_gyro_fresh && out.up_gyro_fresh);
    }

    #[test]
    fn healthy_stays_quiet_f64() {
        healthy_stays_quiet::<f64>();
    }

    #[test]
    fn healthy_stays_quiet_f32() {
        healthy_stays_quiet::<f32>();
    }

    /// A dead bus gyro: zero from tick 1000; the first zero differs from the last noisy
    /// sample, then five exact repeats: isolated at tick 1005, once, and the frame the
    /// law gets carries the up gyro's rate.
    fn dead_bus_gyro<T: RealField + Copy>() {
        let (m, out, mut log) = run::<T>(Fault::BusDead, 3000, 1000);
        assert_eq!(m.isolated(SensorRef::BusGyro), Some(SensorFinding::Dead));
        assert_eq!(sensor_events(&mut log), [(1005, SensorRef::BusGyro.code(), SensorFinding::Dead.code())]);
        assert_eq!(out.omega_bus_rad_s, out.omega_up_rad_s);
        assert!(out.omega_bus_rad_s.iter().any(|x| *x != T::zero()));
    }

    #[test]
    fn dead_bus_gyro_f64() {
        dead_bus_gyro::<f64>();
    }

    #[test]
    fn dead_bus_gyro_f32() {
        dead_bus_gyro::<f32>();
    }

    fn frozen_up_gyro<T: RealField + Copy>() {
        let (m, out, mut log) = run::<T>(Fault::UpFrozen, 3000, 1000);
        assert_eq!(m.isolated(SensorRef::UpGyro), Some(SensorFinding::Frozen));
        // The frozen value is the last one before the onset: repeats from tick 1000.
        assert_eq!(sensor_events(&mut log), [(1004, SensorRef::UpGyro.code(), SensorFinding::Frozen.code())]);
        assert_eq!(out.omega_up_rad_s, out.omega_bus_rad_s, "the up rate replaced by the bus gyro's");
    }

    #[test]
    fn frozen_up_gyro_f64() {
        frozen_up_gyro::<f64>();
    }

    #[test]
    fn frozen_up_gyro_f32() {
        frozen_up_gyro::<f32>();
    }

    /// A bias of 3e-5 rad/s on every axis of one gyro (2.7 times the threshold): two
    /// windows over it, then the star tracker says which gyro turns away from it.
    fn biased_gyro_is_the_one_isolated<T: RealField + Copy>() {
        for (fault, sensor) in [(Fault::BusBias(3e-5), SensorRef::BusGyro), (Fault::UpBias(-3e-5), SensorRef::UpGyro)] {
            let (m, out, _) = run::<T>(fault, 40_000, 5_000);
            let other = if sensor == SensorRef::BusGyro { SensorRef::UpGyro } else { SensorRef::BusGyro };
            assert_eq!(m.isolated(sensor), Some(SensorFinding::Bias), "{sensor:?}: {:?}", m.telemetry());
            assert_eq!(m.isolated(other), None);
            assert_eq!(m.isolated(SensorRef::StarTracker), None);
            assert_eq!(out.omega_bus_rad_s, out.omega_up_rad_s);
        }
    }

    #[test]
    fn biased_gyro_is_the_one_isolated_f64() {
        biased_gyro_is_the_one_isolated::<f64>();
    }

    #[test]
    fn biased_gyro_is_the_one_isolated_f32() {
        biased_gyro_is_the_one_isolated::<f32>();
    }

    /// A frozen star tracker (the sample of tick 900 repeated from tick 1000, fresh):
    /// the samples of 1000, 1100 and 1200 are three repeats, isolated at 1200, and from
    /// then on not fresh to the estimator. The all-zero quaternion is `Dead`: its first
    /// sample (1000) differs from the last good one, its third repeat is at 1300.
    fn star_tracker_flatline<T: RealField + Copy>() {
        for (fault, finding) in [(Fault::StarFrozen, SensorFinding::Frozen), (Fault::StarDead, SensorFinding::Dead)] {
            let (m, out, mut log) = run::<T>(fault, 3000, 950);
            assert_eq!(m.isolated(SensorRef::StarTracker), Some(finding));
            let tick = if finding == SensorFinding::Frozen { 1200 } else { 1300 };
            assert_eq!(sensor_events(&mut log), [(tick, SensorRef::StarTracker.code(), finding.code())]);
            assert!(!out.star_fresh || out.tick % 100 != 0);
        }
    }

    #[test]
    fn star_tracker_flatline_f64() {
        star_tracker_flatline::<f64>();
    }

    #[test]
    fn star_tracker_flatline_f32() {
        star_tracker_flatline::<f32>();
    }

    #[test]
    fn refused_params_turn_it_off() {
        let mut p = params::<f64>();
        p.window_ticks = 0;
        assert_eq!(p.validate(), Err(GyroFdiParamError::BadCount("window_ticks")));
        let mut p = params::<f64>();
        p.disagree_rad_s = f64::NAN;
        assert_eq!(p.validate(), Err(GyroFdiParamError::BadThreshold("disagree_rad_s")));
        let mut q = params::<f64>();
        q.rotation_per_length[2] = Vector3::new(-3.0, 0.5, -1.0);
        assert!(q.validate().is_ok(), "signed per-strut directions are valid");
        q.rotation_per_length[2].y = f64::INFINITY;
        assert_eq!(q.validate(), Err(GyroFdiParamError::BadFinite("rotation_per_length")));
        let (m, _, _) = {
            let base = reference_params::<f64>();
            let mut m = GyroFdi::new(&p, &base);
            let mut log = EventLog::<f64, 16>::new();
            for tick in 0..100 {
                let fr = SensorFrame { tick, bus_gyro_fresh: true, ..SensorFrame::default() };
                m.step(&fr, &mut log);
            }
            (m, (), ())
        };
        assert_eq!(m.telemetry().isolated, [None; 3], "off: zeros are not judged");
        assert!(params::<f32>().validate().is_ok());
    }
}
