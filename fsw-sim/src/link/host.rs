//! [`HostFsw`]: one flight-software tick as every link hosts it. The in-process link,
//! the node behind iceoryx2 and the benchmark's peer all call [`HostFsw::step`], so they
//! apply the target at the same point and report the same telemetry.

use nalgebra::UnitQuaternion;
use vip_fsw::{ActuatorCommand, Command, CommandCounters, Reject, SensorFrame};
use vip_msgs::TelemetryMsg;

use crate::fsw::controllers::{Controller, controller};
use crate::input::scenario::Scenario;

/// The flight software a link hosts: the controller and the target attitude it has.
pub struct HostFsw {
    fsw: Box<dyn Controller>,
    /// The last target given to the controller, `q_inertial_from_target`.
    target: UnitQuaternion<f64>,
}

impl HostFsw {
    /// Hosts `fsw` (its target: the identity until a frame says otherwise).
    pub fn new(fsw: Box<dyn Controller>) -> Self {
        Self { fsw, target: UnitQuaternion::identity() }
    }

    /// The controller `scn` names.
    pub fn for_scenario(scn: &Scenario) -> anyhow::Result<Self> {
        Ok(Self::new(controller(scn.controller, &scn.config, &scn.fault_aware)?))
    }

    /// Submits a ground command at `now_tick`: where the in-process path hands a command
    /// to the flight software (`FaultAwareController::submit`). `None` if the
    /// controller takes no commands.
    pub fn submit(&mut self, cmd: Command, now_tick: u64) -> Option<Result<(), Reject>> {
        self.fsw.submit(cmd, now_tick)
    }

    /// The controller's command counters, if it takes commands.
    pub fn command_counters(&self) -> Option<CommandCounters> {
        self.fsw.command_counters()
    }

    /// One base tick: the target (passed on only when it changed, before the step of the
    /// same tick, as the ground's command arrives), the step, and the telemetry of the
    /// tick (tick, mode, strut health, the new events).
    pub fn step(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> (ActuatorCommand<f64>, TelemetryMsg) {
        if *target != self.target {
            self.target = *target;
            self.fsw.set_target(*target);
        }
        let cmd = self.fsw.step(frame);
        let mut tel = TelemetryMsg { tick: frame.tick, mode: cmd.mode as u8, ..TelemetryMsg::default() };
        self.fsw.telemetry(&mut tel);
        (cmd, tel)
    }
}
