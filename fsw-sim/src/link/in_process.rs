//! The flight software called directly, in the plant's process.

use nalgebra::UnitQuaternion;
use vip_fsw::{ActuatorCommand, SensorFrame};

use crate::fsw::controllers::{Controller, controller};
use crate::input::scenario::Scenario;
use crate::link::FswLink;

/// The flight software called directly, in the plant's process.
pub struct InProcess {
    fsw: Box<dyn Controller>,
    target: UnitQuaternion<f64>,
    telemetry: vip_msgs::TelemetryMsg,
}

impl InProcess {
    /// The scenario's controller.
    pub fn new(scn: &Scenario) -> anyhow::Result<Self> {
        Ok(Self {
            fsw: controller(scn.controller, &scn.config, &scn.fault_aware)?,
            target: UnitQuaternion::identity(),
            telemetry: vip_msgs::TelemetryMsg::default(),
        })
    }
}

impl FswLink for InProcess {
    fn exchange(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>> {
        if *target != self.target {
            self.target = *target;
            self.fsw.set_target(*target);
        }
        let cmd = self.fsw.step(frame);
        self.telemetry = vip_msgs::TelemetryMsg { tick: frame.tick, mode: cmd.mode as u8, ..Default::default() };
        self.fsw.telemetry(&mut self.telemetry);
        Ok(cmd)
    }

    fn telemetry(&self) -> Option<&vip_msgs::TelemetryMsg> {
        Some(&self.telemetry)
    }
}
