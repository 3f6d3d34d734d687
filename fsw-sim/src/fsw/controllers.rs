//! The flight software as the host runs it: the [`Controller`] trait over the
//! controllers of `vip-fsw`, the factory for the one a scenario names, and the
//! fault-aware controller's strut health and event log turned into the link's telemetry
//! (`vip_msgs::TelemetryMsg`). Every link hosts a controller through
//! `link::host::HostFsw`.

use anyhow::Context;
use nalgebra::UnitQuaternion;
use vip_fsw::events::Event;
use vip_fsw::{ActuatorCommand, BaselineController, Command, CommandCounters, FaultAwareController, Reject, SensorFrame, StrutDecision};
use vip_model::VipConfig;
use vip_msgs::{EVENT_CAPACITY, EventEntry, TelemetryMsg, health};

use crate::fsw::fault_params::fault_aware_params;
use crate::fsw::fsw_params::fsw_params;
use crate::input::scenario::{ControllerKind, FaultAwareSettings};

/// The flight software as the host runs it: one controller of `vip-fsw`.
pub trait Controller {
    /// Sets the target attitude `q_inertial_from_target`.
    fn set_target(&mut self, q_inertial_from_target: UnitQuaternion<f64>);
    /// One base tick.
    fn step(&mut self, frame: &SensorFrame<f64>) -> ActuatorCommand<f64>;
    /// Fills strut health and the events of the last step into `out` (the caller has
    /// set tick and mode). The default: every strut healthy, no events (the baseline).
    fn telemetry(&mut self, out: &mut TelemetryMsg) {
        let _ = out;
    }
    /// Submits a ground command at `now_tick` (`vip_fsw::commands`): `None` if this
    /// controller takes no commands (the baseline).
    fn submit(&mut self, cmd: Command, now_tick: u64) -> Option<Result<(), Reject>> {
        let _ = (cmd, now_tick);
        None
    }
    /// The command counters, if the controller takes commands.
    fn command_counters(&self) -> Option<CommandCounters> {
        None
    }
}

impl Controller for BaselineController<f64> {
    fn set_target(&mut self, q_inertial_from_target: UnitQuaternion<f64>) {
        BaselineController::set_target(self, q_inertial_from_target);
    }

    fn step(&mut self, frame: &SensorFrame<f64>) -> ActuatorCommand<f64> {
        BaselineController::step(self, frame)
    }
}

/// The controller a scenario names (its `controller` key): a new controller is one
/// arm here.
pub fn controller(kind: ControllerKind, cfg: &VipConfig, settings: &FaultAwareSettings) -> anyhow::Result<Box<dyn Controller>> {
    Ok(match kind {
        ControllerKind::Baseline => Box::new(BaselineController::new(&fsw_params::<f64>(cfg)).context("flight software parameters")?),
        ControllerKind::FaultAware => Box::new(HostFaultAware::new(cfg, settings)?),
    })
}

/// The host's fault-aware controller, with the onboard build's event-log capacity
/// (`vip_fsw::consts::EVENT_LOG_CAPACITY`), so the host drains what the target would.
pub struct HostFaultAware {
    fsw: FaultAwareController<f64>,
}

impl HostFaultAware {
    /// The controller inside.
    pub fn controller(&self) -> &FaultAwareController<f64> {
        &self.fsw
    }

    /// The controller for `cfg` with `settings`.
    pub fn new(cfg: &VipConfig, settings: &FaultAwareSettings) -> anyhow::Result<Self> {
        let mut params = fault_aware_params::<f64>(cfg, settings.dither_n)?;
        if !settings.sensor_noise {
            params.fdi.isolation.flatline_force_ticks = 0;
            params.fdi.isolation.flatline_length_ticks = 0;
        }
        Ok(Self { fsw: FaultAwareController::new(&params).context("fault-aware flight software")? })
    }
}

/// An event of the log as the link carries it.
pub fn event_entry(e: &Event<f64>) -> EventEntry {
    EventEntry { tick: e.tick, values: e.values, code: u16::from(e.code.code()), severity: e.severity as u8, strut: e.strut, _pad: [0; 4] }
}

/// The strut health code of a decision.
pub fn health_code(d: StrutDecision) -> u8 {
    match d {
        StrutDecision::Healthy => health::HEALTHY,
        StrutDecision::SensorFault => health::SENSOR_FAULT,
        StrutDecision::Suspect => health::SUSPECT,
        StrutDecision::Fractured => health::FRACTURED,
        StrutDecision::Stuck => health::STUCK,
        StrutDecision::ActuatorLost => health::ACTUATOR_LOST,
        StrutDecision::StiffnessLoss => health::STIFFNESS_LOSS,
        StrutDecision::DampingLoss => health::DAMPING_LOSS,
    }
}

impl Controller for HostFaultAware {
    fn set_target(&mut self, q_inertial_from_target: UnitQuaternion<f64>) {
        self.fsw.set_target(q_inertial_from_target);
    }

    fn step(&mut self, frame: &SensorFrame<f64>) -> ActuatorCommand<f64> {
        self.fsw.step(frame)
    }

    fn submit(&mut self, cmd: Command, now_tick: u64) -> Option<Result<(), Reject>> {
        Some(self.fsw.submit(cmd, now_tick))
    }

    fn command_counters(&self) -> Option<CommandCounters> {
        Some(self.fsw.telemetry().commands)
    }

    fn telemetry(&mut self, out: &mut TelemetryMsg) {
        for (slot, d) in out.strut_health.iter_mut().zip(self.fsw.fdi().decisions()) {
            *slot = health_code(d);
        }
        let mut buf = [Event::blank(); EVENT_CAPACITY];
        let n = self.fsw.drain_events(&mut buf);
        for e in buf.iter().take(n) {
            let _ = out.push_event(event_entry(e));
        }
    }
}
