//! Ground commands of the fault-aware controller: the [`Command`] format, its checks,
//! the fixed-capacity queue with its counters, and the parameter table a command
//! sequence loads.
//!
//! **Format.** A [`Command`] is plain numbers (`#[repr(C)]`, `Copy`, 32 bytes, no
//! enums, no pointers), so it crosses a wire as it is: a time tag, an [`Opcode`] number,
//! a one-byte argument (strut 1-based, sensor code, mode code, flag), a count, an offset
//! and four 32-bit words. The opcodes and the [`Reject`] codes are stable: a number
//! never changes meaning, a new command takes a new number.
//!
//! | opcode | `arg` | `words` |
//! |---|---|---|
//! | 1 `FdiReset`: clear strut `arg`'s latched decision (the failure set, the law and the lost axis follow) | strut, 1-based | - |
//! | 2 `FdiInhibit`: strut `arg`'s monitor off (`count = 1`) or on (`count = 0`) | strut | - |
//! | 3 `SensorReset`: clear the isolation of sensor `arg` | sensor code ([`SensorRef::code`]) | - |
//! | 4 `SensorInhibit`: sensor `arg` never isolated (`count = 1`) or again (`count = 0`) | bus gyro, up gyro, star tracker | - |
//! | 5 `ModeSafe`: enter safe mode | - | - |
//! | 6 `ExitSafe`: leave safe mode for mode `arg` | 2 Nominal, 3 Degraded | - |
//! | 7 `Dither`: the strut monitor's dither on (`count = 1`) or off (`count = 0`) | - | - |
//! | 8 `Target`: the target attitude `q_inertial_from_target` | - | `[w, x, y, z]` as f32 bit patterns (0.01 arcsec of rounding) |
//! | 9 `TableBegin`: open the staging table `words[0]` (its id) | - | id |
//! | 10 `TableWrite`: `count` (1 to 4) words at word `offset` of the staging table | - | the words |
//! | 11 `TableCommit`: check the staging table against CRC `words[0]` and stage it | - | CRC-32 |
//!
//! **Time tags.** `at_tick = 0` runs at the start of the next step; otherwise the
//! command runs at the start of the step of tick `at_tick` (or the first step after it,
//! if that frame is lost). A tag before the tick of the submission is refused
//! ([`Reject::Expired`]). Due commands run in the order they were submitted.
//!
//! **Checks** happen twice: the form at [`submit`](crate::fault_aware::FaultAwareController::submit)
//! (opcode, argument ranges, a unit quaternion, offsets within the table), and the state
//! when the command runs (a write without an open table, a mode change the mode manager
//! refuses, a bad CRC). Either refusal counts in [`CommandCounters::rejected`] with its
//! reason in [`CommandCounters::last_reject`] and logs `CommandRejected`.
//!
//! **Parameter table** (as cFS Table Services does it): a fixed layout of
//! [`PARAM_TABLE_WORDS`] 32-bit words (f32 bit patterns or unsigned integers; the table
//! below), loaded into a staging buffer by `TableBegin` and `TableWrite`s, checked by
//! `TableCommit`: every word written, the CRC-32 (IEEE 802.3, reflected, polynomial
//! `0xEDB88320`, initial and final XOR `0xFFFFFFFF`) of the words' little-endian bytes
//! equal to the one commanded, and every value valid. A good table is staged and
//! activated at the start of the next step (a tick boundary: no step runs with half a
//! table); the active table is never written in place (double buffering). The boot
//! table has id 0 and the CRC of the parameters the controller was built with.
//!
//! | word | value |
//! |---|---|
//! | 0 | table id (u32) |
//! | 1 to 3 | PD `kp`, N m, bus x, y, z (f32) |
//! | 4 to 6 | PD `kd`, N m s/rad (f32) |
//! | 7 | FDI energy threshold (f32) |
//! | 8 | FDI matched-filter threshold, sigmas (f32) |
//! | 9 | FDI debounce, ticks (u32) |
//! | 10 | safe condition: suspect limit, ticks (u32) |
//! | 11 | safe condition: estimator stale limit, ticks (u32) |
//! | 12 | safe condition: lost-axis limit, rad (f32) |
//! | 13 | safe mode's momentum limit, N m s (f32) |
//! | 14 | safe condition: fewest usable CMGs (u32) |

use nalgebra::{RealField, Vector3};

use crate::consts::{COMMAND_QUEUE_CAPACITY, MAX_STRUTS};
use crate::frame::Mode;
use crate::modes::ModeParams;
use crate::sensor_ref::SensorRef;

/// What a command does (module docs' table). Numbers are stable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Opcode {
    /// Clear a strut's latched decision.
    FdiReset = 1,
    /// A strut's monitor off or on.
    FdiInhibit = 2,
    /// Clear a sensor's isolation.
    SensorReset = 3,
    /// A sensor's isolation inhibited or allowed.
    SensorInhibit = 4,
    /// Enter safe mode.
    ModeSafe = 5,
    /// Leave safe mode.
    ExitSafe = 6,
    /// Dither on or off.
    Dither = 7,
    /// Target attitude.
    Target = 8,
    /// Open the staging table.
    TableBegin = 9,
    /// Write words of the staging table.
    TableWrite = 10,
    /// Check and stage the table.
    TableCommit = 11,
}

impl Opcode {
    /// Every opcode.
    pub const ALL: [Opcode; 11] = [
        Opcode::FdiReset,
        Opcode::FdiInhibit,
        Opcode::SensorReset,
        Opcode::SensorInhibit,
        Opcode::ModeSafe,
        Opcode::ExitSafe,
        Opcode::Dither,
        Opcode::Target,
        Opcode::TableBegin,
        Opcode::TableWrite,
        Opcode::TableCommit,
    ];

    /// The opcode of a number.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.iter().copied().find(|o| *o as u8 == code)
    }

    /// Its name (a static string).
    pub fn name(self) -> &'static str {
        match self {
            Opcode::FdiReset => "fdi-reset",
            Opcode::FdiInhibit => "fdi-inhibit",
            Opcode::SensorReset => "sensor-reset",
            Opcode::SensorInhibit => "sensor-inhibit",
            Opcode::ModeSafe => "mode-safe",
            Opcode::ExitSafe => "exit-safe",
            Opcode::Dither => "dither",
            Opcode::Target => "target",
            Opcode::TableBegin => "table-begin",
            Opcode::TableWrite => "table-write",
            Opcode::TableCommit => "table-commit",
        }
    }
}

/// Why a command was refused. Codes are stable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Reject {
    /// The opcode names no command.
    UnknownOpcode = 1,
    /// The queue is full.
    QueueFull = 2,
    /// The time tag is before the tick of the submission.
    Expired = 3,
    /// The strut is not one of the platform's.
    BadStrut = 4,
    /// The sensor code names no sensor this command acts on.
    BadSensor = 5,
    /// `ExitSafe` to a mode other than Nominal or Degraded, or the wrong one for the
    /// failure set.
    BadMode = 6,
    /// A value is not finite, a quaternion not unit, a flag neither 0 nor 1.
    BadValue = 7,
    /// The mode command does not apply in this mode (exit outside safe mode, safe in it).
    NotApplicable = 8,
    /// `ExitSafe` while a safe condition still holds.
    SafeCauseActive = 9,
    /// A table write or commit without an open table.
    TableNotOpen = 10,
    /// A table write beyond the table, or of no words.
    TableOffset = 11,
    /// A commit before every word was written.
    TableIncomplete = 12,
    /// The CRC-32 of the staged words is not the one commanded.
    TableCrc = 13,
    /// A table value is out of its range.
    TableInvalid = 14,
}

impl Reject {
    /// The wire code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The reason of a wire code.
    pub fn from_code(code: u8) -> Option<Self> {
        (1..=14u8).contains(&code).then(|| Self::ALL.iter().copied().find(|r| r.code() == code)).flatten()
    }

    const ALL: [Reject; 14] = [
        Reject::UnknownOpcode,
        Reject::QueueFull,
        Reject::Expired,
        Reject::BadStrut,
        Reject::BadSensor,
        Reject::BadMode,
        Reject::BadValue,
        Reject::NotApplicable,
        Reject::SafeCauseActive,
        Reject::TableNotOpen,
        Reject::TableOffset,
        Reject::TableIncomplete,
        Reject::TableCrc,
        Reject::TableInvalid,
    ];

    /// Its name (a static string).
    pub fn name(self) -> &'static str {
        match self {
            Reject::UnknownOpcode => "unknown-opcode",
            Reject::QueueFull => "queue-full",
            Reject::Expired => "expired",
            Reject::BadStrut => "bad-strut",
            Reject::BadSensor => "bad-sensor",
            Reject::BadMode => "bad-mode",
            Reject::BadValue => "bad-value",
            Reject::NotApplicable => "not-applicable",
            Reject::SafeCauseActive => "safe-cause-active",
            Reject::TableNotOpen => "table-not-open",
            Reject::TableOffset => "table-offset",
            Reject::TableIncomplete => "table-incomplete",
            Reject::TableCrc => "table-crc",
            Reject::TableInvalid => "table-invalid",
        }
    }
}

impl core::fmt::Display for Reject {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl core::error::Error for Reject {}

/// One command (module docs). Build it with the constructors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(C)]
pub struct Command {
    /// Tick to run at (0: the next step).
    pub at_tick: u64,
    /// [`Opcode`] number.
    pub opcode: u8,
    /// Strut (1-based), sensor code or mode code.
    pub arg: u8,
    /// Flag (0 or 1) or word count.
    pub count: u8,
    /// Padding, 0.
    pub pad: u8,
    /// First word of a table write.
    pub offset: u32,
    /// Payload.
    pub words: [u32; 4],
}

impl Command {
    fn new(opcode: Opcode, arg: u8, count: u8) -> Self {
        Self { opcode: opcode as u8, arg, count, ..Self::default() }
    }

    /// The same command, to run at `tick`.
    pub fn at(mut self, tick: u64) -> Self {
        self.at_tick = tick;
        self
    }

    /// Clear strut `strut`'s (1-based) latched decision.
    pub fn fdi_reset(strut: u8) -> Self {
        Self::new(Opcode::FdiReset, strut, 0)
    }

    /// Strut `strut`'s monitor off (`inhibit`) or on.
    pub fn fdi_inhibit(strut: u8, inhibit: bool) -> Self {
        Self::new(Opcode::FdiInhibit, strut, u8::from(inhibit))
    }

    /// Clear the isolation of `sensor`.
    pub fn sensor_reset(sensor: SensorRef) -> Self {
        Self::new(Opcode::SensorReset, sensor.code(), 0)
    }

    /// Inhibit (or allow again) the isolation of `sensor`.
    pub fn sensor_inhibit(sensor: SensorRef, inhibit: bool) -> Self {
        Self::new(Opcode::SensorInhibit, sensor.code(), u8::from(inhibit))
    }

    /// Enter safe mode.
    pub fn safe() -> Self {
        Self::new(Opcode::ModeSafe, 0, 0)
    }

    /// Leave safe mode for `to`.
    pub fn exit_safe(to: Mode) -> Self {
        Self::new(Opcode::ExitSafe, to as u8, 0)
    }

    /// Dither on or off.
    pub fn dither(on: bool) -> Self {
        Self::new(Opcode::Dither, 0, u8::from(on))
    }

    /// The target attitude `q_inertial_from_target`, `[w, x, y, z]` (sent as f32).
    pub fn target(q_wxyz: [f64; 4]) -> Self {
        let mut c = Self::new(Opcode::Target, 0, 0);
        c.words = q_wxyz.map(|x| (x as f32).to_bits());
        c
    }

    /// Open the staging table with id `id`.
    pub fn table_begin(id: u32) -> Self {
        let mut c = Self::new(Opcode::TableBegin, 0, 0);
        c.words[0] = id;
        c
    }

    /// Write `words` (at most 4; the rest ignored) at word `offset` of the staging table.
    pub fn table_write(offset: u32, words: &[u32]) -> Self {
        let n = words.len().min(4);
        let mut c = Self::new(Opcode::TableWrite, 0, u8::try_from(n).unwrap_or(4));
        c.offset = offset;
        for (d, s) in c.words.iter_mut().zip(words.iter()) {
            *d = *s;
        }
        c
    }

    /// Check the staging table against `crc` and stage it.
    pub fn table_commit(crc: u32) -> Self {
        let mut c = Self::new(Opcode::TableCommit, 0, 0);
        c.words[0] = crc;
        c
    }

    /// The target quaternion of a `Target` command, `[w, x, y, z]`.
    pub fn target_wxyz(&self) -> [f32; 4] {
        self.words.map(f32::from_bits)
    }

    /// The checks of the form (module docs), for a platform of `n_struts`: the opcode.
    pub fn check(&self, n_struts: u8) -> Result<Opcode, Reject> {
        let op = Opcode::from_code(self.opcode).ok_or(Reject::UnknownOpcode)?;
        let flag = || if self.count <= 1 { Ok(()) } else { Err(Reject::BadValue) };
        match op {
            Opcode::FdiReset | Opcode::FdiInhibit => {
                if self.arg == 0 || self.arg > n_struts || usize::from(self.arg) > MAX_STRUTS {
                    return Err(Reject::BadStrut);
                }
                flag()?;
            }
            Opcode::SensorReset => {
                let s = SensorRef::from_code(self.arg).ok_or(Reject::BadSensor)?;
                if !matches!(s, SensorRef::BusGyro | SensorRef::UpGyro | SensorRef::StarTracker)
                    && !matches!(s, SensorRef::LoadCell(i) | SensorRef::Length(i) if i < n_struts)
                {
                    return Err(Reject::BadSensor);
                }
            }
            Opcode::SensorInhibit => {
                let s = SensorRef::from_code(self.arg).ok_or(Reject::BadSensor)?;
                if !matches!(s, SensorRef::BusGyro | SensorRef::UpGyro | SensorRef::StarTracker) {
                    return Err(Reject::BadSensor);
                }
                flag()?;
            }
            Opcode::ModeSafe => {}
            Opcode::ExitSafe => {
                if !matches!(Mode::from_code(self.arg), Some(Mode::Nominal | Mode::Degraded)) {
                    return Err(Reject::BadMode);
                }
            }
            Opcode::Dither => flag()?,
            Opcode::Target => {
                let q = self.target_wxyz();
                let n2: f32 = q.iter().map(|x| x * x).sum();
                let unit = (n2 - 1.0).abs() <= 2.0 * crate::consts::QUATERNION_NORM_TOLERANCE as f32;
                if !q.iter().all(|x| x.is_finite()) || !unit {
                    return Err(Reject::BadValue);
                }
            }
            Opcode::TableBegin | Opcode::TableCommit => {}
            Opcode::TableWrite => {
                let end = u64::from(self.offset).saturating_add(u64::from(self.count));
                if self.count == 0 || self.count > 4 || end > PARAM_TABLE_WORDS as u64 {
                    return Err(Reject::TableOffset);
                }
            }
        }
        Ok(op)
    }
}

/// The command counters (telemetry).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CommandCounters {
    /// Commands taken into the queue.
    pub accepted: u32,
    /// Commands refused, at submission or when they came due.
    pub rejected: u32,
    /// Commands run to completion.
    pub executed: u32,
    /// The reason of the last refusal ([`Reject::code`]; 0: none yet).
    pub last_reject: u8,
    /// The opcode of the last refused command (0: none yet).
    pub last_reject_opcode: u8,
}

/// The fixed-capacity queue of accepted commands (module docs, **Time tags**).
#[derive(Debug, Clone, Copy)]
pub struct CommandQueue {
    slots: [Option<(u32, Command)>; COMMAND_QUEUE_CAPACITY],
    next_seq: u32,
    len: usize,
    /// The counters.
    pub counters: CommandCounters,
}

impl Default for CommandQueue {
    fn default() -> Self {
        Self::new()
    }
}

impl CommandQueue {
    /// An empty queue.
    pub fn new() -> Self {
        Self { slots: [None; COMMAND_QUEUE_CAPACITY], next_seq: 0, len: 0, counters: CommandCounters::default() }
    }

    /// Commands waiting.
    pub fn len(&self) -> usize {
        self.len
    }

    /// No command waiting.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Counts a refusal.
    pub fn refuse(&mut self, cmd: &Command, why: Reject) -> Reject {
        let c = &mut self.counters;
        c.rejected = c.rejected.saturating_add(1);
        c.last_reject = why.code();
        c.last_reject_opcode = cmd.opcode;
        why
    }

    /// Takes `cmd` (already checked in form) submitted at `now_tick`.
    pub fn push(&mut self, cmd: Command, now_tick: u64) -> Result<(), Reject> {
        if cmd.at_tick != 0 && cmd.at_tick < now_tick {
            return Err(self.refuse(&cmd, Reject::Expired));
        }
        let seq = self.next_seq;
        let Some(slot) = self.slots.iter_mut().find(|s| s.is_none()) else {
            return Err(self.refuse(&cmd, Reject::QueueFull));
        };
        *slot = Some((seq, cmd));
        self.next_seq = seq.wrapping_add(1);
        self.len = self.len.saturating_add(1);
        self.counters.accepted = self.counters.accepted.saturating_add(1);
        Ok(())
    }

    /// The oldest submitted command due at `tick`, removed.
    pub fn pop_due(&mut self, tick: u64) -> Option<Command> {
        if self.len == 0 {
            return None;
        }
        let base = self.next_seq;
        // Age by submission order (wrapping sequence numbers: distance behind `next_seq`).
        let pick = self
            .slots
            .iter()
            .enumerate()
            .filter_map(|(k, s)| s.filter(|(_, c)| c.at_tick <= tick).map(|(seq, _)| (base.wrapping_sub(seq), k)))
            .max_by_key(|(age, _)| *age)
            .map(|(_, k)| k)?;
        let taken = self.slots.get_mut(pick).and_then(Option::take).map(|(_, c)| c);
        if taken.is_some() {
            self.len = self.len.saturating_sub(1);
        }
        taken
    }
}

/// Words of the parameter table (module docs).
pub const PARAM_TABLE_WORDS: usize = 15;

/// The parameter table, typed (module docs' layout).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamTable<T> {
    /// Table id.
    pub id: u32,
    /// PD gains, bus axes.
    pub kp_nm: Vector3<T>,
    /// PD rate gains, bus axes.
    pub kd_nms: Vector3<T>,
    /// FDI energy threshold.
    pub energy_threshold: T,
    /// FDI matched-filter threshold.
    pub matched_threshold: T,
    /// FDI debounce.
    pub debounce_ticks: u32,
    /// The mode manager's bounds.
    pub modes: ModeParams<T>,
}

fn f32_bits<T: RealField + Copy>(x: T) -> u32 {
    (nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN) as f32).to_bits()
}

fn from_f32_bits<T: RealField + Copy>(w: u32) -> T {
    nalgebra::convert(f64::from(f32::from_bits(w)))
}

impl<T: RealField + Copy> ParamTable<T> {
    /// The canonical words (f32 values rounded to f32).
    pub fn to_words(&self) -> [u32; PARAM_TABLE_WORDS] {
        let m = &self.modes;
        [
            self.id,
            f32_bits(self.kp_nm.x),
            f32_bits(self.kp_nm.y),
            f32_bits(self.kp_nm.z),
            f32_bits(self.kd_nms.x),
            f32_bits(self.kd_nms.y),
            f32_bits(self.kd_nms.z),
            f32_bits(self.energy_threshold),
            f32_bits(self.matched_threshold),
            self.debounce_ticks,
            m.suspect_limit_ticks,
            m.estimator_stale_ticks,
            f32_bits(m.lost_axis_limit_rad),
            f32_bits(m.momentum_limit_nms),
            u32::from(m.min_cmgs),
        ]
    }

    /// The table of `words`, its values checked (gains and thresholds finite and
    /// positive, the debounce 1 to `FDI_MAX_WINDOW`, the mode bounds by
    /// [`ModeParams::validate`]).
    pub fn from_words(w: &[u32; PARAM_TABLE_WORDS]) -> Result<Self, Reject> {
        let [id, kp0, kp1, kp2, kd0, kd1, kd2, e, z, deb, sus, stale, lost, mom, cmgs] = *w;
        let f = from_f32_bits::<T>;
        let t = Self {
            id,
            kp_nm: Vector3::new(f(kp0), f(kp1), f(kp2)),
            kd_nms: Vector3::new(f(kd0), f(kd1), f(kd2)),
            energy_threshold: f(e),
            matched_threshold: f(z),
            debounce_ticks: deb,
            modes: ModeParams {
                suspect_limit_ticks: sus,
                estimator_stale_ticks: stale,
                lost_axis_limit_rad: f(lost),
                momentum_limit_nms: f(mom),
                min_cmgs: u8::try_from(cmgs).map_err(|_| Reject::TableInvalid)?,
            },
        };
        let pos = |x: T| x.is_finite() && x > T::zero();
        let ok = t.kp_nm.iter().chain(t.kd_nms.iter()).all(|x| pos(*x))
            && pos(t.energy_threshold)
            && pos(t.matched_threshold)
            && (1..=crate::consts::FDI_MAX_WINDOW as u32).contains(&t.debounce_ticks)
            && t.modes.validate().is_ok();
        if ok { Ok(t) } else { Err(Reject::TableInvalid) }
    }

    /// The CRC-32 of the canonical words.
    pub fn crc(&self) -> u32 {
        crc32_words(&self.to_words())
    }
}

/// CRC-32 (IEEE 802.3; module docs) of `words`' little-endian bytes. Bitwise: it runs
/// at a commit and at boot, not every tick, and needs no 1 KiB table in flash.
pub fn crc32_words(words: &[u32]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for w in words {
        for b in w.to_le_bytes() {
            crc ^= u32::from(b);
            for _ in 0..8 {
                let mask = (crc & 1).wrapping_neg();
                crc = (crc >> 1) ^ (0xEDB8_8320 & mask);
            }
        }
    }
    !crc
}

/// The staging side of the table (double buffering: the active values live in the
/// controller's parts).
#[derive(Debug, Clone, Copy, Default)]
pub struct TableLoad {
    /// The staging words, while a load is open.
    words: [u32; PARAM_TABLE_WORDS],
    /// Which words were written (bit per word).
    written: u32,
    open: bool,
}

impl TableLoad {
    /// Opens the staging table with `id` (a load in progress starts over).
    pub fn begin(&mut self, id: u32) {
        self.words = [0; PARAM_TABLE_WORDS];
        self.words[0] = id;
        self.written = 1;
        self.open = true;
    }

    /// Writes `cmd`'s words (checked in form).
    pub fn write(&mut self, cmd: &Command) -> Result<(), Reject> {
        if !self.open {
            return Err(Reject::TableNotOpen);
        }
        let start = usize::try_from(cmd.offset).map_err(|_| Reject::TableOffset)?;
        for (k, w) in cmd.words.iter().take(usize::from(cmd.count)).enumerate() {
            let i = start.saturating_add(k);
            let slot = self.words.get_mut(i).ok_or(Reject::TableOffset)?;
            *slot = *w;
            self.written |= 1u32.checked_shl(u32::try_from(i).unwrap_or(31)).unwrap_or(0);
        }
        Ok(())
    }

    /// Checks the staging table against `crc`: the table to activate. Closes the load
    /// whatever the outcome (a failed load starts again from `TableBegin`).
    pub fn commit<T: RealField + Copy>(&mut self, crc: u32) -> Result<ParamTable<T>, Reject> {
        if !self.open {
            return Err(Reject::TableNotOpen);
        }
        self.open = false;
        let all = (1u32 << PARAM_TABLE_WORDS) - 1;
        if self.written & all != all {
            return Err(Reject::TableIncomplete);
        }
        if crc32_words(&self.words) != crc {
            return Err(Reject::TableCrc);
        }
        ParamTable::from_words(&self.words)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_standard_check_value() {
        // The CRC-32 check value: "123456789" gives 0xCBF43926. Our words are
        // little-endian; pack the nine bytes into words and compare over the same bytes
        // by a byte-wise reference.
        fn crc_bytes(bytes: &[u8]) -> u32 {
            let mut crc = 0xFFFF_FFFFu32;
            for b in bytes {
                crc ^= u32::from(*b);
                for _ in 0..8 {
                    crc = if crc & 1 == 1 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
                }
            }
            !crc
        }
        assert_eq!(crc_bytes(b"123456789"), 0xCBF4_3926);
        // "12345678" as two little-endian words.
        let words = [u32::from_le_bytes(*b"1234"), u32::from_le_bytes(*b"5678")];
        assert_eq!(crc32_words(&words), crc_bytes(b"12345678"));
        assert_eq!(crc32_words(&[]), 0);
    }

    fn table() -> ParamTable<f64> {
        ParamTable {
            id: 7,
            kp_nm: Vector3::new(494.0, 444.0, 305.0),
            kd_nms: Vector3::new(688.0, 618.0, 425.0),
            energy_threshold: 208.0,
            matched_threshold: 11.0,
            debounce_ticks: 3,
            modes: ModeParams::default(),
        }
    }

    #[test]
    fn a_table_round_trips_through_its_words_and_a_load() {
        let t = table();
        let w = t.to_words();
        let back = ParamTable::<f64>::from_words(&w).unwrap();
        assert_eq!(back.to_words(), w);
        assert_eq!(back.crc(), t.crc());
        let mut load = TableLoad::default();
        load.begin(7);
        for (k, chunk) in w.chunks(4).enumerate() {
            load.write(&Command::table_write(4 * k as u32, chunk)).unwrap();
        }
        assert_eq!(load.commit::<f64>(t.crc()).map(|x| x.to_words()), Ok(w));
    }

    #[test]
    fn bad_loads_are_refused_with_their_reason() {
        let t = table();
        let w = t.to_words();
        let mut load = TableLoad::default();
        let write_all = |load: &mut TableLoad, w: &[u32]| {
            for (k, chunk) in w.chunks(4).enumerate() {
                load.write(&Command::table_write(4 * k as u32, chunk)).unwrap();
            }
        };
        assert_eq!(load.write(&Command::table_write(0, &w[..4])), Err(Reject::TableNotOpen));
        assert_eq!(load.commit::<f64>(0).err(), Some(Reject::TableNotOpen));
        load.begin(7);
        load.write(&Command::table_write(0, &w[..4])).unwrap();
        assert_eq!(load.commit::<f64>(t.crc()).err(), Some(Reject::TableIncomplete));
        // A wrong CRC (one bit off).
        load.begin(7);
        write_all(&mut load, &w);
        assert_eq!(load.commit::<f64>(t.crc() ^ 1).err(), Some(Reject::TableCrc));
        // A value out of range, with its right CRC.
        let mut bad = w;
        bad[4] = (-1.0f32).to_bits();
        load.begin(7);
        write_all(&mut load, &bad);
        assert_eq!(load.commit::<f64>(crc32_words(&bad)).err(), Some(Reject::TableInvalid));
        // Beyond the table, in form.
        assert_eq!(Command::table_write(12, &w[..4]).check(6), Err(Reject::TableOffset));
        assert_eq!(Command::table_write(0, &[]).check(6), Err(Reject::TableOffset));
    }

    #[test]
    fn form_checks() {
        assert_eq!(Command { opcode: 0, ..Command::default() }.check(6), Err(Reject::UnknownOpcode));
        assert_eq!(Command { opcode: 12, ..Command::default() }.check(6), Err(Reject::UnknownOpcode));
        assert_eq!(Command::fdi_reset(0).check(6), Err(Reject::BadStrut));
        assert_eq!(Command::fdi_reset(7).check(6), Err(Reject::BadStrut));
        assert_eq!(Command::fdi_reset(7).check(8), Ok(Opcode::FdiReset));
        assert_eq!(Command::sensor_reset(SensorRef::LoadCell(6)).check(6), Err(Reject::BadSensor));
        assert_eq!(Command::sensor_reset(SensorRef::LoadCell(5)).check(6), Ok(Opcode::SensorReset));
        assert_eq!(Command::sensor_reset(SensorRef::GimbalRate(0)).check(6), Err(Reject::BadSensor));
        assert_eq!(Command::sensor_inhibit(SensorRef::Length(0), true).check(6), Err(Reject::BadSensor));
        assert_eq!(Command::sensor_inhibit(SensorRef::StarTracker, true).check(6), Ok(Opcode::SensorInhibit));
        assert_eq!(Command::exit_safe(Mode::Safe).check(6), Err(Reject::BadMode));
        assert_eq!(Command::exit_safe(Mode::Degraded).check(6), Ok(Opcode::ExitSafe));
        assert_eq!(Command { count: 2, ..Command::dither(true) }.check(6), Err(Reject::BadValue));
        assert_eq!(Command::target([1.0, 0.0, 0.0, 0.0]).check(6), Ok(Opcode::Target));
        assert_eq!(Command::target([0.9, 0.0, 0.0, 0.0]).check(6), Err(Reject::BadValue));
        assert_eq!(Command::target([f64::NAN, 0.0, 0.0, 0.0]).check(6), Err(Reject::BadValue));
        let q = [0.5f64.sqrt(), 0.0, -(0.5f64.sqrt()), 0.0];
        assert_eq!(Command::target(q).target_wxyz(), q.map(|x| x as f32));
        for r in Reject::ALL {
            assert_eq!(Reject::from_code(r.code()), Some(r));
        }
        for o in Opcode::ALL {
            assert_eq!(Opcode::from_code(o as u8), Some(o));
        }
        assert_eq!(core::mem::size_of::<Command>(), 32);
    }

    #[test]
    fn the_queue_keeps_submission_order_time_tags_and_its_capacity() {
        let mut q = CommandQueue::new();
        assert_eq!(q.push(Command::dither(false).at(5), 10), Err(Reject::Expired));
        q.push(Command::fdi_reset(1).at(20), 10).unwrap();
        q.push(Command::fdi_reset(2), 10).unwrap();
        q.push(Command::fdi_reset(3).at(15), 10).unwrap();
        assert_eq!(q.pop_due(10).map(|c| c.arg), Some(2));
        assert_eq!(q.pop_due(10), None);
        assert_eq!(q.pop_due(19).map(|c| c.arg), Some(3));
        // Both due at 25: the one submitted first.
        q.push(Command::fdi_reset(4).at(21), 19).unwrap();
        assert_eq!(q.pop_due(25).map(|c| c.arg), Some(1));
        assert_eq!(q.pop_due(25).map(|c| c.arg), Some(4));
        assert!(q.is_empty());
        for k in 0..COMMAND_QUEUE_CAPACITY {
            q.push(Command::fdi_reset(1).at(100 + k as u64), 30).unwrap();
        }
        assert_eq!(q.push(Command::fdi_reset(1), 30), Err(Reject::QueueFull));
        let c = q.counters;
        assert_eq!((c.accepted, c.rejected, c.last_reject, c.last_reject_opcode), (12, 2, Reject::QueueFull.code(), 1));
    }
}
