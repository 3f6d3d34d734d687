//! The fault-aware attitude controller: the baseline law and steering, the strut monitor
//! (FDI) every base tick, and the reconfiguration of the law when a failure is
//! confirmed.
//!
//! ```text
//!   submit(cmd, now_tick): form checked, queued (or refused with its reason, counted)
//!   step(frame):  a table staged by the last step activated (the tick boundary)
//!                 commands due at frame.tick executed, in submission order
//!                 frame = sensor monitor (gyros, star tracker, `gyro_fdi`): the repaired frame
//!                 FDI.step(frame, strut forces applied)  ->  confirmed decisions
//!                 new confirmation: failure set += strut, event AxisLost
//!                 mode manager (`modes`): the table of transitions, events ModeChange / SafeEntry
//!                 baseline.step_shaped(frame, mode, the law of the mode and failure set)
//!                 strut commands: the FDI dither on the healthy struts (if enabled)
//! ```
//!
//! **The law of each mode.** Standby, Nominal: the baseline PD. Degraded: the degraded
//! law of the failure set ([`reconfig`](crate::reconfig)). Safe: the same law with no
//! attitude term (`K_p = 0`, `e = 0`): rate damping on what is controllable, the
//! mechanism hold kept; when the CMG momentum `h` exceeds the mode parameters'
//! `momentum_limit_nms`, the torque's component that would grow `|h|` is removed
//! (`d|h|^2/dt = -2 h . T`, from `T = -h' - w_up x h`).
//!
//! **Commands** ([`commands`](crate::commands)) run at the start of the step of their
//! tick. An FDI reset of a strut clears its latch and what the controller built on it:
//! the failure set loses the strut, the lost axes are rebuilt from the fractures left,
//! the strut's hold integral is zeroed, the gyro comparison resumes when no mechanism
//! is left, and the mode manager takes Degraded back to Nominal if the set is empty.
//!
//! CMGs: the CMG monitor ([`cmg_fdi`](crate::cmg_fdi)) steps after the law every base
//! tick with the gimbal rates sent the tick before; its findings set the steering's
//! [`CmgUsage`](crate::steering::CmgUsage) from the next tick on (no mode change).
//!
//! The failure set grows by the FDI's latches and shrinks only by command (an FDI
//! reset); the law a set selects is defined for any set ([`reconfig`](crate::reconfig)). The attitude law
//! runs at the attitude rate; the monitor and the event log at the base rate. Everything
//! is fixed-size: the event log holds `LOG` entries, by default
//! [`EVENT_LOG_CAPACITY`] (the oldest is overwritten and counted when telemetry does not
//! drain it in time).

use nalgebra::{Quaternion, RealField, UnitQuaternion, Vector3};

use crate::cmg_fdi::{CmgFdi, CmgFdiParamError, CmgFdiParams};
use crate::commands::{Command, CommandCounters, CommandQueue, Opcode, ParamTable, Reject, TableLoad};
use crate::consts::{COMMAND_QUEUE_CAPACITY, EVENT_LOG_CAPACITY, EVENT_THROTTLE_LIMIT, EVENT_THROTTLE_WINDOW_TICKS, MAX_STRUTS, NUM_CMGS};
use crate::controller::BaselineController;
use crate::controller::PdGains;
use crate::estimator::{EstimateStatus, EstimatorNotice};
use crate::events::{Event, EventCode, EventLog, NO_STRUT, Severity};
use crate::fdi::{FaultKind, FdiParamError, FdiParams, StrutDecision, StrutFdi};
use crate::frame::{ActuatorCommand, Mode, SensorFrame};
use crate::gyro_fdi::{GyroFdi, GyroFdiParamError, GyroFdiParams};
use crate::modes::{ModeInputs, ModeManager, ModeParamError, ModeParams, ModeReject, ModeRequest, SafeCause, Transition};
use crate::params::{FswParams, ParamError};
use crate::reconfig::{HoldInputs, ReconfigError, ReconfigTable, degraded_torque};
use crate::sensor_ref::SensorRef;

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
    /// The mode manager's bounds (safe conditions, safe mode's momentum limit).
    pub modes: ModeParams<T>,
}

impl<T: RealField + Copy> FaultAwareParams<T> {
    /// The parameter table these parameters amount to (id 0, the boot table): what a
    /// table load starts from ([`commands`](crate::commands)).
    pub fn boot_table(&self) -> ParamTable<T> {
        let gains = PdGains::design(&self.base);
        ParamTable {
            id: 0,
            kp_nm: gains.kp_nm,
            kd_nms: gains.kd_nms,
            energy_threshold: self.fdi.energy_threshold,
            matched_threshold: self.fdi.matched_threshold,
            debounce_ticks: self.fdi.debounce_ticks,
            modes: self.modes,
        }
    }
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
    /// The mode manager's bounds were refused.
    Modes(ModeParamError),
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
            Self::Modes(e) => write!(f, "mode manager: {e}"),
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
    /// The mode manager's mode.
    pub mode: Mode,
    /// Why the controller is in safe mode (`None` outside it).
    pub safe_cause: Option<SafeCause>,
    /// Base ticks in [`Mode::Safe`].
    pub safe_ticks: u64,
    /// The largest error about a lost axis at the last attitude tick, rad (`2 |u . e|`).
    pub lost_axis_error_rad: T,
    /// Command counters.
    pub commands: CommandCounters,
    /// Id of the active parameter table (0: the boot table).
    pub table_id: u32,
    /// CRC-32 of the active parameter table.
    pub table_crc: u32,
    /// Events suppressed by the log's throttle, every code (per code: [`EventLog::suppressed`]).
    pub events_suppressed: u32,
    /// Critical events lost to newer critical ones in a full log.
    pub critical_events_lost: u64,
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
            mode: Mode::Standby,
            safe_cause: None,
            safe_ticks: 0,
            lost_axis_error_rad: T::zero(),
            commands: CommandCounters::default(),
            table_id: 0,
            table_crc: 0,
            events_suppressed: 0,
            critical_events_lost: 0,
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
    modes: ModeManager<T>,
    /// Base ticks each strut has been suspect in a row, and the longest of them.
    suspect_ticks: [u32; MAX_STRUTS],
    longest_suspect: u32,
    /// The failure set is not empty.
    failures: bool,
    queue: CommandQueue,
    load: TableLoad,
    /// A table checked by a commit, activated at the start of the next step.
    staged: Option<ParamTable<T>>,
    /// CMGs usable after the last CMG monitor step (in the steering, rotor spinning).
    usable_cmgs: u8,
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
        params.modes.validate().map_err(FaultAwareError::Modes)?;
        let boot = params.boot_table();
        let telemetry = FaultAwareTelemetry { table_crc: boot.crc(), ..FaultAwareTelemetry::default() };
        // Everything is checked: the monitor is built in the result (no fallible
        // temporary of its size on the stack, which matters on a 16 KiB target).
        Ok(Self {
            base,
            fdi: StrutFdi::new_validated(&params.fdi),
            table: params.table,
            dither: params.dither,
            sensors: GyroFdi::new(&params.gyro, &params.base),
            log: EventLog::with_throttle(EVENT_THROTTLE_LIMIT, EVENT_THROTTLE_WINDOW_TICKS),
            lengths: [None; MAX_STRUTS],
            applied_n: [T::zero(); MAX_STRUTS],
            integrals: [T::zero(); MAX_STRUTS],
            period_s: T::one() / params.base.rate_hz,
            modes: ModeManager::new(&params.modes),
            suspect_ticks: [0; MAX_STRUTS],
            longest_suspect: 0,
            failures: false,
            queue: CommandQueue::new(),
            load: TableLoad::default(),
            staged: None,
            usable_cmgs: u8::try_from(NUM_CMGS).unwrap_or(u8::MAX),
            telemetry,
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
        for (i, d) in decisions.iter().enumerate().take(n) {
            let Some(kind) = d.fault() else { continue };
            let Some(slot) = self.telemetry.confirmed.get_mut(i) else { continue };
            if slot.is_some() {
                continue;
            }
            *slot = Some(kind);
            self.failures = true;
            if let Some(t) = self.telemetry.confirmed_tick.get_mut(i) {
                *t = Some(tick);
            }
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
    }

    /// The mode manager (its mode, safe cause, transitions).
    pub fn modes(&self) -> &ModeManager<T> {
        &self.modes
    }

    /// The mode.
    pub fn mode(&self) -> Mode {
        self.modes.mode()
    }

    /// Commands waiting in the queue.
    pub fn commands_queued(&self) -> usize {
        self.queue.len()
    }

    /// Submits a command at `now_tick` (the tick of the last frame stepped, or of the
    /// next): its form checked ([`Command::check`]), queued to run at the start of the
    /// step of its tick. Refusals are counted, with their reason, and logged.
    pub fn submit(&mut self, cmd: Command, now_tick: u64) -> Result<(), Reject> {
        let result = match cmd.check(self.table.n_struts) {
            Ok(_) => self.queue.push(cmd, now_tick),
            Err(why) => Err(self.queue.refuse(&cmd, why)),
        };
        if let Err(why) = result {
            self.log.push(Event::new(
                now_tick,
                Severity::Warning,
                EventCode::CommandRejected,
                NO_STRUT,
                [code_value(cmd.opcode), code_value(why.code())],
            ));
        }
        self.telemetry.commands = self.queue.counters;
        result
    }

    /// What the mode manager judges by, from the state of the last step.
    fn mode_inputs(&self) -> ModeInputs<T> {
        let status = self.base.estimator().status();
        ModeInputs {
            estimate: self.base.estimator().has_estimate(),
            estimate_stale: matches!(status, EstimateStatus::StarStale | EstimateStatus::GyroStale),
            failures: self.failures,
            suspect_ticks: self.longest_suspect,
            lost_axis_error_rad: if self.telemetry.n_lost_axes > 0 { self.telemetry.lost_axis_error_rad } else { T::zero() },
            usable_cmgs: self.usable_cmgs,
        }
    }

    /// Logs a mode transition.
    #[inline(never)]
    fn log_transition(&mut self, tick: u64, t: &Transition) {
        let severity = if matches!(t.to, Mode::Degraded | Mode::Safe) { Severity::Critical } else { Severity::Info };
        self.log.push(Event::new(tick, severity, EventCode::ModeChange, NO_STRUT, [code_value(t.to as u8), code_value(t.from as u8)]));
        if let Some(cause) = t.cause {
            let measure: T = nalgebra::convert(t.measure);
            self.log.push(Event::new(tick, Severity::Critical, EventCode::SafeEntry, NO_STRUT, [code_value(cause.code()), measure]));
        }
    }

    /// Forgets strut index `i`'s latch and what was built on it (module docs).
    #[inline(never)]
    fn reset_strut(&mut self, i: usize) {
        self.fdi.reset_strut(i);
        if let Some(x) = self.suspect_ticks.get_mut(i) {
            *x = 0;
        }
        if let Some(c) = self.telemetry.confirmed.get_mut(i) {
            *c = None;
        }
        if let Some(t) = self.telemetry.confirmed_tick.get_mut(i) {
            *t = None;
        }
        if let Some(x) = self.integrals.get_mut(i) {
            *x = T::zero();
        }
        self.failures = self.telemetry.confirmed.iter().any(Option::is_some);
        // The lost axes of the fractures left.
        let n = usize::from(self.table.n_struts);
        let mut k = 0usize;
        self.telemetry.lost_axes = [Vector3::zeros(); 3];
        for (c, g) in self.telemetry.confirmed.iter().zip(self.table.fractured.iter()).take(n) {
            if *c == Some(FaultKind::Fractured)
                && g.has_mechanism
                && let Some(a) = self.telemetry.lost_axes.get_mut(k)
            {
                *a = g.lost_axis;
                k = k.saturating_add(1);
            }
        }
        self.telemetry.n_lost_axes = u8::try_from(k).unwrap_or(3);
        self.telemetry.mechanisms_held = 0;
        if k == 0 {
            self.telemetry.lost_axis_error_rad = T::zero();
            self.sensors.resume_comparison();
        }
    }

    /// Runs one command that came due at `tick`.
    #[inline(never)]
    fn execute(&mut self, cmd: &Command, tick: u64) -> Result<(), Reject> {
        let op = cmd.check(self.table.n_struts)?;
        let idx = usize::from(cmd.arg).wrapping_sub(1);
        let mode_reject = |r: ModeReject| match r {
            ModeReject::NotApplicable => Reject::NotApplicable,
            ModeReject::WrongMode => Reject::BadMode,
            ModeReject::SafeCauseActive => Reject::SafeCauseActive,
        };
        match op {
            Opcode::FdiReset => self.reset_strut(idx),
            Opcode::FdiInhibit => {
                if cmd.count == 1 {
                    // Out of judgement: whatever it latched goes with it.
                    self.reset_strut(idx);
                }
                self.fdi.inhibit_strut(idx, cmd.count == 1);
            }
            Opcode::SensorReset => match SensorRef::from_code(cmd.arg) {
                Some(SensorRef::LoadCell(i) | SensorRef::Length(i)) => self.fdi.reset_strut_sensor(usize::from(i)),
                Some(s) if self.sensors.reset_sensor(s) => {}
                _ => return Err(Reject::BadSensor),
            },
            Opcode::SensorInhibit => {
                let ok = SensorRef::from_code(cmd.arg).is_some_and(|s| self.sensors.inhibit_sensor(s, cmd.count == 1));
                if !ok {
                    return Err(Reject::BadSensor);
                }
            }
            Opcode::ModeSafe | Opcode::ExitSafe => {
                let request = match Mode::from_code(cmd.arg) {
                    Some(to) if op == Opcode::ExitSafe => ModeRequest::ExitSafe(to),
                    _ => ModeRequest::ToSafe,
                };
                let inputs = self.mode_inputs();
                if let Some(t) = self.modes.request(&inputs, request).map_err(mode_reject)? {
                    self.log_transition(tick, &t);
                }
            }
            Opcode::Dither => self.dither = cmd.count == 1,
            Opcode::Target => {
                let [w, x, y, z] = cmd.target_wxyz().map(|v| nalgebra::convert::<f64, T>(f64::from(v)));
                self.base.set_target(UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)));
            }
            Opcode::TableBegin => self.load.begin(cmd.words[0]),
            Opcode::TableWrite => self.load.write(cmd)?,
            Opcode::TableCommit => {
                let t = self.load.commit::<T>(cmd.words[0])?;
                // The FDI's own checks too, so that activation cannot fail.
                let p = FdiParams {
                    energy_threshold: t.energy_threshold,
                    matched_threshold: t.matched_threshold,
                    debounce_ticks: t.debounce_ticks,
                    ..*self.fdi.params()
                };
                p.validate().map_err(|_| Reject::TableInvalid)?;
                self.staged = Some(t);
            }
        }
        Ok(())
    }

    /// The start of a step: the staged table, then the commands due at `tick`.
    #[inline(never)]
    fn services(&mut self, tick: u64) {
        if let Some(t) = self.staged.take() {
            self.base.set_gains(PdGains { kp_nm: t.kp_nm, kd_nms: t.kd_nms });
            // Checked at the commit: cannot be refused here.
            let _ = self.fdi.set_thresholds(t.energy_threshold, t.matched_threshold, t.debounce_ticks);
            self.modes.set_params(&t.modes);
            let crc = t.crc();
            self.telemetry.table_id = t.id;
            self.telemetry.table_crc = crc;
            let id: T = nalgebra::convert(f64::from(t.id));
            let crc_lo: T = nalgebra::convert(f64::from(crc & 0xffff));
            self.log.push(Event::new(tick, Severity::Info, EventCode::TableActivated, NO_STRUT, [id, crc_lo]));
        }
        for _ in 0..COMMAND_QUEUE_CAPACITY {
            let Some(cmd) = self.queue.pop_due(tick) else { break };
            match self.execute(&cmd, tick) {
                Ok(()) => {
                    self.queue.counters.executed = self.queue.counters.executed.saturating_add(1);
                    self.log.push(Event::new(
                        tick,
                        Severity::Info,
                        EventCode::CommandExecuted,
                        NO_STRUT,
                        [code_value(cmd.opcode), code_value(cmd.arg)],
                    ));
                }
                Err(why) => {
                    self.queue.refuse(&cmd, why);
                    self.log.push(Event::new(
                        tick,
                        Severity::Warning,
                        EventCode::CommandRejected,
                        NO_STRUT,
                        [code_value(cmd.opcode), code_value(why.code())],
                    ));
                }
            }
        }
        self.telemetry.commands = self.queue.counters;
    }

    /// One base tick. Returns the command (finite for any frame).
    pub fn step(&mut self, frame: &SensorFrame<T>) -> ActuatorCommand<T> {
        if self.staged.is_some() || !self.queue.is_empty() {
            self.services(frame.tick);
        }
        // The attitude sensors' monitor first: everything below sees the repaired frame
        // (an isolated gyro replaced by the other, an isolated star tracker not fresh).
        let repaired = self.sensors.step(frame, &mut self.log);
        let frame = &repaired;
        self.fdi.step(frame, &self.applied_n, &mut self.log);
        let decisions = self.fdi.decisions();
        self.reconfigure(frame.tick, &decisions);
        let mut longest = 0u32;
        for (run, d) in self.suspect_ticks.iter_mut().zip(decisions.iter()) {
            *run = if *d == StrutDecision::Suspect { run.saturating_add(1) } else { 0 };
            longest = longest.max(*run);
        }
        self.longest_suspect = longest;
        let inputs = self.mode_inputs();
        if let Some(t) = self.modes.step(&inputs) {
            self.log_transition(frame.tick, &t);
        }
        let mode = self.modes.mode();
        if frame.struts_fresh {
            let n = usize::from(self.table.n_struts);
            for ((slot, l), d) in self.lengths.iter_mut().zip(frame.strut_length_m.iter()).zip(decisions.iter()).take(n) {
                *slot = if l.is_finite() && *d != StrutDecision::SensorFault { Some(*l) } else { None };
            }
        }
        // Safe mode's momentum limit needs the cluster's momentum (only then computed).
        let momentum = if mode == Mode::Safe && frame.gimbal_angle_rad.iter().all(|x| x.is_finite()) {
            let st = self.base.steering();
            Some(st.momentum_from_spin_axes_used(&st.spin_axes(&frame.gimbal_angle_rad), &self.cmg.usage()))
        } else {
            None
        };
        let momentum_limit = self.modes.params().momentum_limit_nms;
        let fractured = self.telemetry.confirmed.map(|c| c == Some(FaultKind::Fractured));
        let (lost_axes, n_lost) = (self.telemetry.lost_axes, usize::from(self.telemetry.n_lost_axes));
        let (table, lengths, integrals, period_s) = (&self.table, &self.lengths, &mut self.integrals, self.period_s);
        let gains = *self.base.gains();
        let mut held = 0usize;
        let mut lost_error = None;
        let law_mode = if mode == Mode::Safe {
            Mode::Safe
        } else if self.base.estimator().attitude().is_some() {
            mode
        } else {
            Mode::Standby
        };
        let mut cmd = self.base.step_shaped(frame, law_mode, |c| {
            if n_lost > 0 {
                let two: T = nalgebra::convert(2.0);
                lost_error = Some(lost_axes.iter().take(n_lost).fold(T::zero(), |m, u| m.max(two * u.dot(&c.error).abs())));
            }
            if !matches!(law_mode, Mode::Degraded | Mode::Safe) {
                return c.torque_pd;
            }
            let inputs =
                HoldInputs { strut_length_m: lengths, omega_up_rad_s: c.omega_up_rad_s, omega_bus_rad_s: c.omega_bus_rad_s, period_s };
            if law_mode == Mode::Degraded {
                let (t, n) = degraded_torque(table, &fractured, (&gains.kp_nm, &gains.kd_nms), &c.error, &inputs, integrals);
                held = n;
                return t;
            }
            // Safe: rate damping with the law that is left, no attitude term.
            let zero = Vector3::zeros();
            let (mut t, n) = degraded_torque(table, &fractured, (&zero, &gains.kd_nms), &zero, &inputs, integrals);
            held = n;
            if let Some(h) = momentum {
                let hh = h.norm_squared();
                if h.norm() > momentum_limit && h.dot(&t) < T::zero() && hh > T::zero() {
                    t -= h * (h.dot(&t) / hh);
                }
            }
            t
        });
        if mode == Mode::Safe {
            cmd.mode = Mode::Safe;
        }
        for n in self.base.take_estimator_notices().into_iter().flatten() {
            self.log.push(estimator_event(frame.tick, n));
        }
        if let Some(e) = lost_error {
            self.telemetry.lost_axis_error_rad = e;
        }
        if held > 0 {
            self.telemetry.mechanisms_held = u8::try_from(held).unwrap_or(u8::MAX);
        }
        let t = &mut self.telemetry;
        match mode {
            Mode::Degraded => t.degraded_ticks = t.degraded_ticks.saturating_add(1),
            Mode::Safe => t.safe_ticks = t.safe_ticks.saturating_add(1),
            _ => {}
        }
        t.mode = mode;
        t.safe_cause = self.modes.safe_cause();
        t.events_suppressed = self.log.suppressed_total();
        t.critical_events_lost = self.log.critical_lost();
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
        let usage = self.cmg.usage();
        let usable = usage.usable.iter().zip(usage.momentum_scale.iter()).filter(|(u, s)| **u && **s > T::zero()).count();
        self.usable_cmgs = u8::try_from(usable).unwrap_or(u8::MAX);
        self.base.set_cmg_usage(usage);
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
