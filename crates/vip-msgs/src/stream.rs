//! The recorded stream of base ticks: what `fsw-sim record` writes from a closed-loop
//! run of the host's `f64` flight software and the Cortex-M4F firmware (`firmware/`)
//! reads back, one record at a time, to step its `f32` controller on the same frames and
//! compare its commands with the host's. Defined once here, as plain data, so the
//! writer and the reader share one layout.
//!
//! A file is a [`StreamHeader`] then `count` [`StreamRecord`]s, each a [`StreamFrame`]
//! (the sensor frame, rounded to `f32`) and a [`StreamReference`] (the host's command
//! and confirmations after the step). Little endian, no padding anywhere, every field at
//! its offset of the table below (checked at compile time):
//!
//! ```text
//! header    (16 bytes): magic "VIPS", version u16 (1), n_struts u8, 0 u8,
//!                       count u32, frame_bytes u16 (148), reference_bytes u16 (68)
//! frame    (148 bytes): tick u32, time_s f32, fresh flags u8 (bit 0 star tracker,
//!                       1 bus gyro, 2 up gyro, 3 struts), n_struts u8, 0 u16,
//!                       then f32: star q [4] (w, x, y, z), bus rate [3], up rate [3],
//!                       strut length [8], strut force [8], gimbal angle [4], gimbal rate [4]
//! reference (68 bytes): gimbal-rate command f64 [4], strut-force command f32 [8],
//!                       mode u8, confirmed-struts mask u8 (bit i: strut i + 1, after this
//!                       tick's step), fractured mask u8 (of the confirmed), 0 u8
//! ```
//!
//! With the `bytemuck` feature every type is `Pod`: `bytemuck::bytes_of(&record)` is
//! the record's bytes in the file and `bytemuck::bytes_of_mut(&mut record)` the buffer a
//! reader fills. Those byte views are the file's little-endian layout on a
//! little-endian target (the host and the Cortex-M4F); the crate refuses to build them
//! for a big-endian one.
//!
//! The conversions from and to the flight software's `SensorFrame` and
//! `ActuatorCommand` live at the two ends (this crate does not depend on `vip-fsw`):
//! each end copies the fields in the order above, rounding to `f32` where the frame
//! says `f32`, the tick to its low 32 bits, and builds the flags with [`fresh::flags`].

#[cfg(all(feature = "bytemuck", target_endian = "big"))]
compile_error!("vip_msgs::stream's byte views are the little-endian file layout: a big-endian target needs a byte-swapping reader");

use core::fmt;
use core::mem::{offset_of, size_of};

use crate::{MAX_STRUTS, NUM_CMGS};

/// The file's first four bytes.
pub const MAGIC: [u8; 4] = *b"VIPS";
/// The format version ([`StreamHeader::version`]); a reader refuses any other.
pub const VERSION: u16 = 1;
/// Bytes of a [`StreamHeader`].
pub const HEADER_BYTES: usize = 16;
/// Bytes of a [`StreamFrame`].
pub const FRAME_BYTES: usize = 148;
/// Bytes of a [`StreamReference`].
pub const REFERENCE_BYTES: usize = 68;
/// Bytes of a [`StreamRecord`] (frame then reference).
pub const RECORD_BYTES: usize = FRAME_BYTES + REFERENCE_BYTES;

/// [`StreamFrame::fresh`] bits: which sensors produced a fresh sample this tick.
pub mod fresh {
    /// Star tracker.
    pub const STAR: u8 = 1 << 0;
    /// Bus gyro.
    pub const BUS_GYRO: u8 = 1 << 1;
    /// Up-platform gyro.
    pub const UP_GYRO: u8 = 1 << 2;
    /// Strut length encoders and load cells.
    pub const STRUTS: u8 = 1 << 3;

    /// The flags of a frame's four freshness booleans.
    pub const fn flags(star: bool, bus_gyro: bool, up_gyro: bool, struts: bool) -> u8 {
        (if star { STAR } else { 0 })
            | (if bus_gyro { BUS_GYRO } else { 0 })
            | (if up_gyro { UP_GYRO } else { 0 })
            | (if struts { STRUTS } else { 0 })
    }
}

/// The file header.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[repr(C)]
pub struct StreamHeader {
    /// [`MAGIC`].
    pub magic: [u8; 4],
    /// [`VERSION`].
    pub version: u16,
    /// Struts of the recorded platform.
    pub n_struts: u8,
    /// Padding, 0.
    pub _pad: u8,
    /// Records that follow the header.
    pub count: u32,
    /// [`FRAME_BYTES`], as the writer knew it.
    pub frame_bytes: u16,
    /// [`REFERENCE_BYTES`], as the writer knew it.
    pub reference_bytes: u16,
}

/// Why a [`StreamHeader`] was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StreamHeaderError {
    /// The file does not start with [`MAGIC`].
    Magic,
    /// A version other than [`VERSION`].
    Version {
        /// The version the file gives.
        found: u16,
    },
    /// Frame or reference sizes other than [`FRAME_BYTES`] and [`REFERENCE_BYTES`].
    RecordSize {
        /// The frame size the file gives, bytes.
        frame_bytes: u16,
        /// The reference size the file gives, bytes.
        reference_bytes: u16,
    },
}

impl fmt::Display for StreamHeaderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Magic => write!(f, "not a recorded stream (the magic bytes are not \"VIPS\")"),
            Self::Version { found } => write!(f, "stream format version {found}, expected {VERSION}"),
            Self::RecordSize { frame_bytes, reference_bytes } => {
                write!(f, "records of {frame_bytes} + {reference_bytes} bytes, expected {FRAME_BYTES} + {REFERENCE_BYTES}")
            }
        }
    }
}

impl core::error::Error for StreamHeaderError {}

// The sizes written into a header, as `u16` (both fit, checked below).
const FRAME_BYTES_U16: u16 = 148;
const REFERENCE_BYTES_U16: u16 = 68;

impl StreamHeader {
    /// The header of a stream of `count` records of a platform of `n_struts` struts.
    pub const fn new(n_struts: u8, count: u32) -> Self {
        Self {
            magic: MAGIC,
            version: VERSION,
            n_struts,
            _pad: 0,
            count,
            frame_bytes: FRAME_BYTES_U16,
            reference_bytes: REFERENCE_BYTES_U16,
        }
    }

    /// Checks the magic, the version and the record sizes.
    pub fn check(&self) -> Result<(), StreamHeaderError> {
        if self.magic != MAGIC {
            Err(StreamHeaderError::Magic)
        } else if self.version != VERSION {
            Err(StreamHeaderError::Version { found: self.version })
        } else if self.frame_bytes != FRAME_BYTES_U16 || self.reference_bytes != REFERENCE_BYTES_U16 {
            Err(StreamHeaderError::RecordSize { frame_bytes: self.frame_bytes, reference_bytes: self.reference_bytes })
        } else {
            Ok(())
        }
    }
}

/// The sensor frame of one base tick as the flight software received it, in `f32`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[repr(C)]
pub struct StreamFrame {
    /// Base tick, its low 32 bits.
    pub tick: u32,
    /// Time of the samples, s.
    pub time_s: f32,
    /// [`fresh`] bits.
    pub fresh: u8,
    /// Struts in use.
    pub n_struts: u8,
    /// Padding, 0.
    pub _pad: [u8; 2],
    /// Star tracker `q_inertial_from_bus`, `[w, x, y, z]`.
    pub star_q_inertial_from_bus: [f32; 4],
    /// Bus gyro, bus frame, rad/s.
    pub omega_bus_rad_s: [f32; 3],
    /// Up-platform gyro, up frame, rad/s.
    pub omega_up_rad_s: [f32; 3],
    /// Strut length encoders, m, by strut index.
    pub strut_length_m: [f32; MAX_STRUTS],
    /// Strut load cells, N (tension positive), by strut index.
    pub strut_force_n: [f32; MAX_STRUTS],
    /// Gimbal angle encoders, rad.
    pub gimbal_angle_rad: [f32; NUM_CMGS],
    /// Gimbal rate sensors, rad/s.
    pub gimbal_rate_rad_s: [f32; NUM_CMGS],
}

impl StreamFrame {
    /// True if every bit of `flag` (a [`fresh`] constant) is set.
    pub const fn is_fresh(&self, flag: u8) -> bool {
        self.fresh & flag == flag
    }
}

/// What the host's `f64` flight software answered to the frame, and what it had
/// confirmed after the step.
///
/// `repr(C, packed(4))`: the record's frame is 148 bytes, so the `f64`s of the reference
/// that follows sit at 4 mod 8 in the file, and a naturally aligned struct would be 72
/// bytes. Packed to 4 it is 68 bytes at offset 148 of [`StreamRecord`], as the format
/// says. Its fields cannot be borrowed (`&reference.gimbal_rate_cmd_rad_s` does not
/// compile); copy them out (`let g = reference.gimbal_rate_cmd_rad_s;`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[repr(C, packed(4))]
pub struct StreamReference {
    /// Gimbal-rate command, rad/s, `f64` as the host computed it.
    pub gimbal_rate_cmd_rad_s: [f64; NUM_CMGS],
    /// Strut actuator force command, N, by strut index, rounded to `f32`.
    pub strut_force_cmd_n: [f32; MAX_STRUTS],
    /// The command's mode (the flight software's `Mode` as a number).
    pub mode: u8,
    /// Struts confirmed failed after this tick's step: bit `i` is strut `i + 1`.
    pub confirmed: u8,
    /// Of the confirmed struts, the fractured ones (same bits).
    pub fractured: u8,
    /// Padding, 0.
    pub _pad: u8,
}

impl StreamReference {
    /// Mask bit of strut index `i` (0-based) in `confirmed` and `fractured`; 0 beyond
    /// eight struts.
    pub const fn strut_bit(i: usize) -> u8 {
        if i < 8 { 1 << i } else { 0 }
    }
}

/// One record: the frame and the host's answer to it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[repr(C)]
pub struct StreamRecord {
    /// The sensor frame.
    pub frame: StreamFrame,
    /// The host's command and confirmations.
    pub reference: StreamReference,
}

// The layout of the module docs, checked at compile time.
const _: () = {
    assert!(size_of::<StreamHeader>() == HEADER_BYTES);
    assert!(size_of::<StreamFrame>() == FRAME_BYTES);
    assert!(size_of::<StreamReference>() == REFERENCE_BYTES);
    assert!(size_of::<StreamRecord>() == RECORD_BYTES);
    assert!(FRAME_BYTES_U16 as usize == FRAME_BYTES && REFERENCE_BYTES_U16 as usize == REFERENCE_BYTES);
    assert!(offset_of!(StreamHeader, version) == 4);
    assert!(offset_of!(StreamHeader, n_struts) == 6);
    assert!(offset_of!(StreamHeader, count) == 8);
    assert!(offset_of!(StreamHeader, frame_bytes) == 12);
    assert!(offset_of!(StreamHeader, reference_bytes) == 14);
    assert!(offset_of!(StreamFrame, time_s) == 4);
    assert!(offset_of!(StreamFrame, fresh) == 8);
    assert!(offset_of!(StreamFrame, n_struts) == 9);
    assert!(offset_of!(StreamFrame, star_q_inertial_from_bus) == 12);
    assert!(offset_of!(StreamFrame, omega_bus_rad_s) == 12 + 4 * 4);
    assert!(offset_of!(StreamFrame, omega_up_rad_s) == 12 + 4 * 7);
    assert!(offset_of!(StreamFrame, strut_length_m) == 12 + 4 * 10);
    assert!(offset_of!(StreamFrame, strut_force_n) == 12 + 4 * 18);
    assert!(offset_of!(StreamFrame, gimbal_angle_rad) == 12 + 4 * 26);
    assert!(offset_of!(StreamFrame, gimbal_rate_rad_s) == 12 + 4 * 30);
    assert!(offset_of!(StreamReference, strut_force_cmd_n) == 32);
    assert!(offset_of!(StreamReference, mode) == 64);
    assert!(offset_of!(StreamReference, confirmed) == 65);
    assert!(offset_of!(StreamReference, fractured) == 66);
    assert!(offset_of!(StreamRecord, reference) == FRAME_BYTES);
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trip_and_refusals() {
        let h = StreamHeader::new(6, 2001);
        assert_eq!(h.check(), Ok(()));
        assert_eq!(StreamHeader { magic: *b"VIPX", ..h }.check(), Err(StreamHeaderError::Magic));
        assert_eq!(StreamHeader { version: 2, ..h }.check(), Err(StreamHeaderError::Version { found: 2 }));
        assert_eq!(
            StreamHeader { reference_bytes: 72, ..h }.check(),
            Err(StreamHeaderError::RecordSize { frame_bytes: 148, reference_bytes: 72 })
        );
    }

    #[test]
    fn flags_and_masks() {
        assert_eq!(fresh::flags(true, false, false, true), 0b1001);
        assert_eq!(fresh::flags(false, true, true, false), 0b0110);
        let f = StreamFrame { fresh: fresh::flags(true, false, false, true), ..StreamFrame::default() };
        assert!(f.is_fresh(fresh::STAR) && f.is_fresh(fresh::STRUTS) && !f.is_fresh(fresh::BUS_GYRO));
        assert_eq!((StreamReference::strut_bit(0), StreamReference::strut_bit(7), StreamReference::strut_bit(8)), (1, 128, 0));
    }

    #[cfg(feature = "bytemuck")]
    #[test]
    fn bytes_are_the_documented_layout() {
        let h = StreamHeader::new(6, 0x0102_0304);
        assert_eq!(bytemuck::bytes_of(&h), &[b'V', b'I', b'P', b'S', 1, 0, 6, 0, 4, 3, 2, 1, 148, 0, 68, 0]);
        let mut r = StreamRecord::default();
        r.frame.tick = 7;
        r.frame.fresh = fresh::flags(true, false, false, true);
        r.frame.n_struts = 6;
        r.frame.strut_force_n[0] = 1.0 / 3.0;
        r.reference.gimbal_rate_cmd_rad_s = [0.0, 0.1, 0.0, 0.0];
        r.reference.confirmed = 1;
        r.reference.fractured = 1;
        let b = bytemuck::bytes_of(&r);
        assert_eq!(b.len(), RECORD_BYTES);
        assert_eq!(b.get(..4), Some(&7u32.to_le_bytes()[..]));
        assert_eq!(b.get(8..10), Some(&[0b1001, 6][..]));
        let o = 12 + 4 * (4 + 3 + 3 + 8);
        assert_eq!(b.get(o..o + 4), Some(&(1.0f32 / 3.0).to_le_bytes()[..]));
        let g = FRAME_BYTES + 8;
        assert_eq!(b.get(g..g + 8), Some(&0.1f64.to_le_bytes()[..]));
        assert_eq!(b.get(RECORD_BYTES - 4..), Some(&[0, 1, 1, 0][..]));
        // And back, as the firmware reads it.
        let mut back = StreamRecord::default();
        bytemuck::bytes_of_mut(&mut back).copy_from_slice(b);
        assert_eq!(back, r);
    }
}
