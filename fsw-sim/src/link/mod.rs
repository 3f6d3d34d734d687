//! The boundary between the plant and the flight software, [`FswLink`], and its
//! implementations: in-process, over iceoryx2 (`iceoryx`), over a Unix socket
//! (`bench`), recording (`record`).

pub mod bench;
pub mod iceoryx;
pub mod in_process;
pub mod messages;
pub mod record;
pub mod timing;

use nalgebra::UnitQuaternion;
use vip_fsw::{ActuatorCommand, SensorFrame};

pub use in_process::InProcess;

/// The flight software seen from the plant: per base tick, the sensor frame and the
/// ground's target attitude in, the command out. An error (a broken link) stops the
/// run; the outputs written so far are marked incomplete.
pub trait FswLink {
    /// The command for `frame` (tick `frame.tick`).
    fn exchange(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>>;

    /// The flight software's telemetry of the last exchange (mode, strut health, new
    /// events), if the link carries it.
    fn telemetry(&self) -> Option<&vip_msgs::TelemetryMsg> {
        None
    }

    /// The link's timing for `summary.json` under `"realtime"` (none by default, so the
    /// summary stays that of the single-process run).
    fn realtime_summary(&self) -> Option<timing::TimingFigures> {
        None
    }
}
