//! Framing for a byte-serial link (a UART): the processor-in-the-loop protocol between
//! the plant on the host and the flight software on a board (`fsw-sim pil`, the
//! firmware's `vip-pil` binary, `docs/embedding.md`, "Processor in the loop").
//!
//! A frame on the wire, integers little-endian:
//!
//! ```text
//!   sync     2 bytes   0xA5 0x5A
//!   kind     u8        [`kind`]
//!   length   u16       payload bytes, at most MAX_PAYLOAD
//!   !length  u16       the length's bitwise complement
//!   seq      u32       sequence number of the sender's frames, from 0
//!   payload  length bytes
//!   crc      u32       CRC-32 (IEEE 802.3, reflected, as zlib's crc32) of kind..payload
//! ```
//!
//! [`Decoder`] is a streaming decoder over a fixed buffer: bytes go in one at a time
//! ([`Decoder::push`]), frames and errors come out of [`Decoder::decode`]. A frame whose
//! CRC does not match, or whose length field is damaged (it disagrees with its
//! complement, or is above the limit), is reported once and then the decoder looks for
//! the next sync pattern from the byte after the bad frame's sync. The complement is
//! checked as soon as the header is in, so a damaged length cannot make the receiver wait
//! for bytes that will never come (in lockstep the sender waits for an answer).
//!
//! The payloads of the protocol are the `repr(C)`, padding-free types at the end of this
//! module ([`PilHello`], [`PilHelloAck`], [`PilReply`], [`PilNak`]) and [`crate::SensorMsg`]
//! for a tick, sent as their bytes.

use core::fmt;

/// The two bytes that open every frame.
pub const SYNC: [u8; 2] = [0xA5, 0x5A];
/// Bytes before the payload: sync, kind, length, its complement, seq.
pub const HEADER_BYTES: usize = 11;
/// Bytes after the payload: the CRC.
pub const TRAILER_BYTES: usize = 4;
/// Largest payload a frame may carry (the largest message, [`PilReply`], fits).
pub const MAX_PAYLOAD: usize = 512;
/// Largest frame on the wire.
pub const MAX_FRAME: usize = HEADER_BYTES + MAX_PAYLOAD + TRAILER_BYTES;

/// Version of the processor-in-the-loop protocol (compared in the hello).
pub const PIL_PROTOCOL_VERSION: u32 = 1;

/// What a frame carries.
pub mod kind {
    /// Host to board: [`super::PilHello`].
    pub const HELLO: u8 = 1;
    /// Board to host: [`super::PilHelloAck`].
    pub const HELLO_ACK: u8 = 2;
    /// Host to board: a base tick, [`crate::SensorMsg`].
    pub const TICK: u8 = 3;
    /// Board to host: the tick's answer, [`super::PilReply`].
    pub const REPLY: u8 = 4;
    /// Host to board: the run is over (no payload).
    pub const STOP: u8 = 5;
    /// Board to host: stop acknowledged (no payload); the board then halts.
    pub const STOP_ACK: u8 = 6;
    /// Board to host: a frame was refused, [`super::PilNak`].
    pub const NAK: u8 = 7;
}

/// [`PilNak::reason`] codes.
pub mod nak {
    /// A frame failed its CRC.
    pub const CRC: u32 = 1;
    /// A frame's length field was above [`super::MAX_PAYLOAD`].
    pub const LENGTH: u32 = 2;
    /// A frame's sequence number was not the next one.
    pub const SEQUENCE: u32 = 3;
    /// A frame of a kind or size not expected at this point of the protocol.
    pub const UNEXPECTED: u32 = 4;
    /// The hello named a parameter table other than the board's, or another protocol.
    pub const HELLO_REFUSED: u32 = 5;
}

/// [`PilHello::controller`] codes.
pub mod controller {
    /// The baseline, fault-unaware controller.
    pub const BASELINE: u8 = 0;
    /// The fault-aware controller.
    pub const FAULT_AWARE: u8 = 1;
}

/// [`PilReply::tick_kind`] codes, as `firmware/run` names them.
pub mod tick_kind {
    /// Monitor and estimator only (1 kHz).
    pub const MONITOR: u8 = 0;
    /// Plus the 100 Hz attitude law and steering.
    pub const ATTITUDE: u8 = 1;
    /// The tick whose step confirmed a strut failure (reconfiguration).
    pub const RECONFIGURE: u8 = 2;
}

/// CRC-32 (IEEE 802.3 polynomial 0x04C11DB7, reflected as 0xEDB88320, initial and final
/// XOR 0xFFFFFFFF: zlib's `crc32`), by a 256-entry table built at compile time.
pub const fn crc32(bytes: &[u8]) -> u32 {
    crc32_update(0xFFFF_FFFF, bytes) ^ 0xFFFF_FFFF
}

const CRC_TABLE: [u32; 256] = {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            k += 1;
        }
        // `i < 256`: in bounds (a const block cannot use iterators).
        #[allow(clippy::indexing_slicing)]
        {
            t[i] = c;
        }
        i += 1;
    }
    t
};

/// Continues the CRC register `c` (not finalised) over `bytes`.
const fn crc32_update(mut c: u32, bytes: &[u8]) -> u32 {
    let mut i = 0;
    while i < bytes.len() {
        // `i < len` and the index is a byte: both in bounds.
        #[allow(clippy::indexing_slicing)]
        {
            c = CRC_TABLE[((c ^ bytes[i] as u32) & 0xFF) as usize] ^ (c >> 8);
        }
        i += 1;
    }
    c
}

/// The parameter-table hash of the hello: FNV-1a 64 ([`crate::fnv1a64`]) over the
/// generated table's text (`fsw-sim param-table`'s output, the firmware's `params.rs`)
/// without its `//!` lines (the header, which names files and paths), each kept line with
/// its `\n`. Two tables hash alike exactly when their code is the same.
// Every index is below `text.len()`, checked beside it (a const fn cannot use iterators).
#[allow(clippy::indexing_slicing)]
pub const fn params_table_hash(text: &[u8]) -> u64 {
    let mut h = crate::FNV_OFFSET;
    let mut start = 0;
    while start < text.len() {
        let mut end = start;
        while end < text.len() && text[end] != b'\n' {
            end += 1;
        }
        // Include the newline if there is one.
        let stop = if end < text.len() { end + 1 } else { end };
        let header = stop - start >= 3 && text[start] == b'/' && text[start + 1] == b'/' && text[start + 2] == b'!';
        if !header {
            let (_, tail) = text.split_at(start);
            let (line, _) = tail.split_at(stop - start);
            h = crate::fnv1a64(h, line);
        }
        start = stop;
    }
    h
}

/// Why a frame could not be written or was refused by the decoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SerialError {
    /// The payload is longer than [`MAX_PAYLOAD`] (encoder), or the length field says so
    /// or disagrees with its complement (decoder).
    Length {
        /// The length, bytes.
        length: usize,
    },
    /// The output buffer is shorter than the frame (encoder).
    Buffer {
        /// The frame's size, bytes.
        needed: usize,
    },
    /// The CRC of a received frame does not match its contents.
    Crc {
        /// The CRC the frame carried.
        received: u32,
        /// The CRC of what arrived.
        computed: u32,
    },
}

impl fmt::Display for SerialError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Length { length } => write!(f, "payload of {length} bytes, more than {MAX_PAYLOAD}"),
            Self::Buffer { needed } => write!(f, "output buffer shorter than the frame's {needed} bytes"),
            Self::Crc { received, computed } => write!(f, "CRC mismatch: received {received:08x}, computed {computed:08x}"),
        }
    }
}

impl core::error::Error for SerialError {}

/// Writes one frame into `out`; returns its length.
pub fn encode(kind: u8, seq: u32, payload: &[u8], out: &mut [u8]) -> Result<usize, SerialError> {
    let n = payload.len();
    if n > MAX_PAYLOAD {
        return Err(SerialError::Length { length: n });
    }
    let total = HEADER_BYTES + n + TRAILER_BYTES;
    let Some(frame) = out.get_mut(..total) else { return Err(SerialError::Buffer { needed: total }) };
    let (head, rest) = frame.split_at_mut(HEADER_BYTES);
    let (body, crc_out) = rest.split_at_mut(n);
    // `n <= MAX_PAYLOAD < 65 536`.
    let len = (n as u16).to_le_bytes();
    let inv = (!(n as u16)).to_le_bytes();
    let s = seq.to_le_bytes();
    head.copy_from_slice(&[SYNC[0], SYNC[1], kind, len[0], len[1], inv[0], inv[1], s[0], s[1], s[2], s[3]]);
    body.copy_from_slice(payload);
    let c = crc32_update(crc32_update(0xFFFF_FFFF, head.get(2..).unwrap_or(&[])), body) ^ 0xFFFF_FFFF;
    crc_out.copy_from_slice(&c.to_le_bytes());
    Ok(total)
}

/// A frame the decoder accepted (its payload borrows the decoder's buffer until the next
/// call of [`Decoder::push`] or [`Decoder::decode`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame<'a> {
    /// [`kind`].
    pub kind: u8,
    /// The sender's sequence number.
    pub seq: u32,
    /// The payload.
    pub payload: &'a [u8],
}

/// The streaming decoder: a buffer of one frame, the bytes since the last sync found.
#[derive(Debug, Clone)]
pub struct Decoder {
    buf: [u8; MAX_FRAME],
    len: usize,
    /// Bytes of the buffer's front that the last decoded frame or error still holds, to
    /// drop on the next call.
    consumed: usize,
    /// Bytes discarded while looking for a sync pattern (noise, or a refused frame's).
    skipped: u64,
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

impl Decoder {
    /// An empty decoder.
    pub const fn new() -> Self {
        Self { buf: [0; MAX_FRAME], len: 0, consumed: 0, skipped: 0 }
    }

    /// Bytes discarded so far outside any accepted frame.
    pub const fn skipped(&self) -> u64 {
        self.skipped
    }

    /// Drops the first `n` bytes of the buffer.
    fn drop_front(&mut self, n: usize) {
        let n = n.min(self.len);
        self.buf.copy_within(n..self.len, 0);
        self.len -= n;
    }

    fn apply_consumed(&mut self) {
        let n = core::mem::take(&mut self.consumed);
        self.drop_front(n);
    }

    /// Appends one received byte. Call [`Decoder::decode`] until it returns `None` after
    /// each push. Never fails: the buffer holds a whole frame, and the bytes before a
    /// sync pattern are dropped as they are found.
    pub fn push(&mut self, byte: u8) {
        self.apply_consumed();
        if self.len == self.buf.len() {
            // Not reachable while `decode` is called after each push (a full buffer holds
            // a frame of MAX_FRAME bytes, which `decode` then accepts or refuses); kept
            // safe anyway: the oldest byte goes.
            self.drop_front(1);
            self.skipped += 1;
        }
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = byte;
            self.len += 1;
        }
    }

    /// The next frame or error the buffered bytes make, if any.
    pub fn decode(&mut self) -> Option<Result<Frame<'_>, SerialError>> {
        self.apply_consumed();
        // Drop bytes up to the next sync pattern (a lone first sync byte at the end waits).
        let start = self.find_sync();
        if start > 0 {
            self.skipped += start as u64;
            self.drop_front(start);
        }
        if self.len < HEADER_BYTES {
            return None;
        }
        let b = &self.buf;
        let raw = u16::from_le_bytes([b.get(3).copied()?, b.get(4).copied()?]);
        let inv = u16::from_le_bytes([b.get(5).copied()?, b.get(6).copied()?]);
        let length = usize::from(raw);
        if raw != !inv || length > MAX_PAYLOAD {
            // Impossible length: resynchronise after this sync.
            self.consumed = 1;
            self.skipped += 1;
            return Some(Err(SerialError::Length { length }));
        }
        let total = HEADER_BYTES + length + TRAILER_BYTES;
        if self.len < total {
            return None;
        }
        let body = self.buf.get(2..HEADER_BYTES + length)?;
        let computed = crc32(body);
        let crc_bytes = self.buf.get(HEADER_BYTES + length..total)?;
        let received = u32::from_le_bytes([
            crc_bytes.first().copied()?,
            crc_bytes.get(1).copied()?,
            crc_bytes.get(2).copied()?,
            crc_bytes.get(3).copied()?,
        ]);
        if received != computed {
            // The frame is refused; the bytes after its sync may hold the next frame.
            self.consumed = 1;
            self.skipped += 1;
            return Some(Err(SerialError::Crc { received, computed }));
        }
        self.consumed = total;
        let b = &self.buf;
        let kind = b.get(2).copied()?;
        let seq = u32::from_le_bytes([b.get(7).copied()?, b.get(8).copied()?, b.get(9).copied()?, b.get(10).copied()?]);
        let payload = b.get(HEADER_BYTES..HEADER_BYTES + length)?;
        Some(Ok(Frame { kind, seq, payload }))
    }

    /// Index of the first sync pattern in the buffer (or of a trailing first sync byte),
    /// else the buffer's length.
    fn find_sync(&self) -> usize {
        let b = self.buf.get(..self.len).unwrap_or(&[]);
        let mut i = 0;
        while i < b.len() {
            match (b.get(i), b.get(i + 1)) {
                (Some(&x), Some(&y)) if x == SYNC[0] && y == SYNC[1] => return i,
                (Some(&x), None) if x == SYNC[0] => return i,
                _ => i += 1,
            }
        }
        b.len()
    }
}

/// Host to board, the first frame: what the host will run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[repr(C)]
pub struct PilHello {
    /// [`PIL_PROTOCOL_VERSION`].
    pub protocol_version: u32,
    /// Base ticks the run will have (low 32 bits).
    pub n_ticks: u32,
    /// FNV-1a 64 of the flight-software parameter table the scenario needs (the host
    /// generates it as `fsw-sim param-table` would, and hashes its code without the
    /// `//!` header lines).
    pub params_hash: u64,
    /// [`controller`].
    pub controller: u8,
    /// Struts in use.
    pub n_struts: u8,
    /// Padding.
    pub _pad: [u8; 6],
}

/// Board to host, the answer to a hello.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[repr(C)]
pub struct PilHelloAck {
    /// [`PIL_PROTOCOL_VERSION`] of the board.
    pub protocol_version: u32,
    /// 1 if the board accepted the hello (same protocol, same parameter table), else 0.
    pub accepted: u32,
    /// FNV-1a 64 of the board's parameter table (as [`PilHello::params_hash`]).
    pub params_hash: u64,
    /// Resolution of [`PilReply::instructions`], instructions.
    pub instructions_resolution: u32,
    /// The instruction count of an empty measurement (two readings with nothing between).
    pub instructions_overhead: u32,
}

/// Board to host: one tick's answer.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[repr(C)]
pub struct PilReply {
    /// The command.
    pub command: crate::CommandMsg,
    /// The tick's mode, strut health and new events.
    pub telemetry: crate::TelemetryMsg,
    /// Instructions the controller's step took on the board.
    pub instructions: u32,
    /// [`tick_kind`].
    pub tick_kind: u8,
    /// Padding.
    pub _pad: [u8; 3],
}

/// Board to host: a refused frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "bytemuck", derive(bytemuck::Pod, bytemuck::Zeroable))]
#[repr(C)]
pub struct PilNak {
    /// [`nak`].
    pub reason: u32,
    /// The sequence number the board expected next.
    pub expected_seq: u32,
    /// The refused frame's sequence number (0 if it could not be read).
    pub seq: u32,
    /// Frames the board has refused so far, this one included.
    pub refused: u32,
}

// Every payload fits a frame.
const _: () = assert!(core::mem::size_of::<PilReply>() <= MAX_PAYLOAD);
const _: () = assert!(core::mem::size_of::<crate::SensorMsg>() <= MAX_PAYLOAD);

// A failing test panics: that is its report.
#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::type_complexity)]
mod tests {
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    use super::*;

    fn frame(kind: u8, seq: u32, payload: &[u8]) -> Vec<u8> {
        let mut out = [0u8; MAX_FRAME];
        let n = encode(kind, seq, payload, &mut out).unwrap();
        out[..n].to_vec()
    }

    /// Every frame and error the decoder makes of `bytes`, fed one at a time.
    fn decode_all(bytes: &[u8]) -> Vec<Result<(u8, u32, Vec<u8>), SerialError>> {
        let mut d = Decoder::new();
        let mut got = Vec::new();
        for &b in bytes {
            d.push(b);
            while let Some(r) = d.decode() {
                got.push(r.map(|f| (f.kind, f.seq, f.payload.to_vec())));
            }
        }
        got
    }

    #[test]
    fn crc_reference_value() {
        // The CRC-32 check value of the catalogue of parametrised CRCs ("123456789").
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn frames_round_trip() {
        let payload: Vec<u8> = (0..300u32).map(|i| (i * 7) as u8).collect();
        let mut bytes = frame(kind::TICK, 41, &payload);
        bytes.extend(frame(kind::STOP, 42, &[]));
        bytes.extend(frame(kind::TICK, 43, &[SYNC[0], SYNC[1], 0xFF, 0xFF]));
        let got = decode_all(&bytes);
        assert_eq!(
            got,
            vec![Ok((kind::TICK, 41, payload)), Ok((kind::STOP, 42, vec![])), Ok((kind::TICK, 43, vec![SYNC[0], SYNC[1], 0xFF, 0xFF]))]
        );
    }

    #[test]
    fn wire_layout_as_documented() {
        let f = frame(kind::REPLY, 0x0102_0304, &[9, 8, 7]);
        assert_eq!(&f[..11], &[0xA5, 0x5A, kind::REPLY, 3, 0, 0xFC, 0xFF, 4, 3, 2, 1]);
        assert_eq!(&f[11..14], &[9, 8, 7]);
        assert_eq!(u32::from_le_bytes(f[14..18].try_into().unwrap()), crc32(&f[2..14]));
    }

    #[test]
    fn oversize_payload_refused() {
        let mut out = [0u8; MAX_FRAME + 10];
        assert_eq!(encode(kind::TICK, 0, &[0; MAX_PAYLOAD + 1], &mut out), Err(SerialError::Length { length: MAX_PAYLOAD + 1 }));
        let mut short = [0u8; 12];
        assert_eq!(encode(kind::TICK, 0, &[0; 4], &mut short), Err(SerialError::Buffer { needed: 19 }));
    }

    #[test]
    fn every_single_bit_flip_is_caught_and_the_next_frame_survives() {
        let a = frame(kind::TICK, 7, &[1, 2, 3, 4, 5, 6, 7, 8]);
        let b = frame(kind::TICK, 8, &[10, 20, 30]);
        for bit in 0..a.len() * 8 {
            let mut bytes = a.clone();
            bytes[bit / 8] ^= 1 << (bit % 8);
            bytes.extend(&b);
            let got = decode_all(&bytes);
            // The good frame after the damaged one always arrives, last.
            assert_eq!(got.last(), Some(&Ok((kind::TICK, 8, vec![10, 20, 30]))), "bit {bit}: {got:?}");
            // The damaged frame is never accepted as it was sent, and nothing else
            // is accepted before the good one (a flipped sync byte leaves only the good one).
            let accepted: Vec<_> = got.iter().filter(|r| r.is_ok()).collect();
            assert_eq!(accepted.len(), 1, "bit {bit}: {got:?}");
            let in_sync = bit >= 16;
            if in_sync {
                // Past the sync the damage is reported (a CRC or length error).
                assert!(got.iter().any(|r| r.is_err()), "bit {bit}: {got:?}");
            }
        }
    }

    #[test]
    fn corrupted_length_is_refused_at_once() {
        // A length turned large but legal, with its complement damaged alike: refused on
        // the header, and the next frame is read at once (no wait for 200 bytes).
        let mut bytes = frame(kind::TICK, 1, &[0; 4]);
        bytes[3] = 200;
        bytes.extend(frame(kind::STOP, 2, &[]));
        assert_eq!(decode_all(&bytes), vec![Err(SerialError::Length { length: 200 }), Ok((kind::STOP, 2, vec![]))]);
        // A consistent but impossible length is refused too.
        let mut bytes = frame(kind::TICK, 1, &[0; 4]);
        bytes[3..7].copy_from_slice(&[0x00, 0x10, 0xFF, 0xEF]);
        bytes.extend(frame(kind::STOP, 2, &[]));
        assert_eq!(decode_all(&bytes), vec![Err(SerialError::Length { length: 0x1000 }), Ok((kind::STOP, 2, vec![]))]);
    }

    #[test]
    fn a_frame_whose_length_and_complement_agree_wrongly_resyncs_on_its_crc() {
        // Both length fields rewritten consistently (two errors): the decoder waits for
        // the longer frame, its CRC fails, and the rescan finds every following frame.
        let mut bytes = frame(kind::TICK, 1, &[0; 4]);
        bytes[3..7].copy_from_slice(&[200, 0, !200u8, 0xFF]);
        let tail: Vec<u8> = (2..40u32).flat_map(|s| frame(kind::TICK, s, &[s as u8; 5])).collect();
        bytes.extend(&tail);
        let got = decode_all(&bytes);
        let seqs: Vec<u32> = got.iter().filter_map(|r| r.as_ref().ok().map(|f| f.1)).collect();
        assert_eq!(seqs, (2..40).collect::<Vec<_>>());
        assert_eq!(got.iter().filter(|r| r.is_err()).count(), 1);
    }

    #[test]
    fn truncated_frame_then_noise_then_frame() {
        let a = frame(kind::TICK, 1, &[1; 20]);
        let mut bytes = a[..15].to_vec();
        bytes.extend([0x00, 0xA5, 0x13, 0x5A]);
        bytes.extend(frame(kind::TICK, 2, &[2; 20]));
        let got = decode_all(&bytes);
        // The truncated frame's tail is the next frame's bytes: a CRC error, then the
        // rescan finds the good frame.
        assert_eq!(got.last(), Some(&Ok((kind::TICK, 2, vec![2; 20]))));
        assert_eq!(got.iter().filter(|r| r.is_ok()).count(), 1);
        // A truncated frame at the end of the input yields nothing (it waits).
        assert!(decode_all(&a[..a.len() - 1]).is_empty());
    }

    #[test]
    fn noise_before_a_frame_is_skipped_and_counted() {
        let mut d = Decoder::new();
        let mut bytes = vec![0x11, 0xA5, 0xA5, 0x00, 0x5A];
        bytes.extend(frame(kind::HELLO, 0, &[3; 3]));
        let mut n = 0;
        for b in bytes {
            d.push(b);
            while let Some(r) = d.decode() {
                assert_eq!(r.unwrap().payload, &[3; 3]);
                n += 1;
            }
        }
        assert_eq!((n, d.skipped()), (1, 5));
    }

    #[test]
    fn table_hash_skips_the_header_only() {
        let a = b"//! from a.toml\n//! more\nuse x;\nfn p() -> f32 { 1.0 }\n";
        let b = b"//! from b/c.toml, elsewhere\nuse x;\nfn p() -> f32 { 1.0 }\n";
        let c = b"//! from a.toml\nuse x;\nfn p() -> f32 { 1.5 }\n";
        assert_eq!(params_table_hash(a), params_table_hash(b));
        assert_ne!(params_table_hash(a), params_table_hash(c));
        assert_eq!(params_table_hash(a), crate::fnv1a64(crate::FNV_OFFSET, b"use x;\nfn p() -> f32 { 1.0 }\n"));
        // A last line without a newline counts too.
        assert_ne!(params_table_hash(b"use x;"), params_table_hash(b""));
    }

    #[test]
    fn payload_sizes() {
        use core::mem::size_of;
        assert_eq!(size_of::<PilHello>(), 24);
        assert_eq!(size_of::<PilHelloAck>(), 24);
        assert_eq!(size_of::<PilReply>(), size_of::<crate::CommandMsg>() + size_of::<crate::TelemetryMsg>() + 8);
        assert_eq!(size_of::<PilNak>(), 16);
    }
}
