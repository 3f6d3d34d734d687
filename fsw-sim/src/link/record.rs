//! Recording as a wrapper around any [`FswLink`] ([`Recorder`]): per base tick, the
//! sensor frame the flight software received and the command it returned, as a compact
//! binary stream for the Cortex-M4F firmware (`firmware/`), which steps its `f32`
//! controller over the same frames and checks its commands against these. `fsw-sim
//! record` (`cli::firmware`) wraps the in-process fault-aware controller in `f64`.
//!
//! Every frame is rounded to `f32` before the inner link sees it (converted back to
//! `f64` exactly), so the host and the firmware step on bit-identical inputs and the
//! difference of their commands is the arithmetic alone (`f64` against `f32`). The
//! confirmed and fractured masks come from the strut health codes of the link's
//! telemetry (`vip_msgs::health`): a strut confirmed fractured or stuck stays so.
//!
//! The stream's layout is defined once, in [`vip_msgs::stream`] (header, frame and
//! reference as `#[repr(C)]` plain data), which the firmware reads through the same types.

use anyhow::Context;
use nalgebra::UnitQuaternion;
use vip_fsw::{ActuatorCommand, SensorFrame};
use vip_msgs::stream::{StreamFrame, StreamHeader, StreamRecord, StreamReference, fresh};
use vip_msgs::{TelemetryMsg, bytemuck, health};

use crate::link::FswLink;
use crate::link::timing::TimingFigures;

pub use vip_msgs::stream::{FRAME_BYTES, HEADER_BYTES, MAGIC, RECORD_BYTES, REFERENCE_BYTES, VERSION};

/// The frame as the firmware reads it: every float rounded to `f32`, the tick to `u32`.
pub fn round_frame(f: &SensorFrame<f64>) -> SensorFrame<f64> {
    let r = |x: f64| f64::from(x as f32);
    SensorFrame {
        tick: f.tick & u64::from(u32::MAX),
        time_s: r(f.time_s),
        star_q_inertial_from_bus: f.star_q_inertial_from_bus.map(r),
        omega_bus_rad_s: f.omega_bus_rad_s.map(r),
        omega_up_rad_s: f.omega_up_rad_s.map(r),
        strut_length_m: f.strut_length_m.map(r),
        strut_force_n: f.strut_force_n.map(r),
        gimbal_angle_rad: f.gimbal_angle_rad.map(r),
        gimbal_rate_rad_s: f.gimbal_rate_rad_s.map(r),
        ..*f
    }
}

/// The reference's strut masks (bit i: strut i + 1) from the telemetry's strut health
/// codes: confirmed (any isolated strut failure), and fractured.
pub fn strut_masks(tel: &TelemetryMsg) -> (u8, u8) {
    let (mut confirmed, mut fractured) = (0u8, 0u8);
    for (i, &h) in tel.strut_health.iter().enumerate().take(8) {
        let failed = [health::FRACTURED, health::STUCK, health::ACTUATOR_LOST, health::STIFFNESS_LOSS, health::DAMPING_LOSS];
        if failed.contains(&h) {
            confirmed |= StreamReference::strut_bit(i);
        }
        if h == health::FRACTURED {
            fractured |= StreamReference::strut_bit(i);
        }
    }
    (confirmed, fractured)
}

/// Appends one record: the (rounded) frame, the command and the strut masks after it
/// ([`strut_masks`]).
pub fn encode_record(out: &mut Vec<u8>, f: &SensorFrame<f64>, cmd: &ActuatorCommand<f64>, (confirmed, fractured): (u8, u8)) {
    let r = |x: f64| x as f32;
    let record = StreamRecord {
        frame: StreamFrame {
            tick: (f.tick & u64::from(u32::MAX)) as u32,
            time_s: r(f.time_s),
            fresh: fresh::flags(f.star_fresh, f.bus_gyro_fresh, f.up_gyro_fresh, f.struts_fresh),
            n_struts: f.n_struts,
            _pad: [0; 2],
            star_q_inertial_from_bus: f.star_q_inertial_from_bus.map(r),
            omega_bus_rad_s: f.omega_bus_rad_s.map(r),
            omega_up_rad_s: f.omega_up_rad_s.map(r),
            strut_length_m: f.strut_length_m.map(r),
            strut_force_n: f.strut_force_n.map(r),
            gimbal_angle_rad: f.gimbal_angle_rad.map(r),
            gimbal_rate_rad_s: f.gimbal_rate_rad_s.map(r),
        },
        reference: StreamReference {
            gimbal_rate_cmd_rad_s: cmd.gimbal_rate_cmd_rad_s,
            strut_force_cmd_n: cmd.strut_force_cmd_n.map(r),
            mode: cmd.mode as u8,
            confirmed,
            fractured,
            _pad: 0,
        },
    };
    out.extend_from_slice(bytemuck::bytes_of(&record));
}

/// `inner`, recording what passes it (the first `limit` base ticks).
pub struct Recorder<L> {
    inner: L,
    limit: u64,
    count: u32,
    records: Vec<u8>,
}

impl<L: FswLink> Recorder<L> {
    /// A recorder of the first `limit` ticks through `inner`.
    pub fn new(inner: L, limit: u64) -> Self {
        Self { inner, limit, count: 0, records: Vec::new() }
    }

    /// The stream: header and records.
    pub fn bytes(&self, n_struts: u8) -> Vec<u8> {
        let mut out = Vec::with_capacity(HEADER_BYTES + self.records.len());
        out.extend_from_slice(bytemuck::bytes_of(&StreamHeader::new(n_struts, self.count)));
        out.extend_from_slice(&self.records);
        out
    }

    /// Records so far.
    pub fn count(&self) -> u32 {
        self.count
    }
}

impl<L: FswLink> FswLink for Recorder<L> {
    fn exchange(&mut self, frame: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>> {
        if *target != UnitQuaternion::identity() {
            anyhow::bail!("record: the firmware's stream has no target changes (a slew); use a scenario without [slew]");
        }
        let rounded = round_frame(frame);
        let cmd = self.inner.exchange(&rounded, target)?;
        if frame.tick < self.limit {
            let tel = self.inner.telemetry().context("record: the link carries no telemetry (strut health)")?;
            encode_record(&mut self.records, &rounded, &cmd, strut_masks(tel));
            self.count += 1;
        }
        Ok(cmd)
    }

    fn telemetry(&self) -> Option<&TelemetryMsg> {
        self.inner.telemetry()
    }

    fn realtime_summary(&self) -> Option<TimingFigures> {
        self.inner.realtime_summary()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_has_the_documented_size_and_layout() {
        let mut f = SensorFrame::<f64> { tick: 7, time_s: 0.007, n_struts: 6, star_fresh: true, struts_fresh: true, ..Default::default() };
        f.strut_force_n[0] = 1.0 / 3.0;
        let mut cmd = ActuatorCommand::<f64>::default();
        cmd.gimbal_rate_cmd_rad_s[1] = 0.1;
        let mut tel = TelemetryMsg::default();
        tel.strut_health[0] = health::FRACTURED;
        tel.strut_health[2] = health::STUCK;
        tel.strut_health[3] = health::SUSPECT;
        assert_eq!(strut_masks(&tel), (0b101, 0b001));
        tel.strut_health[2] = health::HEALTHY;
        let mut out = Vec::new();
        encode_record(&mut out, &round_frame(&f), &cmd, strut_masks(&tel));
        assert_eq!(out.len(), RECORD_BYTES);
        assert_eq!(u32::from_le_bytes([out[0], out[1], out[2], out[3]]), 7);
        assert_eq!(out[8], 0b1001, "star tracker and struts fresh");
        assert_eq!(out[9], 6);
        // The first strut force: after q (4), rates (3 + 3) and lengths (8) f32s.
        let o = 12 + 4 * (4 + 3 + 3 + 8);
        assert_eq!(f32::from_le_bytes([out[o], out[o + 1], out[o + 2], out[o + 3]]), 1.0f32 / 3.0);
        let g = FRAME_BYTES + 8;
        assert_eq!(f64::from_le_bytes(out[g..g + 8].try_into().unwrap()), 0.1);
        assert_eq!(&out[RECORD_BYTES - 4..], &[0, 1, 1, 0], "mode standby, strut 1 confirmed and fractured");
    }
}
