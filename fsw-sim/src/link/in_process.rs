//! The flight software called directly, in the plant's process.

use nalgebra::UnitQuaternion;
use vip_fsw::{ActuatorCommand, Command, CommandCounters, Reject, SensorFrame};
use vip_msgs::TelemetryMsg;

use crate::input::scenario::Scenario;
use crate::link::FswLink;
use crate::link::host::HostFsw;

/// The flight software called directly, in the plant's process.
pub struct InProcess {
    fsw: HostFsw,
    telemetry: TelemetryMsg,
}

impl InProcess {
    /// The scenario's controller.
    pub fn new(scn: &Scenario) -> anyhow::Result<Self> {
        Ok(Self { fsw: HostFsw::for_scenario(scn)?, telemetry: TelemetryMsg::default() })
    }
}

impl FswLink for InProcess {
    fn exchange(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>> {
        let (cmd, tel) = self.fsw.step(frame, target);
        self.telemetry = tel;
        Ok(cmd)
    }

    fn telemetry(&self) -> Option<&TelemetryMsg> {
        Some(&self.telemetry)
    }

    fn submit(&mut self, cmd: Command, now_tick: u64) -> anyhow::Result<Result<(), Reject>> {
        self.fsw.submit(cmd, now_tick).ok_or_else(|| anyhow::anyhow!("the baseline controller takes no commands"))
    }

    fn command_counters(&self) -> Option<CommandCounters> {
        self.fsw.command_counters()
    }
}
