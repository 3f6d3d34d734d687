//! The fault-aware attitude controller: the baseline law and steering, the strut monitor
//! (FDI) every base tick, and the reconfiguration of the law when a failure is
//! confirmed.
//!
//! ```text
//!   step(frame):  frame = sensor monitor (gyros, star tracker, `gyro_fdi`): the repaired frame
//!                 FDI.step(frame, strut forces applied)  ->  confirmed decisions
//!                 new confirmation: failure set += strut, events ModeChange / AxisLost
//!                 baseline.step_shaped(frame, mode, degraded law of the failure set)
//!                 strut commands: the FDI dither on the healthy struts (if enabled)
//! ```
//!
//! CMGs: the CMG monitor ([`cmg_fdi`](crate::cmg_fdi)) steps after the law every base
//! tick with the gimbal rates sent the tick before; its findings set the steering's
//! [`CmgUsage`](crate::steering::CmgUsage) from the next tick on (no mode change).
//!
//! The failure set only grows: an isolated failure is latched by the FDI, and the law a
//! set selects is defined for any set ([`reconfig`](crate::reconfig)). The attitude law
//! runs at the attitude rate; the monitor and the event log at the base rate. Everything
//! is fixed-size: the event log holds `LOG` entries, by default
//! [`EVENT_LOG_CAPACITY`] (the oldest is overwritten and counted when telemetry does not
//! drain it in time).

use nalgebra::{RealField, Vector3};

use crate::cmg_fdi::{CmgFdi, CmgFdiParamError, CmgFdiParams};
use crate::consts::{EVENT_LOG_CAPACITY, MAX_STRUTS, NUM_CMGS};
use crate::controller::BaselineController;
use crate::estimator::{EstimateStatus, EstimatorNotice};
use crate::events::{Event, EventCode, EventLog, NO_STRUT, Severity};
use crate::fdi::{FaultKind, FdiParamError, FdiParams, StrutDecision, StrutFdi};
use crate::frame::{ActuatorCommand, Mode, SensorFrame};
use crate::gyro_fdi::{GyroFdi, GyroFdiParamError, GyroFdiParams};
use crate::params::{FswParams, ParamError};
use crate::reconfig::{HoldInputs, ReconfigError, ReconfigTable, degraded_torque};

/// Everything the fault-aware controller needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultAwareParams<T> {
    /// The attitude law, estimator and steering.
    pub base: FswParams<T>,
    /// The strut monitor's parameters (noise, windows, thresholds, dither).
    pub fdi: FdiParams<T>,
    /// The degraded law of each strut's fracture and the mechanism hold's limit.
    pub table: ReconfigTable<T>,
    /// Add the FDI's dither to the healthy struts' actuator commands.
    pub dither: bool,
    /// The attitude sensors' monitor ([`gyro_fdi`](crate::gyro_fdi)).
    pub gyro: GyroFdiParams<T>,
    /// The CMG monitor's parameters.
    pub cmg_fdi: CmgFdiParams<T>,
}

/// Why the fault-aware controller could not be built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultAwareError {
    /// The attitude law's, estimator's or steering's parameters were refused.
    Params(ParamError),
    /// The strut monitor's parameters were refused.
    Fdi(FdiParamError),
    /// The reconfiguration table was refused.
    Table(ReconfigError),
    /// The monitor, the table and the frames disagree on the strut count.
    StrutCount,
    /// The attitude sensors' monitor's parameters were refused.
    Sensors(GyroFdiParamError),
    /// The CMG monitor's parameters were refused.
    CmgFdi(CmgFdiParamError),
}

impl core::fmt::Display for FaultAwareError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Params(e) => write!(f, "attitude parameters: {e}"),
            Self::Fdi(e) => write!(f, "strut monitor: {e}"),
            Self::Table(e) => write!(f, "{e}"),
            Self::StrutCount => write!(f, "the strut monitor and the reconfiguration table disagree on the strut count"),
            Self::Sensors(e) => write!(f, "attitude sensor monitor: {e}"),
            Self::CmgFdi(e) => write!(f, "CMG monitor: {e}"),
        }
    }
}

impl core::error::Error for FaultAwareError {}

/// What the fault-aware controller reports beyond the command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultAwareTelemetry<T> {
    /// Confirmed failures by strut index (`None`: healthy or not judged).
    pub confirmed: [Option<FaultKind>; MAX_STRUTS],
    /// Tick at which each failure was confirmed.
    pub confirmed_tick: [Option<u64>; MAX_STRUTS],
    /// Lost bus attitude axes (unit, bus frame), first `n_lost_axes` used.
    pub lost_axes: [Vector3<T>; 3],
    /// Entries of `lost_axes` in use, 0 to 3.
    pub n_lost_axes: u8,
    /// Mechanisms the law holds.
    pub mechanisms_held: u8,
    /// Base ticks in [`Mode::Degraded`].
    pub degraded_ticks: u64,
}

impl<T: RealField + Copy> Default for FaultAwareTelemetry<T> {
    fn default() -> Self {
        Self {
            confirmed: [None; MAX_STRUTS],
            confirmed_tick: [None; MAX_STRUTS],
            lost_axes: [Vector3::zeros(); 3],
            n_lost_axes: 0,
            mechanisms_held: 0,
            degraded_ticks: 0,
        }
    }
}

/// The fault-aware controller, with an event log of `LOG` entries
/// ([`EVENT_LOG_CAPACITY`] unless said otherwise). See the [module docs](self).
#[derive(Debug, Clone)]
pub struct FaultAwareController<T, const LOG: usize = EVENT_LOG_CAPACITY> {
    base: BaselineController<T>,
    fdi: StrutFdi<T>,
    table: ReconfigTable<T>,
    dither: bool,
    /// The attitude sensors' monitor and frame repair.
    sensors: GyroFdi<T>,
    log: EventLog<T, LOG>,
    lengths: [Option<T>; MAX_STRUTS],
    /// Strut actuator forces commanded last tick (acting at this frame's samples), N.
    applied_n: [T; MAX_STRUTS],
    /// Integral states of the lost-axis corrections, m.
    integrals: [T; MAX_STRUTS],
    /// Attitude period, s.
    period_s: T,
    mode: Mode,
    telemetry: FaultAwareTelemetry<T>,
    /// The CMG monitor and the gimbal rates sent last tick (acting at this frame), rad/s.
    cmg: CmgFdi<T>,
    gimbal_sent: [T; NUM_CMGS],
}

fn code_value<T: RealField + Copy>(x: u8) -> T {
    nalgebra::convert(f64::from(x))
}

/// The event of an estimator notice (the table on [`EventCode`]).
fn estimator_event<T: RealField + Copy>(tick: u64, n: EstimatorNotice<T>) -> Event<T> {
    let (code, severity, values) = match n {
        EstimatorNotice::GyroRejected { reading_rad_s } => {
            (EventCode::EstimatorRejected, Severity::Warning, [code_value(1), reading_rad_s])
        }
        EstimatorNotice::StarGated { sigmas, .. } => (EventCode::EstimatorRejected, Severity::Warning, [code_value(2), sigmas]),
        EstimatorNotice::StarMalformed => (EventCode::EstimatorRejected, Severity::Warning, [code_value(3), T::zero()]),
        EstimatorNotice::Status { new, old } => {
            let severity = if new == EstimateStatus::Valid { Severity::Info } else { Severity::Warning };
            (EventCode::EstimatorStatus, severity, [code_value(new.code()), code_value(old.code())])
        }
    };
    Event::new(tick, severity, code, NO_STRUT, values)
}

impl<T: RealField + Copy, const LOG: usize> FaultAwareController<T, LOG> {
    /// A controller for validated parameters, in [`Mode::Standby`] until the first
    /// valid star-tracker sample, then [`Mode::Nominal`].
    pub fn new(params: &FaultAwareParams<T>) -> Result<Self, FaultAwareError> {
        let base = BaselineController::new(&params.base).map_err(FaultAwareError::Params)?;
        params.fdi.validate().map_err(FaultAwareError::Fdi)?;
        params.table.validate().map_err(FaultAwareError::Table)?;
        params.gyro.validate().map_err(FaultAwareError::Sensors)?;
        if params.table.n_struts != params.fdi.n_struts {
            return Err(FaultAwareError::StrutCount);
        }
        let cmg = CmgFdi::new(&params.cmg_fdi).map_err(FaultAwareError::CmgFdi)?;
        // Everything is checked: the monitor is built in the result (no fallible
        // temporary of its size on the stack, which matters on a 16 KiB target).
        Ok(Self {
            base,
            fdi: StrutFdi::new_validated(&params.fdi),
            table: params.table,
            dither: params.dither,
            sensors: GyroFdi::new(&params.gyro, &params.base),
            log: EventLog::new(),
            lengths: [None; MAX_STRUTS],
            applied_n: [T::zero(); MAX_STRUTS],
            integrals: [T::zero(); MAX_STRUTS],
            period_s: T::one() / params.base.rate_hz,
            mode: Mode::Nominal,
            telemetry: FaultAwareTelemetry::default(),
            cmg,
            gimbal_sent: [T::zero(); NUM_CMGS],
        })
    }

    /// The baseline law inside (estimator, gains, steering, counters).
    pub fn baseline(&self) -> &BaselineController<T> {
        &self.base
    }

    /// The strut monitor (its decisions, reports and counters).
    pub fn fdi(&self) -> &StrutFdi<T> {
        &self.fdi
    }

    /// The attitude sensors' monitor (what it isolated, its counters).
    pub fn sensor_monitor(&self) -> &GyroFdi<T> {
        &self.sensors
    }

    /// The CMG monitor (its findings and counters).
    pub fn cmg_fdi(&self) -> &CmgFdi<T> {
        &self.cmg
    }

    /// The event log (drain it into telemetry with [`EventLog::drain`]).
    pub fn events(&self) -> &EventLog<T, LOG> {
        &self.log
    }

    /// Drains up to `out.len()` events, oldest first; returns how many.
    pub fn drain_events(&mut self, out: &mut [Event<T>]) -> usize {
        self.log.drain(out)
    }

    /// What is confirmed and lost.
    pub fn telemetry(&self) -> &FaultAwareTelemetry<T> {
        &self.telemetry
    }

    /// Sets the target attitude `q_inertial_from_target`.
    pub fn set_target(&mut self, q: nalgebra::UnitQuaternion<T>) {
        self.base.set_target(q);
    }

    /// Takes in the FDI's new confirmations (`decisions`: this tick's).
    fn reconfigure(&mut self, tick: u64, decisions: &[StrutDecision; MAX_STRUTS]) {
        let n = usize::from(self.table.n_struts);
        let mut changed = false;
        for (i, d) in decisions.iter().enumerate().take(n) {
            let Some(kind) = d.fault() else { continue };
            let Some(slot) = self.telemetry.confirmed.get_mut(i) else { continue };
            if slot.is_some() {
                continue;
            }
            *slot = Some(kind);
            if let Some(t) = self.telemetry.confirmed_tick.get_mut(i) {
                *t = Some(tick);
            }
            changed = true;
            // A fracture that leaves a mechanism loses an axis.
            if kind == FaultKind::Fractured
                && let Some(g) = self.table.fractured.get(i).filter(|g| g.has_mechanism)
            {
                let k = usize::from(self.telemetry.n_lost_axes);
                if let Some(a) = self.telemetry.lost_axes.get_mut(k) {
                    *a = g.lost_axis;
                    self.telemetry.n_lost_axes = self.telemetry.n_lost_axes.saturating_add(1);
                }
                let strut = u8::try_from(i + 1).unwrap_or(NO_STRUT);
                self.log.push(Event::new(tick, Severity::Critical, EventCode::AxisLost, strut, [g.lost_axis.x, g.lost_axis.y]));
                self.sensors.stop_comparison();
            }
        }
        if changed && self.mode != Mode::Degraded {
            self.log.push(Event::new(
                tick,
                Severity::Critical,
                EventCode::ModeChange,
                NO_STRUT,
                [code_value(Mode::Degraded as u8), code_value(self.mode as u8)],
            ));
            self.mode = Mode::Degraded;
        }
    }

    /// One base tick. Returns the command (finite for any frame).
    pub fn step(&mut self, frame: &SensorFrame<T>) -> ActuatorCommand<T> {
        // The attitude sensors' monitor first: everything below sees the repaired frame
        // (an isolated gyro replaced by the other, an isolated star tracker not fresh).
        let repaired = self.sensors.step(frame, &mut self.log);
        let frame = &repaired;
        self.fdi.step(frame, &self.applied_n, &mut self.log);
        let decisions = self.fdi.decisions();
        self.reconfigure(frame.tick, &decisions);
        if frame.struts_fresh {
            let n = usize::from(self.table.n_struts);
            for ((slot, l), d) in self.lengths.iter_mut().zip(frame.strut_length_m.iter()).zip(decisions.iter()).take(n) {
                *slot = if l.is_finite() && *d != StrutDecision::SensorFault { Some(*l) } else { None };
            }
        }
        let fractured = self.telemetry.confirmed.map(|c| c == Some(FaultKind::Fractured));
        let (table, lengths, integrals, period_s) = (&self.table, &self.lengths, &mut self.integrals, self.period_s);
        let gains = *self.base.gains();
        let mut held = 0usize;
        let mode = if self.base.estimator().attitude().is_some() { self.mode } else { Mode::Standby };
        let mut cmd = self.base.step_shaped(frame, mode, |c| {
            if mode != Mode::Degraded {
                return c.torque_pd;
            }
            let inputs =
                HoldInputs { strut_length_m: lengths, omega_up_rad_s: c.omega_up_rad_s, omega_bus_rad_s: c.omega_bus_rad_s, period_s };
            let (t, n) = degraded_torque(table, &fractured, (&gains.kp_nm, &gains.kd_nms), &c.error, &inputs, integrals);
            held = n;
            t
        });
        for n in self.base.take_estimator_notices().into_iter().flatten() {
            self.log.push(estimator_event(frame.tick, n));
        }
        if held > 0 {
            self.telemetry.mechanisms_held = u8::try_from(held).unwrap_or(u8::MAX);
        }
        if self.mode == Mode::Degraded {
            self.telemetry.degraded_ticks = self.telemetry.degraded_ticks.saturating_add(1);
        }
        if self.dither {
            let d = self.fdi.excitation_command(frame.tick);
            for ((out, u), dec) in cmd.strut_force_cmd_n.iter_mut().zip(d.iter()).zip(decisions.iter()) {
                // A failed strut's actuator does nothing useful; leave it at zero.
                *out = if dec.fault().is_none() && u.is_finite() { *u } else { T::zero() };
            }
        }
        self.applied_n = cmd.strut_force_cmd_n;
        self.sensors.note_torque(&cmd.torque_cmd_up_nm);
        // The CMG monitor, and what it found for the next attitude tick's steering.
        let estimate = self.base.estimator().attitude().map(|q| (q, self.base.estimator().omega_bus_rad_s()));
        self.cmg.step(frame, &self.gimbal_sent, estimate, self.base.steering(), &mut self.log);
        self.base.set_cmg_usage(self.cmg.usage());
        self.gimbal_sent = cmd.gimbal_rate_cmd_rad_s;
        cmd
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    extern crate std;
    use std::string::ToString;

    #[test]
    fn error_messages_name_the_part() {
        let e = FaultAwareError::Table(ReconfigError::HoldLimit);
        assert!(e.to_string().contains("hold_torque_limit_nm"));
        let e = FaultAwareError::Params(ParamError::NotPositive { name: "rate_hz" });
        assert_eq!(e.to_string(), "attitude parameters: rate_hz: must be greater than zero");
    }

    #[test]
    fn every_error_is_a_core_error() {
        // What lets the host wrap them with `anyhow::Context`.
        fn is_error<E: core::error::Error + Copy + Send + Sync + 'static>() {}
        is_error::<FaultAwareError>();
        is_error::<ParamError>();
        is_error::<FdiParamError>();
        is_error::<ReconfigError>();
        is_error::<crate::steering::SteeringError>();
        is_error::<crate::events::DrainError>();
    }
}
