//! The recorded stream of base ticks, read from the host through semihosting: per tick
//! the sensor frame (`f32`) the host's `f64` flight software received in a closed-loop
//! run and the command it returned, written by `fsw-sim record` (format in
//! `fsw-sim/src/record.rs`). One record is read at a time into a buffer on the stack,
//! so the stream's length costs neither flash nor RAM.

// Semihosting calls are `unsafe` (a breakpoint instruction the debugger or QEMU answers,
// reading the argument block we pass). Each call below passes a pointer to a live,
// correctly sized buffer and its length, and nothing else aliases it during the call.
#![allow(unsafe_code)]

use cortex_m_semihosting::{nr, syscall};
use vip_fsw::consts::{MAX_STRUTS, NUM_CMGS};
use vip_fsw::{Mode, SensorFrame};

const MAGIC: [u8; 4] = *b"VIPS";
const VERSION: u16 = 1;
const HEADER_BYTES: usize = 16;
const FRAME_BYTES: usize = 148;
const REFERENCE_BYTES: usize = 68;
const RECORD_BYTES: usize = FRAME_BYTES + REFERENCE_BYTES;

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
    /// Short header, wrong magic, version or record sizes.
    Header,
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

/// Little-endian reader over a record.
struct Cursor<'a> {
    b: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        if let Some(s) = self.b.get(self.at..self.at + N) {
            out.copy_from_slice(s);
        }
        self.at += N;
        out
    }
    fn u8(&mut self) -> u8 {
        self.bytes::<1>()[0]
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.bytes())
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.bytes())
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.bytes())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.bytes())
    }
    fn f32s<const N: usize>(&mut self) -> [f32; N] {
        core::array::from_fn(|_| self.f32())
    }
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
        let mut h = [0u8; HEADER_BYTES];
        if !read(fd, &mut h) {
            return Err(StreamError::Header);
        }
        let mut c = Cursor { b: &h, at: 0 };
        let magic = c.bytes::<4>();
        let version = c.u16();
        let n_struts = c.u8();
        let _ = c.u8();
        let count = c.u32();
        let (fb, rb) = (c.u16(), c.u16());
        if magic != MAGIC || version != VERSION || usize::from(fb) != FRAME_BYTES || usize::from(rb) != REFERENCE_BYTES {
            return Err(StreamError::Header);
        }
        Ok(Self { fd, remaining: count, count, n_struts })
    }

    /// Reads the next record into `rec`; false at the end (or on a short read).
    pub fn next(&mut self, rec: &mut Record) -> bool {
        if self.remaining == 0 {
            return false;
        }
        let mut b = [0u8; RECORD_BYTES];
        if !read(self.fd, &mut b) {
            return false;
        }
        self.remaining -= 1;
        let mut c = Cursor { b: &b, at: 0 };
        let f = &mut rec.frame;
        f.tick = u64::from(c.u32());
        f.time_s = c.f32();
        let flags = c.u8();
        f.star_fresh = flags & 1 != 0;
        f.bus_gyro_fresh = flags & 2 != 0;
        f.up_gyro_fresh = flags & 4 != 0;
        f.struts_fresh = flags & 8 != 0;
        f.n_struts = c.u8();
        let _ = c.u16();
        f.star_q_inertial_from_bus = c.f32s();
        f.omega_bus_rad_s = c.f32s();
        f.omega_up_rad_s = c.f32s();
        f.strut_length_m = c.f32s();
        f.strut_force_n = c.f32s();
        f.gimbal_angle_rad = c.f32s();
        f.gimbal_rate_rad_s = c.f32s();
        let r = &mut rec.reference;
        r.gimbal_rate_cmd_rad_s = core::array::from_fn(|_| c.f64());
        r.strut_force_cmd_n = c.f32s();
        r.mode = Mode::from_code(c.u8());
        r.confirmed = c.u8();
        r.fractured = c.u8();
        true
    }
}

impl Drop for Stream {
    fn drop(&mut self) {
        // SAFETY: closes the handle `open` returned; no buffer is passed.
        let _ = unsafe { syscall!(CLOSE, self.fd) };
    }
}
