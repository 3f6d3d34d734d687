//! The baseline (fault-unaware) attitude controller: estimator every base tick, PD on
//! the quaternion error and CMG steering every attitude tick, strut forces zero.
//!
//! **Scheduling.** [`BaselineController::step`] is called once per base tick (the
//! monitor rate, `base_rate_hz`). The estimator runs on every call. The attitude law
//! runs once per attitude period of `N = base_rate_hz / rate_hz` ticks, on the first
//! frame of the period (`tick / N` changed: `tick % N == 0` when no frame is lost);
//! in between, the last command is held. A gap in the tick sequence is an overrun
//! (the caller slipped, or frames were lost) and is counted; a repeated or earlier tick
//! is counted and answered with the held command, nothing else runs.
//!
//! **Attitude law.** With the estimate `q = q_inertial_from_bus` and the target
//! `q_t = q_inertial_from_target`, the error `q_e = q_t^-1 (x) q` is taken with a
//! non-negative scalar part (the shortest rotation), `e = vec(q_e) = sin(theta/2) axis`.
//! Per axis `i`:
//!
//! ```text
//!     T_cmd,i = -K_p,i e_i - K_d,i (w_i - w_target,i),     w_target = 0 (attitude hold)
//!     K_p,i   = 2 J_ii w_n^2          (the 2 undoes the half angle: K_p e ~ J w_n^2 theta)
//!     K_d,i   = 2 zeta w_n J_ii,      w_n = 2 pi bandwidth_hz
//! ```
//!
//! so that each small-angle axis of the rigid satellite obeys
//! `theta'' + 2 zeta w_n theta' + w_n^2 theta = 0`. `w` is the mean of the estimator's
//! bias-corrected bus rate over the base ticks of the attitude period that just ended:
//! since the gyro integrates, that is the angle increment over the attitude period
//! divided by the period, and a line at a multiple of the attitude rate (the rotors'
//! 100 Hz at a 100 Hz law) averages out instead of aliasing to a constant.
//!
//! **Torque to gimbal rates.** The CMGs torque the up platform by `T = -h' - w_up x h`,
//! so the momentum-rate command is `h'_cmd = -T_cmd - w_up x h`, with `w_up` from the
//! up-platform gyro (held when stale; the bus rate until a first valid sample) and `h`
//! from the gimbal angles. The up frame is taken parallel to the bus frame (the
//! platform's tilt, micro-radians, is below the law's accuracy). The steering law
//! ([`steering`](crate::steering)) turns `h'_cmd` into gimbal rates.
//!
//! **Failed CMGs.** [`BaselineController::set_cmg_usage`] (the fault-aware
//! controller's CMG monitor; the baseline itself never calls it) takes CMGs out of the
//! steering, a stopped rotor out of `h`, and subtracts an estimated gimbal rate bias
//! from the command ([`CmgUsage`]).
//!
//! **Invalid inputs.** No usable estimate (none yet, or the gyro stale, see
//! [`estimator`](crate::estimator)): [`Mode::Standby`], gimbals at rest. Non-finite
//! gimbal angles, or a steering failure, at an attitude tick: gimbals at rest (no
//! CMG torque beyond `-w_up x h`), counted. Everything the estimator refuses is
//! counted there. The command is finite for any frame.

use nalgebra::{RealField, UnitQuaternion, Vector3};

use crate::estimator::{AttitudeEstimator, EstimatorNotice, EstimatorTelemetry};
use crate::frame::{ActuatorCommand, Mode, SensorFrame};
use crate::params::{FswParams, ParamError};
use crate::steering::{CmgSteering, CmgUsage};

/// Per-axis PD gains (bus axes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdGains<T> {
    /// Proportional gain on the quaternion vector part, N m (per unit of `sin(theta/2)`).
    pub kp_nm: Vector3<T>,
    /// Derivative gain on the rate error, N m s/rad.
    pub kd_nms: Vector3<T>,
}

impl<T: RealField + Copy> PdGains<T> {
    /// `K_p,i = 2 J_ii w_n^2`, `K_d,i = 2 zeta w_n J_ii` with `w_n = 2 pi bandwidth_hz`.
    pub fn design(params: &FswParams<T>) -> Self {
        let wn = params.natural_frequency_rad_s();
        let two: T = nalgebra::convert(2.0);
        let j = params.inertia_total_bus_kg_m2.diagonal();
        Self { kp_nm: j * (two * wn * wn), kd_nms: j * (two * params.damping_ratio * wn) }
    }
}

/// Counters of the controller (saturating) and the last values worth watching.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerTelemetry<T> {
    /// Calls of [`BaselineController::step`].
    pub steps: u64,
    /// Runs of the attitude law.
    pub attitude_updates: u64,
    /// Frames that arrived more than one tick after the previous one (overruns).
    pub overruns: u64,
    /// Ticks missing from the sequence, summed over the overruns.
    pub ticks_missed: u64,
    /// Attitude periods with no frame at all (the law did not run in them).
    pub attitude_cycles_missed: u64,
    /// Frames whose tick was not after the previous one (answered with the held command).
    pub ticks_repeated: u64,
    /// Up-gyro samples refused (non-finite).
    pub up_gyro_rejected: u64,
    /// Attitude ticks with non-finite gimbal angles (gimbals commanded to rest).
    pub invalid_gimbal_angles: u64,
    /// Attitude ticks where the torque command overflowed (gimbals commanded to rest).
    pub non_finite_torque: u64,
    /// Attitude ticks where steering failed (gimbals commanded to rest).
    pub steering_failures: u64,
    /// Attitude ticks where the gimbal rates were scaled into the rate limit.
    pub rate_limited: u64,
    /// Smallest singularity measure `det(A A^T)` seen (infinite before the first).
    pub min_singularity_measure: T,
}

impl<T: RealField + Copy> Default for ControllerTelemetry<T> {
    fn default() -> Self {
        Self {
            steps: 0,
            attitude_updates: 0,
            overruns: 0,
            ticks_missed: 0,
            attitude_cycles_missed: 0,
            ticks_repeated: 0,
            up_gyro_rejected: 0,
            invalid_gimbal_angles: 0,
            non_finite_torque: 0,
            steering_failures: 0,
            rate_limited: 0,
            min_singularity_measure: T::max_value().unwrap_or_else(T::one),
        }
    }
}

fn inc(c: &mut u64) {
    *c = c.saturating_add(1);
}

/// What the attitude law has at an attitude tick (all bus frame unless named).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeContext<T> {
    /// Attitude error `vec(q_t^-1 (x) q)`, shortest rotation.
    pub error: Vector3<T>,
    /// Bus rate estimate, rad/s.
    pub omega_bus_rad_s: Vector3<T>,
    /// Last valid up-platform rate (up frame; the bus rate until a first sample), rad/s.
    pub omega_up_rad_s: Vector3<T>,
    /// The PD torque `-K_p e - K_d w`, N m.
    pub torque_pd: Vector3<T>,
}

/// The baseline attitude controller. See the [module docs](self).
#[derive(Debug, Clone, Copy)]
pub struct BaselineController<T> {
    gains: PdGains<T>,
    steering: CmgSteering<T>,
    estimator: AttitudeEstimator<T>,
    /// Base ticks per attitude period, >= 1.
    divisor: u64,
    /// `q_inertial_from_target`.
    target: UnitQuaternion<T>,
    last_tick: Option<u64>,
    last_period: Option<u64>,
    /// Last valid up-platform rate, up frame, rad/s.
    omega_up_rad_s: Option<Vector3<T>>,
    /// Sums of the bus and up rates over the base ticks of this attitude period, and
    /// their number (the means of the period at the next attitude tick).
    rate_sums: (Vector3<T>, Vector3<T>, u64),
    /// The last command, held between attitude ticks and answered to a repeated tick.
    command: ActuatorCommand<T>,
    telemetry: ControllerTelemetry<T>,
    /// The CMGs the steering may use (all unless told otherwise).
    cmg_usage: CmgUsage<T>,
}

impl<T: RealField + Copy> BaselineController<T> {
    /// A controller for validated `params`, target attitude the identity, in
    /// [`Mode::Standby`] until the first valid star-tracker sample.
    pub fn new(params: &FswParams<T>) -> Result<Self, ParamError> {
        params.validate()?;
        let divisor = u64::from(params.attitude_divisor()?).max(1);
        Ok(Self {
            gains: PdGains::design(params),
            steering: CmgSteering::new(&params.cmg),
            estimator: AttitudeEstimator::new(params),
            divisor,
            target: UnitQuaternion::identity(),
            last_tick: None,
            last_period: None,
            omega_up_rad_s: None,
            rate_sums: (Vector3::zeros(), Vector3::zeros(), 0),
            command: ActuatorCommand::default(),
            telemetry: ControllerTelemetry::default(),
            cmg_usage: CmgUsage::all(),
        })
    }

    /// Sets the target attitude `q_inertial_from_target` (held from the next attitude tick).
    pub fn set_target(&mut self, q_inertial_from_target: UnitQuaternion<T>) {
        self.target = q_inertial_from_target;
    }

    /// The target attitude `q_inertial_from_target`.
    pub fn target(&self) -> UnitQuaternion<T> {
        self.target
    }

    /// The CMGs the steering may use from the next attitude tick (module docs).
    pub fn set_cmg_usage(&mut self, usage: CmgUsage<T>) {
        self.cmg_usage = usage;
    }

    /// New PD gains (a parameter table), from the next attitude tick.
    pub fn set_gains(&mut self, gains: PdGains<T>) {
        self.gains = gains;
    }

    /// The PD gains.
    pub fn gains(&self) -> &PdGains<T> {
        &self.gains
    }

    /// Base ticks per attitude period.
    pub fn attitude_divisor(&self) -> u64 {
        self.divisor
    }

    /// The steering law with the CMG cluster's geometry as it knows it.
    pub fn steering(&self) -> &CmgSteering<T> {
        &self.steering
    }

    /// The attitude estimator.
    pub fn estimator(&self) -> &AttitudeEstimator<T> {
        &self.estimator
    }

    /// The controller's counters.
    pub fn telemetry(&self) -> &ControllerTelemetry<T> {
        &self.telemetry
    }

    /// The estimator's counters.
    pub fn estimator_telemetry(&self) -> &EstimatorTelemetry {
        self.estimator.telemetry()
    }

    /// What the estimator refused or changed at the last step, taken (for the event log).
    pub fn take_estimator_notices(&mut self) -> [Option<EstimatorNotice<T>>; 3] {
        self.estimator.take_notices()
    }

    /// The attitude error `e = vec(q_t^-1 (x) q)` with a non-negative scalar part
    /// (`sin(theta/2) axis`, bus frame), if there is an estimate.
    pub fn attitude_error(&self) -> Option<Vector3<T>> {
        self.estimator.attitude().map(|q| {
            let qe = self.target.inverse() * q;
            if qe.w < T::zero() { -qe.imag() } else { qe.imag() }
        })
    }

    /// One base tick: estimator, and the attitude law if a new attitude period began.
    /// Returns the command for this tick (finite for any frame).
    pub fn step(&mut self, frame: &SensorFrame<T>) -> ActuatorCommand<T> {
        self.step_shaped(frame, Mode::Baseline, |c| c.torque_pd)
    }

    /// [`step`](Self::step) with the attitude law's torque passed through `shape` at an
    /// attitude tick (the fault-aware controller's reconfiguration), reported as `mode`.
    /// A non-finite shaped torque is refused like a non-finite law.
    pub fn step_shaped(
        &mut self,
        frame: &SensorFrame<T>,
        mode: Mode,
        shape: impl FnOnce(&AttitudeContext<T>) -> Vector3<T>,
    ) -> ActuatorCommand<T> {
        inc(&mut self.telemetry.steps);
        let elapsed = match self.last_tick {
            None => 0,
            Some(last) if frame.tick > last => {
                let gap = frame.tick.wrapping_sub(last);
                if gap > 1 {
                    inc(&mut self.telemetry.overruns);
                    self.telemetry.ticks_missed = self.telemetry.ticks_missed.saturating_add(gap.wrapping_sub(1));
                }
                gap
            }
            Some(_) => {
                inc(&mut self.telemetry.ticks_repeated);
                self.command.tick = frame.tick;
                return self.command;
            }
        };
        self.last_tick = Some(frame.tick);
        self.estimator.update(frame, elapsed);
        if frame.up_gyro_fresh {
            if frame.omega_up_rad_s.iter().all(|x| x.is_finite()) {
                self.omega_up_rad_s = Some(Vector3::from(frame.omega_up_rad_s));
            } else {
                inc(&mut self.telemetry.up_gyro_rejected);
            }
        }

        let omega_bus = self.estimator.omega_bus_rad_s();
        let omega_up = self.omega_up_rad_s.unwrap_or(omega_bus);
        let (sb, su, n) = &mut self.rate_sums;
        // A gap of `elapsed` ticks held the same rate; the first frame counts once.
        // `clamp(1, divisor)` without its `min <= max` assertion (a panic path the
        // optimiser cannot remove, though `new` makes the divisor at least 1).
        let weight = elapsed.min(self.divisor).max(1);
        *sb += omega_bus * nalgebra::convert::<f64, T>(weight as f64);
        *su += omega_up * nalgebra::convert::<f64, T>(weight as f64);
        *n = n.saturating_add(weight);

        let period = frame.tick.checked_div(self.divisor).unwrap_or(frame.tick);
        if self.last_period != Some(period) {
            if let Some(last) = self.last_period {
                let skipped = period.saturating_sub(last).saturating_sub(1);
                self.telemetry.attitude_cycles_missed = self.telemetry.attitude_cycles_missed.saturating_add(skipped);
            }
            self.last_period = Some(period);
            self.command = self.attitude_update(frame, mode, shape);
        }
        self.command.tick = frame.tick;
        self.command
    }

    /// The attitude law and the steering, for one attitude tick.
    fn attitude_update(
        &mut self,
        frame: &SensorFrame<T>,
        mode: Mode,
        shape: impl FnOnce(&AttitudeContext<T>) -> Vector3<T>,
    ) -> ActuatorCommand<T> {
        inc(&mut self.telemetry.attitude_updates);
        // The mean rates over the period (module docs), then a new period begins.
        let (sb, su, n) = core::mem::replace(&mut self.rate_sums, (Vector3::zeros(), Vector3::zeros(), 0));
        let Some(e) = self.attitude_error() else {
            return ActuatorCommand::at_rest(frame.tick, Mode::Standby);
        };
        let count: T = nalgebra::convert(n.max(1) as f64);
        let (omega_bus, omega_up) = (sb / count, su / count);
        let torque_pd: Vector3<T> = -self.gains.kp_nm.component_mul(&e) - self.gains.kd_nms.component_mul(&omega_bus);
        let torque = shape(&AttitudeContext { error: e, omega_bus_rad_s: omega_bus, omega_up_rad_s: omega_up, torque_pd });
        let mut cmd = ActuatorCommand::at_rest(frame.tick, mode);
        if !torque.iter().all(|x| x.is_finite()) {
            // A finite but absurd rate overflowed the law.
            inc(&mut self.telemetry.non_finite_torque);
            return cmd;
        }
        cmd.torque_cmd_up_nm = torque.into();

        let angles = frame.gimbal_angle_rad;
        if !angles.iter().all(|x| x.is_finite()) {
            inc(&mut self.telemetry.invalid_gimbal_angles);
            return cmd;
        }
        // The spin axes once for the momentum and the steering (the trigonometry is the
        // costliest part of the law on a single-precision FPU).
        let spin = self.steering.spin_axes(&angles);
        let usage = self.cmg_usage;
        let h = self.steering.momentum_from_spin_axes_used(&spin, &usage);
        let hdot_cmd = -torque - omega_up.cross(&h);
        match self.steering.steer_used(&spin, &hdot_cmd, &usage.usable) {
            Ok(mut out) => {
                let limit = self.steering.gimbal_rate_limit_rad_s();
                for (r, b) in out.gimbal_rate_rad_s.iter_mut().zip(usage.rate_offset.iter()) {
                    *r = (*r - *b).max(-limit).min(limit);
                }
                if out.rate_scale < T::one() {
                    inc(&mut self.telemetry.rate_limited);
                }
                if out.singularity_measure < self.telemetry.min_singularity_measure {
                    self.telemetry.min_singularity_measure = out.singularity_measure;
                }
                cmd.gimbal_rate_cmd_rad_s = out.gimbal_rate_rad_s;
                cmd.singularity_measure = out.singularity_measure;
            }
            Err(_) => inc(&mut self.telemetry.steering_failures),
        }
        cmd
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::consts::{MAX_STRUTS, NUM_CMGS};
    use crate::test_support::{c, f, reference_params, v};

    fn good_frame<T: RealField + Copy>(tick: u64, q: UnitQuaternion<T>) -> SensorFrame<T> {
        let qc = q.into_inner();
        let w = [c(1e-4), c(-2e-4), c(5e-5)];
        SensorFrame {
            tick,
            star_q_inertial_from_bus: [qc.w, qc.i, qc.j, qc.k],
            star_fresh: tick.is_multiple_of(100),
            omega_bus_rad_s: w,
            bus_gyro_fresh: true,
            omega_up_rad_s: w,
            up_gyro_fresh: true,
            n_struts: 6,
            struts_fresh: true,
            gimbal_angle_rad: [c(0.1), c(-0.2), c(0.05), c(0.3)],
            ..SensorFrame::default()
        }
    }

    fn gains_formula<T: RealField + Copy>(tol: f64) {
        let p = reference_params::<T>();
        let ctl = BaselineController::new(&p).unwrap();
        let wn = 2.0 * core::f64::consts::PI * 0.08;
        for (i, jii) in [978.0, 878.0, 603.6].into_iter().enumerate() {
            let kp = f(ctl.gains().kp_nm[i]);
            let kd = f(ctl.gains().kd_nms[i]);
            assert!((kp - 2.0 * jii * wn * wn).abs() <= tol * kp, "kp[{i}] = {kp}");
            assert!((kd - 2.0 * 0.7 * wn * jii).abs() <= tol * kd, "kd[{i}] = {kd}");
        }
        // Reference numbers: w_n = 0.50265 rad/s, K_p,x = 494.2 N m, K_d,x = 688.23 N m s (J_xx = 978).
        assert!((f(ctl.gains().kp_nm.x) - 494.207).abs() < 0.01);
        assert!((f(ctl.gains().kd_nms.x) - 688.235).abs() < 0.01);
    }

    #[test]
    fn gains_formula_f64() {
        gains_formula::<f64>(1e-12);
    }

    #[test]
    fn gains_formula_f32() {
        gains_formula::<f32>(1e-6);
    }

    /// The law runs every tenth tick and the command is held in between; strut forces
    /// stay zero; standby until the first star-tracker sample.
    fn schedule<T: RealField + Copy>() {
        let mut ctl = BaselineController::new(&reference_params::<T>()).unwrap();
        let target = UnitQuaternion::from_scaled_axis(v::<T>(0.01, -0.005, 0.002));
        ctl.set_target(target);
        let mut fr = good_frame::<T>(0, UnitQuaternion::identity());
        fr.star_fresh = false;
        assert_eq!(ctl.step(&fr).mode, Mode::Standby);
        let mut held = ActuatorCommand::default();
        for tick in 1..=1000u64 {
            let mut fr = good_frame::<T>(tick, UnitQuaternion::identity());
            fr.star_fresh = tick == 5 || tick % 100 == 0;
            let cmd = ctl.step(&fr);
            assert_eq!(cmd.tick, tick);
            assert!(cmd.strut_force_cmd_n.iter().all(|x| *x == T::zero()));
            if tick < 10 {
                assert_eq!(cmd.mode, Mode::Standby, "no attitude law before tick 10");
            } else {
                assert_eq!(cmd.mode, Mode::Baseline);
                assert!(cmd.gimbal_rate_cmd_rad_s.iter().any(|x| *x != T::zero()));
            }
            if tick % 10 != 0 {
                assert_eq!(cmd.gimbal_rate_cmd_rad_s, held.gimbal_rate_cmd_rad_s, "held between attitude ticks");
            }
            held = cmd;
        }
        let t = ctl.telemetry();
        assert_eq!((t.steps, t.attitude_updates, t.overruns, t.ticks_repeated), (1001, 101, 0, 0));
        assert!(f(t.min_singularity_measure) > 0.1);
    }

    #[test]
    fn schedule_f64() {
        schedule::<f64>();
    }

    #[test]
    fn schedule_f32() {
        schedule::<f32>();
    }

    /// Gaps and repeats are counted; a lost attitude tick is caught up on the next frame.
    #[test]
    fn tick_gaps_and_repeats() {
        let mut ctl = BaselineController::new(&reference_params::<f64>()).unwrap();
        for tick in [0u64, 1, 2, 2, 1, 13, 14, 45] {
            ctl.step(&good_frame(tick, UnitQuaternion::identity()));
        }
        let t = ctl.telemetry();
        assert_eq!(t.ticks_repeated, 2);
        assert_eq!(t.overruns, 2);
        assert_eq!(t.ticks_missed, 10 + 30);
        // Periods 0, 1 (at tick 13), 4 (at tick 45): 2 and 3 were missed.
        assert_eq!(t.attitude_updates, 3);
        assert_eq!(t.attitude_cycles_missed, 2);
    }

    /// `q` and `-q` are the same attitude: the error is the shortest rotation either way.
    #[test]
    fn shortest_rotation() {
        let mut ctl = BaselineController::new(&reference_params::<f64>()).unwrap();
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.02, 0.0, 0.0));
        let mut fr = good_frame(0, q);
        fr.star_fresh = true;
        let neg = -q.into_inner();
        fr.star_q_inertial_from_bus = [neg.w, neg.i, neg.j, neg.k];
        ctl.step(&fr);
        let e = ctl.attitude_error().unwrap();
        assert!((e - Vector3::new(0.01f64.sin(), 0.0, 0.0)).norm() < 1e-12, "e = {e}");
        let t = ctl.step(&good_frame(10, q)).torque_cmd_up_nm;
        assert!(t[0] < 0.0, "restoring torque: {t:?}");
    }

    /// Every kind of garbage, in every field, at attitude and non-attitude ticks: no
    /// panic, always a finite command within the rate limit.
    fn garbage<T: RealField + Copy>() {
        let bad: [T; 5] =
            [T::zero() / T::zero(), T::one() / T::zero(), -T::one() / T::zero(), T::max_value().unwrap(), -T::max_value().unwrap()];
        let limit = f(reference_params::<T>().cmg.gimbal_rate_limit_rad_s) * (1.0 + 1e-6);
        let check = |cmd: ActuatorCommand<T>| {
            assert!(cmd.is_finite(), "{cmd:?}");
            assert!(cmd.gimbal_rate_cmd_rad_s.iter().all(|r| f(*r).abs() <= limit));
        };
        // From the very first frame, and after a valid start.
        for warm in [false, true] {
            let mut ctl = BaselineController::new(&reference_params::<T>()).unwrap();
            let mut tick = 0u64;
            if warm {
                for _ in 0..200 {
                    check(ctl.step(&good_frame(tick, UnitQuaternion::identity())));
                    tick += 1;
                }
            }
            for (b, x) in bad.iter().enumerate() {
                for field in 0..(4 + 3 + 3 + 2 * MAX_STRUTS + 2 * NUM_CMGS + 1) {
                    let mut fr = good_frame::<T>(tick, UnitQuaternion::identity());
                    fr.star_fresh = true;
                    let mut slots = fr
                        .star_q_inertial_from_bus
                        .iter_mut()
                        .chain(fr.omega_bus_rad_s.iter_mut())
                        .chain(fr.omega_up_rad_s.iter_mut())
                        .chain(fr.strut_length_m.iter_mut())
                        .chain(fr.strut_force_n.iter_mut())
                        .chain(fr.gimbal_angle_rad.iter_mut())
                        .chain(fr.gimbal_rate_rad_s.iter_mut())
                        .chain(core::iter::once(&mut fr.time_s));
                    if let Some(slot) = slots.nth(field) {
                        *slot = *x;
                    }
                    // Alternate attitude and non-attitude ticks.
                    for _ in 0..if (field + b) % 2 == 0 { 1 } else { 10 } {
                        fr.tick = tick;
                        check(ctl.step(&fr));
                        tick += 1;
                    }
                }
                // A whole frame of garbage.
                let mut fr = SensorFrame::<T> {
                    tick,
                    time_s: *x,
                    star_q_inertial_from_bus: [*x; 4],
                    star_fresh: true,
                    omega_bus_rad_s: [*x; 3],
                    bus_gyro_fresh: true,
                    omega_up_rad_s: [*x; 3],
                    up_gyro_fresh: true,
                    strut_length_m: [*x; MAX_STRUTS],
                    strut_force_n: [*x; MAX_STRUTS],
                    n_struts: u8::MAX,
                    struts_fresh: true,
                    gimbal_angle_rad: [*x; 4],
                    gimbal_rate_rad_s: [*x; 4],
                };
                for _ in 0..10 {
                    fr.tick = tick;
                    check(ctl.step(&fr));
                    tick += 1;
                }
            }
            // Garbage ticks too.
            for t in [u64::MAX, 0, u64::MAX - 1, 5] {
                check(ctl.step(&good_frame(t, UnitQuaternion::identity())));
            }
            let t = ctl.telemetry();
            assert!(t.invalid_gimbal_angles > 0 && t.ticks_repeated > 0);
            assert!(ctl.estimator_telemetry().star_rejected > 0 && ctl.estimator_telemetry().gyro_rejected > 0);
        }
    }

    #[test]
    fn garbage_never_panics_f64() {
        garbage::<f64>();
    }

    #[test]
    fn garbage_never_panics_f32() {
        garbage::<f32>();
    }

    #[test]
    fn new_refuses_bad_params() {
        let mut p = reference_params::<f32>();
        p.rate_hz = 333.0;
        assert_eq!(BaselineController::new(&p).err(), Some(ParamError::RateNotDivisorOfBase));
    }
}
