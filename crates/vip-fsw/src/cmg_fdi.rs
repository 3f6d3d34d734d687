//! The CMG monitor: gimbal servo faults from the gimbal sensors, rotor loss from the
//! angular-momentum balance. Every base tick; latched findings; [`EventCode::CmgFault`].
//!
//! **Gimbal servo** (per CMG `j`, windows of `N` base ticks of `dt` s). The servo is
//! `delta'' = (sat(cmd) - delta') / tau` with the command held over each tick, so the
//! monitor's model of it is exact (zero-order hold):
//!
//! ```text
//!   a = exp(-dt / tau)
//!   r_{k+1}   = c_k + (r_k - c_k) a                           predicted rate, rad/s
//!   dP_k      = c_k dt + (r_k - c_k) tau (1 - a)               predicted angle increment, rad
//!   e_a = (delta_enc(end) - delta_enc(start)) - sum dP        encoder residual, rad
//!   e_r = (sum r_meas - sum r) dt                              rate-sensor residual, rad
//! ```
//!
//! `c_k` is the saturated rate the software commanded for the tick (the one it sent,
//! bias compensation included). A window is *flagged* when both residuals exceed their
//! thresholds with the same sign: the encoder and the rate sensor agree that the gimbal
//! did not move as commanded, which a fault of either sensor alone does not produce
//! (a rate-sensor bias moves `e_r` only, a frozen encoder `e_a` only): the monitor is
//! isolated from the gimbal sensors' own faults. Thresholds (host-derived from the
//! sensor error models): `|e_a| > angle_threshold_rad` (the encoder's bias cancels in
//! the difference; its noise and step remain) and `|e_r| > rate_threshold_rad +
//! rate_scale_threshold * sum |dP|` (the rate sensor's noise, bias and scale factor).
//! A flagged window is **stuck** if the encoder saw no motion (`|delta_enc(end) -
//! delta_enc(start)| <= angle_threshold_rad`) while `|sum dP| > 2 angle_threshold_rad`
//! was commanded, else a **rate bias** of size `e_a / (N dt)` (rad/s). `persistence`
//! consecutive windows flagged with the same kind latch the finding.
//!
//! **Rotor** (every `momentum_divisor` base ticks). The rotor speed is not measured.
//! The whole spacecraft's angular momentum, estimated in the inertial frame from the
//! bus rate and attitude estimate and the gimbal angles,
//!
//! ```text
//!   H = R(q) (J w_bus + h0 sum_j s_j(delta_j))        N m s, inertial (up frame ~ bus frame)
//! ```
//!
//! is constant without external torque. A rotor that spins down to `h_j < h0` hands its
//! momentum to the bodies, so the estimate (which assumes `h0`) departs from the truth
//! by `(h0 - h_j) R(q) s_j`: along that CMG's spin axis. With `d = H - H_ref`
//! (`H_ref` the estimate low-passed with `momentum_reference_time_constant_s`, which
//! lets slow external torques and inertia errors pass), `|d| > momentum_threshold_nms`
//! is attributed to the CMG `j` with `c_j = d . R s_j > 0` whose axis explains it
//! (`|d - c_j R s_j| < |d| / 2`, within 30 deg); `momentum_persistence` consecutive
//! checks naming the same CMG latch a rotor stop. After one rotor-stop finding the
//! rotor test stops (the spinning-down rotor keeps moving `d`; a second rotor loss is
//! not isolated), the gimbal tests go on.
//!
//! A CMG with a finding is not tested further. The findings become a [`CmgUsage`] for
//! the steering ([`crate::steering`]): a stuck gimbal is out of the Jacobian (its
//! momentum stays), a stopped rotor out of the Jacobian and the momentum, a rate bias
//! compensated (the estimate subtracted from the command).

use core::fmt;

use nalgebra::{Matrix3, RealField, UnitQuaternion, Vector3};

use crate::consts::NUM_CMGS;
use crate::events::{Event, EventCode, EventLog, Severity};
use crate::frame::SensorFrame;
use crate::sensor_ref::CmgFinding;
use crate::steering::{CmgSteering, CmgUsage};

/// The CMG monitor's parameters (host-derived; see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CmgFdiParams<T> {
    /// Base period `dt`, s.
    pub base_period_s: T,
    /// Gimbal servo time constant `tau`, s.
    pub gimbal_time_constant_s: T,
    /// Ticks per window `N`, >= 1.
    pub window_ticks: u16,
    /// Consecutive flagged windows that latch a gimbal finding, >= 1.
    pub persistence: u8,
    /// Encoder residual threshold over a window, rad.
    pub angle_threshold_rad: T,
    /// Rate-sensor residual threshold over a window, constant part, rad.
    pub rate_threshold_rad: T,
    /// Rate-sensor residual threshold, part proportional to `sum |dP|` (scale factor).
    pub rate_scale_threshold: T,
    /// Inertia of the whole spacecraft, bus frame, kg m^2 (the attitude law's).
    pub inertia_total_bus_kg_m2: Matrix3<T>,
    /// Base ticks between rotor checks, >= 1.
    pub momentum_divisor: u16,
    /// Momentum departure that a rotor check takes as a rotor loss, N m s.
    pub momentum_threshold_nms: T,
    /// Consecutive rotor checks naming the same CMG that latch a rotor stop, >= 1.
    pub momentum_persistence: u16,
    /// Time constant of the momentum reference `H_ref`, s.
    pub momentum_reference_time_constant_s: T,
}

/// Why the monitor's parameters were refused (`name` the field).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CmgFdiParamError {
    /// Not finite, or not greater than zero where it must be (counts: zero).
    NotPositive {
        /// The field.
        name: &'static str,
    },
}

impl fmt::Display for CmgFdiParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotPositive { name } => write!(f, "cmg_fdi.{name}: must be a finite number greater than zero"),
        }
    }
}

impl core::error::Error for CmgFdiParamError {}

impl<T: RealField + Copy> CmgFdiParams<T> {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), CmgFdiParamError> {
        let pos = |x: T, name: &'static str| {
            if x.is_finite() && x > T::zero() { Ok(()) } else { Err(CmgFdiParamError::NotPositive { name }) }
        };
        pos(self.base_period_s, "base_period_s")?;
        pos(self.gimbal_time_constant_s, "gimbal_time_constant_s")?;
        pos(self.angle_threshold_rad, "angle_threshold_rad")?;
        pos(self.rate_threshold_rad, "rate_threshold_rad")?;
        pos(self.momentum_threshold_nms, "momentum_threshold_nms")?;
        pos(self.momentum_reference_time_constant_s, "momentum_reference_time_constant_s")?;
        if !(self.rate_scale_threshold.is_finite() && self.rate_scale_threshold >= T::zero()) {
            return Err(CmgFdiParamError::NotPositive { name: "rate_scale_threshold" });
        }
        if !self.inertia_total_bus_kg_m2.iter().all(|x| x.is_finite()) {
            return Err(CmgFdiParamError::NotPositive { name: "inertia_total_bus_kg_m2" });
        }
        let counts = [
            (self.window_ticks == 0, "window_ticks"),
            (self.persistence == 0, "persistence"),
            (self.momentum_divisor == 0, "momentum_divisor"),
            (self.momentum_persistence == 0, "momentum_persistence"),
        ];
        match counts.iter().find(|(bad, _)| *bad) {
            Some((_, name)) => Err(CmgFdiParamError::NotPositive { name }),
            None => Ok(()),
        }
    }
}

/// One CMG's window and verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Channel<T> {
    /// Predicted rate `r`, rad/s (None until the first frame).
    rate: Option<T>,
    /// Encoder angle at the window's start, rad.
    start: T,
    /// `sum dP`, `sum |dP|`, `sum (r_meas - r) dt`.
    predicted: T,
    predicted_abs: T,
    rate_residual: T,
    ticks: u16,
    /// Kind of the last flagged windows and their number.
    strikes: (Option<CmgFinding>, u8),
    finding: Option<CmgFinding>,
    /// The latched finding's size (bias rad/s, momentum N m s).
    size: T,
}

impl<T: RealField + Copy> Default for Channel<T> {
    fn default() -> Self {
        Self {
            rate: None,
            start: T::zero(),
            predicted: T::zero(),
            predicted_abs: T::zero(),
            rate_residual: T::zero(),
            ticks: 0,
            strikes: (None, 0),
            finding: None,
            size: T::zero(),
        }
    }
}

/// What the monitor reports beyond its findings (for telemetry and tuning).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CmgFdiTelemetry<T> {
    /// Largest `|e_a| / angle_threshold_rad` of a completed window, any CMG.
    pub max_angle_ratio: T,
    /// Largest momentum departure `|d|` seen, N m s.
    pub max_momentum_departure_nms: T,
    /// Windows flagged (before persistence).
    pub flagged_windows: u32,
    /// Frames whose gimbal readings were not finite (skipped).
    pub invalid_frames: u32,
}

/// The CMG monitor. See the [module docs](self).
#[derive(Debug, Clone, Copy)]
pub struct CmgFdi<T> {
    p: CmgFdiParams<T>,
    /// `exp(-dt / tau)`.
    decay: T,
    /// `tau (1 - a)`.
    lag: T,
    channels: [Channel<T>; NUM_CMGS],
    /// `H_ref`, inertial, N m s.
    reference: Option<Vector3<T>>,
    /// CMG the last rotor checks named and how many in a row.
    momentum_strikes: (Option<usize>, u16),
    rotor_lost: bool,
    tick_count: u16,
    telemetry: CmgFdiTelemetry<T>,
}

impl<T: RealField + Copy> CmgFdi<T> {
    /// A monitor of validated parameters.
    pub fn new(p: &CmgFdiParams<T>) -> Result<Self, CmgFdiParamError> {
        p.validate()?;
        // Validated: tau > 0.
        let decay = (-p.base_period_s / p.gimbal_time_constant_s).exp();
        Ok(Self {
            p: *p,
            decay,
            lag: p.gimbal_time_constant_s * (T::one() - decay),
            channels: [Channel::default(); NUM_CMGS],
            reference: None,
            momentum_strikes: (None, 0),
            rotor_lost: false,
            tick_count: 0,
            telemetry: CmgFdiTelemetry {
                max_angle_ratio: T::zero(),
                max_momentum_departure_nms: T::zero(),
                flagged_windows: 0,
                invalid_frames: 0,
            },
        })
    }

    /// The latched findings by CMG index.
    pub fn findings(&self) -> [Option<CmgFinding>; NUM_CMGS] {
        self.channels.map(|c| c.finding)
    }

    /// The counters.
    pub fn telemetry(&self) -> &CmgFdiTelemetry<T> {
        &self.telemetry
    }

    /// What the steering may use (module docs).
    pub fn usage(&self) -> CmgUsage<T> {
        let mut u = CmgUsage::all();
        for (j, c) in self.channels.iter().enumerate() {
            let (Some(usable), Some(scale), Some(offset)) = (u.usable.get_mut(j), u.momentum_scale.get_mut(j), u.rate_offset.get_mut(j))
            else {
                continue;
            };
            match c.finding {
                Some(CmgFinding::GimbalStuck) => *usable = false,
                Some(CmgFinding::RotorStop) => {
                    *usable = false;
                    *scale = T::zero();
                }
                Some(CmgFinding::GimbalRateBias) => *offset = c.size,
                None => {}
            }
        }
        u
    }

    /// One base tick: `frame` sampled after `applied_rad_s` (the gimbal rates commanded
    /// last tick, as sent) acted for a tick; `estimate` the bus attitude and rate if
    /// valid; `steering` the cluster's geometry. Findings go to `log`.
    pub fn step<const LOG: usize>(
        &mut self,
        frame: &SensorFrame<T>,
        applied_rad_s: &[T; NUM_CMGS],
        estimate: Option<(UnitQuaternion<T>, Vector3<T>)>,
        steering: &CmgSteering<T>,
        log: &mut EventLog<T, LOG>,
    ) {
        let finite = frame.gimbal_angle_rad.iter().chain(frame.gimbal_rate_rad_s.iter()).all(|x| x.is_finite());
        if !finite {
            self.telemetry.invalid_frames = self.telemetry.invalid_frames.saturating_add(1);
            return;
        }
        let limit = steering.gimbal_rate_limit_rad_s();
        for j in 0..NUM_CMGS {
            let (Some(angle), Some(rate), Some(cmd)) =
                (frame.gimbal_angle_rad.get(j), frame.gimbal_rate_rad_s.get(j), applied_rad_s.get(j))
            else {
                continue;
            };
            let c = if cmd.is_finite() { cmd.max(-limit).min(limit) } else { T::zero() };
            if let Some(event) = self.gimbal_tick(j, *angle, *rate, c, frame.tick) {
                log.push(event);
            }
        }
        self.tick_count = self.tick_count.saturating_add(1);
        if self.tick_count >= self.p.momentum_divisor {
            self.tick_count = 0;
            if let Some(event) = self.momentum_check(frame, estimate, steering) {
                log.push(event);
            }
        }
    }

    /// CMG index `j`'s tick: the window sums, and at a window's end its verdict.
    fn gimbal_tick(&mut self, j: usize, angle: T, rate: T, cmd: T, tick: u64) -> Option<Event<T>> {
        let (decay, lag, dt) = (self.decay, self.lag, self.p.base_period_s);
        let (thr_a, thr_r, thr_s) = (self.p.angle_threshold_rad, self.p.rate_threshold_rad, self.p.rate_scale_threshold);
        let (window, persistence) = (self.p.window_ticks, self.p.persistence);
        let ch = self.channels.get_mut(j)?;
        if ch.finding.is_some() {
            return None;
        }
        let Some(r) = ch.rate else {
            // The first frame: the model starts from the measured rate.
            ch.rate = Some(rate);
            ch.start = angle;
            return None;
        };
        // The tick just ended: the model's increment and its rate now.
        let dp = cmd * dt + (r - cmd) * lag;
        let r_now = cmd + (r - cmd) * decay;
        ch.rate = Some(r_now);
        ch.predicted += dp;
        ch.predicted_abs += dp.abs();
        ch.rate_residual += (rate - r_now) * dt;
        ch.ticks = ch.ticks.saturating_add(1);
        if ch.ticks < window {
            return None;
        }
        let moved = angle - ch.start;
        let e_a = moved - ch.predicted;
        let e_r = ch.rate_residual;
        let thr_rate = thr_r + thr_s * ch.predicted_abs;
        let two: T = nalgebra::convert(2.0);
        let ratio = e_a.abs() / thr_a;
        if ratio > self.telemetry.max_angle_ratio {
            self.telemetry.max_angle_ratio = ratio;
        }
        let flagged = e_a.abs() > thr_a && e_r.abs() > thr_rate && (e_a > T::zero()) == (e_r > T::zero());
        let kind = if !flagged {
            None
        } else if moved.abs() <= thr_a && ch.predicted.abs() > two * thr_a {
            Some(CmgFinding::GimbalStuck)
        } else {
            Some(CmgFinding::GimbalRateBias)
        };
        // Window duration, > 0 (window >= 1, dt > 0).
        let span = dt * nalgebra::convert::<f64, T>(f64::from(ch.ticks));
        let bias = e_a / span;
        ch.start = angle;
        ch.predicted = T::zero();
        ch.predicted_abs = T::zero();
        ch.rate_residual = T::zero();
        ch.ticks = 0;
        let Some(kind) = kind else {
            ch.strikes = (None, 0);
            return None;
        };
        self.telemetry.flagged_windows = self.telemetry.flagged_windows.saturating_add(1);
        ch.strikes = if ch.strikes.0 == Some(kind) { (Some(kind), ch.strikes.1.saturating_add(1)) } else { (Some(kind), 1) };
        if ch.strikes.1 < persistence {
            return None;
        }
        ch.finding = Some(kind);
        ch.size = if kind == CmgFinding::GimbalRateBias { bias } else { T::zero() };
        Some(cmg_event(tick, j, kind, ch.size))
    }

    /// One rotor check (module docs).
    fn momentum_check(
        &mut self,
        frame: &SensorFrame<T>,
        estimate: Option<(UnitQuaternion<T>, Vector3<T>)>,
        steering: &CmgSteering<T>,
    ) -> Option<Event<T>> {
        let (q, w) = estimate?;
        if self.rotor_lost || !w.iter().all(|x| x.is_finite()) {
            return None;
        }
        let spin = steering.spin_axes(&frame.gimbal_angle_rad);
        let h0 = steering.rotor_momentum_nms();
        let h = spin.iter().fold(Vector3::zeros(), |acc, s| acc + s) * h0;
        let total = q * (self.p.inertia_total_bus_kg_m2 * w + h);
        if !total.iter().all(|x| x.is_finite()) {
            return None;
        }
        let reference = *self.reference.get_or_insert(total);
        let d = total - reference;
        // Low-pass reference, gain dt_check / tau_ref (both > 0, validated), at most 1.
        let period = self.p.base_period_s * nalgebra::convert::<f64, T>(f64::from(self.p.momentum_divisor));
        let gain = (period / self.p.momentum_reference_time_constant_s).min(T::one());
        self.reference = Some(reference + d * gain);
        let size = d.norm();
        if size > self.telemetry.max_momentum_departure_nms {
            self.telemetry.max_momentum_departure_nms = size;
        }
        if size <= self.p.momentum_threshold_nms {
            self.momentum_strikes = (None, 0);
            return None;
        }
        let half: T = nalgebra::convert(0.5);
        let mut best: Option<(usize, T, T)> = None;
        for (j, s) in spin.iter().enumerate() {
            if self.channels.get(j).is_none_or(|c| c.finding.is_some()) {
                continue;
            }
            let axis = q * s;
            let c = d.dot(&axis);
            let off = (d - axis * c).norm();
            if c > T::zero() && off < half * size && best.is_none_or(|(_, _, o)| off < o) {
                best = Some((j, c, off));
            }
        }
        let Some((j, c, _)) = best else {
            self.momentum_strikes = (None, 0);
            return None;
        };
        self.momentum_strikes = match self.momentum_strikes {
            (Some(k), n) if k == j => (Some(j), n.saturating_add(1)),
            _ => (Some(j), 1),
        };
        if self.momentum_strikes.1 < self.p.momentum_persistence {
            return None;
        }
        self.rotor_lost = true;
        let ch = self.channels.get_mut(j)?;
        ch.finding = Some(CmgFinding::RotorStop);
        ch.size = c;
        Some(cmg_event(frame.tick, j, CmgFinding::RotorStop, c))
    }
}

/// The `CmgFault` event of CMG index `j`.
fn cmg_event<T: RealField + Copy>(tick: u64, j: usize, kind: CmgFinding, size: T) -> Event<T> {
    let id = u8::try_from(j.saturating_add(1)).unwrap_or(u8::MAX);
    Event::new(tick, Severity::Critical, EventCode::CmgFault, id, [nalgebra::convert(f64::from(kind.code())), size])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{c, f, reference_params};

    extern crate std;

    fn params<T: RealField + Copy>() -> CmgFdiParams<T> {
        CmgFdiParams {
            base_period_s: c(1e-3),
            gimbal_time_constant_s: c(0.01),
            window_ticks: 200,
            persistence: 2,
            angle_threshold_rad: c(1.2e-5),
            rate_threshold_rad: c(1.7e-5),
            rate_scale_threshold: c(4e-3),
            inertia_total_bus_kg_m2: Matrix3::from_diagonal(&Vector3::new(c(978.0), c(878.0), c(603.6))),
            momentum_divisor: 10,
            momentum_threshold_nms: c(1.0),
            momentum_persistence: 5,
            momentum_reference_time_constant_s: c(100.0),
        }
    }

    /// The exact servo with an optional fault on CMG 1 (index 1), the command a slow sine.
    /// Returns the findings and the tick of the first.
    fn run<T: RealField + Copy>(fault: Option<CmgFinding>, bias: f64, noise: f64) -> ([Option<CmgFinding>; 4], Option<u64>, CmgFdi<T>) {
        let steering = CmgSteering::new(&reference_params::<T>().cmg);
        let mut m = CmgFdi::new(&params::<T>()).unwrap();
        let mut log: EventLog<T, 8> = EventLog::new();
        let (dt, tau) = (1e-3f64, 0.01f64);
        let mut state = [(0.1f64, 0.0f64); 4];
        let mut cmd = [0.0f64; 4];
        let mut rng = crate::test_support::Lcg::new(7);
        let onset = 500u64;
        for k in 0..3000u64 {
            let mut frame = SensorFrame::<T> { tick: k, ..SensorFrame::default() };
            for (j, (a, r)) in state.iter().enumerate() {
                frame.gimbal_angle_rad[j] = c(*a + 1e-6 * noise * rng.gaussian());
                frame.gimbal_rate_rad_s[j] = c(*r + 1e-4 * noise * rng.gaussian());
            }
            let applied = cmd.map(c::<T>);
            m.step(&frame, &applied, None, &steering, &mut log);
            // The next tick's command and the exact servo over it (sub-stepped).
            let t = k as f64 * dt;
            cmd = [0.02 * (t * 3.0).sin(), -0.015, 0.01 * (t * 2.0).cos(), 0.005];
            for (j, (a, r)) in state.iter_mut().enumerate() {
                let faulty = j == 1 && k >= onset;
                let target = match fault {
                    Some(CmgFinding::GimbalRateBias) if faulty => cmd[j] + bias,
                    _ => cmd[j],
                };
                if faulty && fault == Some(CmgFinding::GimbalStuck) {
                    *r = 0.0;
                    continue;
                }
                for _ in 0..100 {
                    let h = dt / 100.0;
                    *a += *r * h;
                    *r += (target - *r) / tau * h;
                }
            }
        }
        let mut out = [Event::blank(); 8];
        let n = log.drain(&mut out);
        (m.findings(), out.iter().take(n).map(|e| e.tick).next(), m)
    }

    fn isolates<T: RealField + Copy>() {
        let (found, _, m) = run::<T>(None, 0.0, 1.0);
        assert_eq!(found, [None; 4], "no alarm: {:?}", m.telemetry());
        // The exact model leaves the sensor noise only: well below the 6-sigma threshold.
        assert!(f(m.telemetry().max_angle_ratio) < 0.7, "{:?}", m.telemetry());
        let (found, tick, _) = run::<T>(Some(CmgFinding::GimbalStuck), 0.0, 1.0);
        assert_eq!(found, [None, Some(CmgFinding::GimbalStuck), None, None]);
        // Two flagged windows of 200 ticks after the onset's window.
        assert!(tick.unwrap() <= 500 + 3 * 200, "{tick:?}");
        let (found, tick, m) = run::<T>(Some(CmgFinding::GimbalRateBias), 0.003, 1.0);
        assert_eq!(found, [None, Some(CmgFinding::GimbalRateBias), None, None]);
        assert!(tick.unwrap() <= 500 + 3 * 200, "{tick:?}");
        // The estimate (rad/s) within 5 % (the servo's lag at the window's edge).
        assert!((f(m.usage().rate_offset[1]) - 0.003).abs() < 1.5e-4, "{:?}", m.usage().rate_offset);
        assert!(m.usage().usable[1]);
    }

    #[test]
    fn isolates_gimbal_faults_f64() {
        isolates::<f64>();
    }

    #[test]
    fn isolates_gimbal_faults_f32() {
        isolates::<f32>();
    }

    /// A rotor losing 5 N m s along its spin axis is named; nothing before.
    fn rotor<T: RealField + Copy>() {
        let steering = CmgSteering::new(&reference_params::<T>().cmg);
        let mut m = CmgFdi::new(&params::<T>()).unwrap();
        let mut log: EventLog<T, 8> = EventLog::new();
        let angles = [0.3, -0.2, 0.5, 0.1];
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(c(0.2), c(-0.1), c(0.4)));
        let s = steering.spin_axes(&angles.map(c::<T>));
        let j_bus = params::<T>().inertia_total_bus_kg_m2;
        for k in 0..400u64 {
            let lost = if k >= 200 { 0.05 * (k - 200) as f64 } else { 0.0 };
            // The momentum the rotor lost is in the bodies: J w = lost s_2 (bus frame).
            let w = j_bus.try_inverse().unwrap() * (s[2] * c::<T>(lost));
            let frame = SensorFrame::<T> { tick: k, gimbal_angle_rad: angles.map(c), ..SensorFrame::default() };
            m.step(&frame, &[T::zero(); 4], Some((q, w)), &steering, &mut log);
            if k < 200 {
                assert_eq!(m.findings(), [None; 4]);
            }
        }
        assert_eq!(m.findings(), [None, None, Some(CmgFinding::RotorStop), None]);
        assert!(!m.usage().usable[2] && m.usage().momentum_scale[2] == T::zero());
    }

    #[test]
    fn isolates_rotor_stop_f64() {
        rotor::<f64>();
    }

    #[test]
    fn isolates_rotor_stop_f32() {
        rotor::<f32>();
    }

    #[test]
    fn refuses_bad_params() {
        let mut p = params::<f64>();
        p.window_ticks = 0;
        assert_eq!(CmgFdi::new(&p).err(), Some(CmgFdiParamError::NotPositive { name: "window_ticks" }));
        let mut p = params::<f64>();
        p.gimbal_time_constant_s = f64::NAN;
        assert!(CmgFdi::new(&p).is_err());
    }
}
