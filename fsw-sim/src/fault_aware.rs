//! The fault-aware controller of `vip-fsw` in the host simulator: built from the
//! configuration and the scenario's `[fault_aware]` settings, its strut health and
//! event log turned into the link's telemetry messages.

use nalgebra::UnitQuaternion;
use vip_fsw::events::Event;
use vip_fsw::{ActuatorCommand, FaultAwareController, SensorFrame, StrutDecision};
use vip_model::VipConfig;
use vip_msgs::{EVENT_CAPACITY, EventEntry, TelemetryMsg, health};

use crate::fault_params::fault_aware_params;
use crate::scenario::FaultAwareSettings;
use crate::sim::Controller;

/// Entries of the controller's event log (a tick produces at most a few; telemetry
/// drains up to [`EVENT_CAPACITY`] a tick).
pub const EVENT_LOG_CAPACITY: usize = 64;

/// The host's fault-aware controller.
pub struct HostFaultAware {
    fsw: FaultAwareController<f64, EVENT_LOG_CAPACITY>,
}

impl HostFaultAware {
    /// The controller for `cfg` with `settings`.
    pub fn new(cfg: &VipConfig, settings: &FaultAwareSettings) -> anyhow::Result<Self> {
        let params = fault_aware_params::<f64>(cfg, settings.dither_n)?;
        Ok(Self { fsw: FaultAwareController::new(&params).map_err(|e| anyhow::anyhow!("fault-aware flight software: {e}"))? })
    }

    /// The controller.
    pub fn inner(&self) -> &FaultAwareController<f64, EVENT_LOG_CAPACITY> {
        &self.fsw
    }
}

/// An event of the log as the link carries it.
pub fn event_entry(e: &Event<f64>) -> EventEntry {
    EventEntry { tick: e.tick, values: e.values, code: u16::from(e.code.code()), severity: e.severity as u8, strut: e.strut, _pad: [0; 4] }
}

/// The strut health code of a decision.
pub fn health_code(d: StrutDecision) -> u8 {
    match d {
        StrutDecision::Healthy | StrutDecision::SensorFault => health::HEALTHY,
        StrutDecision::Suspect => health::SUSPECT,
        StrutDecision::Fractured => health::FRACTURED,
        StrutDecision::Stuck => health::STUCK,
    }
}

impl Controller for HostFaultAware {
    fn set_target(&mut self, q_inertial_from_target: UnitQuaternion<f64>) {
        self.fsw.set_target(q_inertial_from_target);
    }

    fn step(&mut self, frame: &SensorFrame<f64>) -> ActuatorCommand<f64> {
        self.fsw.step(frame)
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
