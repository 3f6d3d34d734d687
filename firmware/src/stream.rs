//! The recorded stream of base ticks, read from the host through semihosting: per tick
//! the sensor frame (`f32`) the host's `f64` flight software received in a closed-loop
//! run and the command it returned, written by `fsw-sim record`. The format is
//! `vip_msgs::stream` (one header, then records of `StreamFrame` and `StreamReference`);
//! this reader fills those plain-data types byte for byte and converts them to the
//! flight software's types. One record is read at a time into a `StreamRecord` on the
//! stack, so the stream's length costs neither flash nor RAM.

// Semihosting calls are `unsafe` (a breakpoint instruction the debugger or QEMU answers,
// reading the argument block we pass). Each call below passes a pointer to a live,
// correctly sized buffer and its length, and nothing else aliases it during the call.
#![allow(unsafe_code)]

use cortex_m_semihosting::{nr, syscall};
use vip_fsw::consts::{MAX_STRUTS, NUM_CMGS};
use vip_fsw::{Mode, SensorFrame};
use vip_msgs::bytemuck::{Zeroable, bytes_of_mut};
use vip_msgs::stream::{StreamFrame, StreamHeader, StreamHeaderError, StreamRecord, fresh};

/// What the host's `f64` flight software answered to a frame.
#[derive(Clone, Copy)]
pub struct Reference {
    /// Gimbal-rate command, rad/s.
    pub gimbal_rate_cmd_rad_s: [f64; NUM_CMGS],
    /// Strut actuator force command, N.
    pub strut_force_cmd_n: [f32; MAX_STRUTS],
    /// The command's mode.
    pub mode: Option<Mode>,
    /// Struts confirmed failed after the step (bit i: strut i + 1).
    pub confirmed: u8,
    /// Of those, the fractured ones.
    pub fractured: u8,
}

/// One record: the frame and the host's answer.
#[derive(Clone, Copy)]
pub struct Record {
    /// The frame.
    pub frame: SensorFrame<f32>,
    /// The host's answer.
    pub reference: Reference,
}

impl Default for Record {
    fn default() -> Self {
        Self {
            frame: SensorFrame::default(),
            reference: Reference {
                gimbal_rate_cmd_rad_s: [0.0; NUM_CMGS],
                strut_force_cmd_n: [0.0; MAX_STRUTS],
                mode: None,
                confirmed: 0,
                fractured: 0,
            },
        }
    }
}

/// Why a stream was refused.
#[derive(Clone, Copy, Debug)]
pub enum StreamError {
    /// The host could not open the file.
    Open,
    /// The file is shorter than a header.
    ShortHeader,
    /// Wrong magic, version or record sizes.
    Header(StreamHeaderError),
}

impl core::fmt::Display for StreamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Open => f.write_str("the host could not open it"),
            Self::ShortHeader => f.write_str("shorter than a stream header"),
            Self::Header(e) => write!(f, "{e}"),
        }
    }
}

/// An open stream file.
pub struct Stream {
    fd: usize,
    remaining: u32,
    /// Records in the file.
    pub count: u32,
    /// Struts of the platform.
    pub n_struts: u8,
}

fn read(fd: usize, buf: &mut [u8]) -> bool {
    // SAFETY: `buf` is a live, exclusively borrowed buffer of `buf.len()` bytes (module note).
    let not_read = unsafe { syscall!(READ, fd, buf.as_mut_ptr(), buf.len()) };
    not_read == 0
}

/// The flight software's frame of a recorded one (the `f32` values as recorded, the
/// tick widened from its low 32 bits).
fn sensor_frame(s: &StreamFrame, f: &mut SensorFrame<f32>) {
    f.tick = u64::from(s.tick);
    f.time_s = s.time_s;
    f.star_fresh = s.is_fresh(fresh::STAR);
    f.bus_gyro_fresh = s.is_fresh(fresh::BUS_GYRO);
    f.up_gyro_fresh = s.is_fresh(fresh::UP_GYRO);
    f.struts_fresh = s.is_fresh(fresh::STRUTS);
    f.n_struts = s.n_struts;
    f.star_q_inertial_from_bus = s.star_q_inertial_from_bus;
    f.omega_bus_rad_s = s.omega_bus_rad_s;
    f.omega_up_rad_s = s.omega_up_rad_s;
    f.strut_length_m = s.strut_length_m;
    f.strut_force_n = s.strut_force_n;
    f.gimbal_angle_rad = s.gimbal_angle_rad;
    f.gimbal_rate_rad_s = s.gimbal_rate_rad_s;
}

impl Stream {
    /// Opens `path` (NUL-terminated, relative to the emulator's working directory) and
    /// checks its header.
    pub fn open(path: &str) -> Result<Self, StreamError> {
        let name = path.strip_suffix('\0').ok_or(StreamError::Open)?;
        // SAFETY: `path` is a live NUL-terminated string; the host reads `name.len()` bytes.
        let fd = unsafe { syscall!(OPEN, path.as_ptr(), nr::open::R_BINARY, name.len()) };
        if fd == usize::MAX {
            return Err(StreamError::Open);
        }
        // Owned from here: an early return closes the file.
        let mut stream = Self { fd, remaining: 0, count: 0, n_struts: 0 };
        let mut h = StreamHeader::zeroed();
        if !read(fd, bytes_of_mut(&mut h)) {
            return Err(StreamError::ShortHeader);
        }
        h.check().map_err(StreamError::Header)?;
        (stream.remaining, stream.count, stream.n_struts) = (h.count, h.count, h.n_struts);
        Ok(stream)
    }

    /// Reads the next record into `rec`; false at the end (or on a short read).
    pub fn next(&mut self, rec: &mut Record) -> bool {
        if self.remaining == 0 {
            return false;
        }
        let mut b = StreamRecord::zeroed();
        if !read(self.fd, bytes_of_mut(&mut b)) {
            return false;
        }
        self.remaining -= 1;
        sensor_frame(&b.frame, &mut rec.frame);
        let (s, r) = (b.reference, &mut rec.reference);
        r.gimbal_rate_cmd_rad_s = s.gimbal_rate_cmd_rad_s;
        r.strut_force_cmd_n = s.strut_force_cmd_n;
        r.mode = Mode::from_code(s.mode);
        r.confirmed = s.confirmed;
        r.fractured = s.fractured;
        true
    }
}

impl Drop for Stream {
    fn drop(&mut self) {
        // SAFETY: closes the handle `open` returned; no buffer is passed.
        let _ = unsafe { syscall!(CLOSE, self.fd) };
    }
}
