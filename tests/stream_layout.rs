//! Regression test of the recorded stream's layout (`vip_msgs::stream`): a stream that
//! `fsw-sim record` writes is, byte for byte, one `StreamHeader` and `count`
//! `StreamRecord`s, and encoding a record through those types (`encode_record` below,
//! the code for the recorder to share the types with the firmware's reader) gives the
//! recorder's bytes. The firmware reads the streams through the same types
//! (`firmware/src/stream.rs`, checked by `firmware/run`).
//!
//! Each record of a recorded run (strut 1 fractured at 1.0 s, so the confirmation masks
//! are set from tick 1010) is decoded into the flight software's frame and command
//! (`f32` to `f64` is exact), encoded again by `encode_record` here and by
//! `fsw_sim::link::record::encode_record`, and both must equal the file's bytes.

use std::path::PathBuf;

use vip_fsw::{ActuatorCommand, FaultKind, Mode, SensorFrame};
use vip_msgs::bytemuck;
use vip_msgs::stream::{FRAME_BYTES, HEADER_BYTES, RECORD_BYTES, StreamFrame, StreamHeader, StreamRecord, StreamReference, fresh};

/// One record through the shared types: the rounded frame `f`, the command `cmd` and the
/// confirmations after the step.
fn encode_record(out: &mut Vec<u8>, f: &SensorFrame<f64>, cmd: &ActuatorCommand<f64>, confirmed: &[Option<FaultKind>]) {
    let (mut mask, mut fractured) = (0u8, 0u8);
    for (i, c) in confirmed.iter().enumerate().take(8) {
        if let Some(kind) = c {
            mask |= StreamReference::strut_bit(i);
            if *kind == FaultKind::Fractured {
                fractured |= StreamReference::strut_bit(i);
            }
        }
    }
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
            confirmed: mask,
            fractured,
            _pad: 0,
        },
    };
    out.extend_from_slice(bytemuck::bytes_of(&record));
}

/// The frame, command and confirmations a record holds.
fn decode(rec: &StreamRecord) -> (SensorFrame<f64>, ActuatorCommand<f64>, [Option<FaultKind>; 8]) {
    let s = &rec.frame;
    let w = |x: f32| f64::from(x);
    let frame = SensorFrame::<f64> {
        tick: u64::from(s.tick),
        time_s: w(s.time_s),
        star_q_inertial_from_bus: s.star_q_inertial_from_bus.map(w),
        star_fresh: s.is_fresh(fresh::STAR),
        omega_bus_rad_s: s.omega_bus_rad_s.map(w),
        bus_gyro_fresh: s.is_fresh(fresh::BUS_GYRO),
        omega_up_rad_s: s.omega_up_rad_s.map(w),
        up_gyro_fresh: s.is_fresh(fresh::UP_GYRO),
        strut_length_m: s.strut_length_m.map(w),
        strut_force_n: s.strut_force_n.map(w),
        n_struts: s.n_struts,
        struts_fresh: s.is_fresh(fresh::STRUTS),
        gimbal_angle_rad: s.gimbal_angle_rad.map(w),
        gimbal_rate_rad_s: s.gimbal_rate_rad_s.map(w),
    };
    let reference = rec.reference;
    let cmd = ActuatorCommand::<f64> {
        gimbal_rate_cmd_rad_s: reference.gimbal_rate_cmd_rad_s,
        strut_force_cmd_n: reference.strut_force_cmd_n.map(w),
        mode: Mode::from_code(reference.mode).expect("a mode code"),
        ..ActuatorCommand::default()
    };
    let confirmed = core::array::from_fn(|i| {
        let bit = StreamReference::strut_bit(i);
        (reference.confirmed & bit != 0).then_some(if reference.fractured & bit != 0 { FaultKind::Fractured } else { FaultKind::Stuck })
    });
    (frame, cmd, confirmed)
}

#[test]
fn a_recorded_stream_is_the_shared_types_byte_for_byte() {
    const TICKS: u64 = 1100;
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let out = std::env::temp_dir().join(format!("vip-stream-layout-{}.bin", std::process::id()));
    fsw_sim::cli::firmware::record(&fsw_sim::cli::firmware::RecordArgs {
        scenario: root.join("firmware/streams/fractured-strut-1.toml"),
        ticks: Some(TICKS),
        out: out.clone(),
    })
    .expect("records");
    let bytes = std::fs::read(&out).expect("reads the stream");
    let _ = std::fs::remove_file(&out);

    let header: StreamHeader = bytemuck::pod_read_unaligned(&bytes[..HEADER_BYTES]);
    assert_eq!(header.check(), Ok(()));
    assert_eq!(header, StreamHeader::new(6, TICKS as u32));
    assert_eq!(bytemuck::bytes_of(&StreamHeader::new(header.n_struts, header.count)), &bytes[..HEADER_BYTES]);
    assert_eq!(bytes.len(), HEADER_BYTES + TICKS as usize * RECORD_BYTES);

    let mut fractured_seen = false;
    for (k, chunk) in bytes[HEADER_BYTES..].chunks_exact(RECORD_BYTES).enumerate() {
        let rec: StreamRecord = bytemuck::pod_read_unaligned(chunk);
        assert_eq!(u64::from(rec.frame.tick), k as u64);
        let (frame, cmd, confirmed) = decode(&rec);
        fractured_seen |= rec.reference.fractured != 0;
        let mut ours = Vec::new();
        encode_record(&mut ours, &frame, &cmd, &confirmed);
        assert_eq!(ours, chunk, "record {k}: the shared types' bytes");
        let mut host = Vec::new();
        fsw_sim::link::record::encode_record(&mut host, &frame, &cmd, (rec.reference.confirmed, rec.reference.fractured));
        assert_eq!(host, chunk, "record {k}: the recorder's bytes");
    }
    assert!(fractured_seen, "the confirmation masks were exercised");
    assert_eq!(FRAME_BYTES, fsw_sim::link::record::FRAME_BYTES);
    assert_eq!(RECORD_BYTES, fsw_sim::link::record::RECORD_BYTES);
}
