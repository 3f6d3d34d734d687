//! Coverage-guided fuzzing of `FaultAwareController` (`f32` and `f64`, the same input
//! through both) with arbitrary sequences of sensor frames decoded from the fuzzer's
//! bytes. The contract checked after every step, for any input: no panic, every
//! command finite, every gimbal-rate command within the rate limit, every strut-force
//! command within the monitor's excitation (dither plus the heave preload at its
//! deepest), the command answering the frame's tick; the event log drains. The
//! parameters are the firmware's (the reference configuration, `build.rs`).
//!
//! Input format (`docs/fuzzing.md`), a sequence of frames until the bytes run out:
//!
//! ```text
//!   frame  = op flags field*35 [command]    (the command when op's tick bits are 3)
//!   op     = bits 0-2 tick: 0-2 next, 3 next with a command, 4 repeated, 5 back by u8,
//!                           6 forward by 1 + u16 (a gap), 7 any u64;   bits 3-7: the frame
//!                           is stepped again that many times (ticks one apart), so that
//!                           windows fill on short inputs
//!   command = sel opcode arg count offset:u8 word*4:u32     submitted before the frame
//!            sel bits 0-1 time tag: 0 none, 1 tick + sel>>2, 2 tick - sel>>2 (expired),
//!            3 any u64 (8 more bytes); opcode, arg, count as they come (any byte: unknown
//!            opcodes, bad struts, bad flags); a `target` with count bit 7 set carries the
//!            unit quaternion of its four words read as i32; a `table-commit` with count
//!            bit 7 set carries the CRC-32 of the words this input wrote, so good tables
//!            are activated too
//!   flags  = bit 0 star, 1 bus gyro, 2 up gyro, 3 struts fresh;
//!            bits 4-7: 0 the configured strut count, else that value minus one (0 to 14)
//!   field  = tag payload: tag % 8 = 0-3 plausible (typical + spread * i8 / 127), 4 implausible
//!            (-1^(tag bit 3) * scale * 10^(i8 / 4): 1e-32 to 1e32 times the typical value, or
//!            the spread where that is 0), 5 raw f64 bits (8 bytes: NaN, infinities,
//!            subnormals, anything), 6 a special (NaN, +-inf, +-0, smallest normal and
//!            subnormals of f64 and f32, +-f64::MAX, beyond f32::MAX), 7 the field's
//!            previous value (no payload)
//! ```
//!
//! Field order, typical value and spread: time (the tick's time, 1 ms), star quaternion
//! (4: identity, 1e-3), bus rate and up rate (3 + 3: 0, 1 mrad/s), strut lengths (8: the
//! natural lengths, 1 mm), strut forces (8: 0, 1 N), gimbal angles (4: 0.1 rad, 0.1 rad),
//! gimbal rates (4: 0, 0.1 rad/s).
#![no_main]

use libfuzzer_sys::fuzz_target;
use nalgebra::RealField;
use vip_fsw::commands::{Command, Opcode, PARAM_TABLE_WORDS, crc32_words};
use vip_fsw::consts::{MAX_STRUTS, NUM_CMGS};
use vip_fsw::events::Event;
use vip_fsw::{FaultAwareController, FaultAwareParams, SensorFrame};

mod params_f32 {
    include!(concat!(env!("OUT_DIR"), "/params_f32.rs"));
}
mod params_f64 {
    include!(concat!(env!("OUT_DIR"), "/params_f64.rs"));
}

/// Values decoded per frame (see the field order in the module note).
const FIELDS: usize = 1 + 4 + 3 + 3 + MAX_STRUTS + MAX_STRUTS + NUM_CMGS + NUM_CMGS;

fuzz_target!(|data: &[u8]| {
    drive(&params_f32::params(), data);
    drive(&params_f64::params(), data);
});

/// The fuzzer's bytes, read front to back; `None` once they run out.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> Option<u8> {
        let (&b, rest) = self.0.split_first()?;
        self.0 = rest;
        Some(b)
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.array::<4>()?))
    }
    fn array<const N: usize>(&mut self) -> Option<[u8; N]> {
        let (head, rest) = self.0.split_first_chunk::<N>()?;
        self.0 = rest;
        Some(*head)
    }
}

/// Decodes frames: the tick clock and each field's previous value.
struct Decoder {
    tick: u64,
    /// Base period, s (the time field's typical value is `tick * dt_s`).
    dt_s: f64,
    typical: [f64; FIELDS],
    spread: [f64; FIELDS],
    previous: [f64; FIELDS],
    n_struts: u8,
    /// The frame just decoded is followed by a command.
    command_follows: bool,
    /// The table words this input's `table-write`s staged, for a commit with the right CRC.
    table: [u32; PARAM_TABLE_WORDS],
}

impl Decoder {
    fn new<T: RealField + Copy>(p: &FaultAwareParams<T>) -> Self {
        let f = |x: T| nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN);
        let (mut typical, mut spread) = ([0.0; FIELDS], [0.0; FIELDS]);
        let mut k = 0;
        let mut put = |xs: &[f64], s: f64| {
            for &x in xs {
                typical[k] = x;
                spread[k] = s;
                k += 1;
            }
        };
        put(&[0.0], 1e-3);
        put(&[1.0, 0.0, 0.0, 0.0], 1e-3);
        put(&[0.0; 6], 1e-3);
        put(&p.fdi.struts.map(|s| f(s.natural_length_m)), 1e-3);
        put(&[0.0; MAX_STRUTS], 1.0);
        put(&[0.1; NUM_CMGS], 0.1);
        put(&[0.0; NUM_CMGS], 0.1);
        let dt_s = 1.0 / f(p.base.base_rate_hz);
        Self {
            tick: 0,
            dt_s,
            typical,
            spread,
            previous: typical,
            n_struts: p.fdi.n_struts,
            command_follows: false,
            table: [0; PARAM_TABLE_WORDS],
        }
    }

    fn value(&mut self, r: &mut Bytes<'_>, i: usize) -> Option<f64> {
        let typical = if i == 0 { self.tick as f64 * self.dt_s } else { self.typical[i] };
        let spread = self.spread[i];
        let tag = r.u8()?;
        let v = match tag % 8 {
            0..=3 => typical + spread * f64::from(r.u8()? as i8) / 127.0,
            4 => {
                let sign = if tag & 8 == 0 { 1.0 } else { -1.0 };
                let scale = if typical == 0.0 { spread } else { typical };
                sign * scale * 10f64.powf(f64::from(r.u8()? as i8) / 4.0)
            }
            5 => f64::from_bits(u64::from_le_bytes(r.array::<8>()?)),
            6 => {
                const SPECIAL: [f64; 12] = [
                    f64::NAN,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    0.0,
                    -0.0,
                    f64::MIN_POSITIVE,
                    5e-324,
                    1e-40,
                    f64::MAX,
                    f64::MIN,
                    1e39,
                    -1e39,
                ];
                SPECIAL[usize::from(r.u8()?) % SPECIAL.len()]
            }
            _ => self.previous[i],
        };
        self.previous[i] = v;
        Some(v)
    }

    /// The next frame and how many times to step it (ticks one apart after the first).
    fn frame<T: RealField + Copy>(&mut self, r: &mut Bytes<'_>) -> Option<(SensorFrame<T>, u32)> {
        let op = r.u8()?;
        self.command_follows = op & 7 == 3;
        self.tick = match op & 7 {
            0..=3 => self.tick.wrapping_add(1),
            4 => self.tick,
            5 => self.tick.saturating_sub(u64::from(r.u8()?)),
            6 => self.tick.saturating_add(1 + u64::from(u16::from_le_bytes(r.array::<2>()?))),
            _ => u64::from_le_bytes(r.array::<8>()?),
        };
        let repeats = u32::from(op >> 3);
        let flags = r.u8()?;
        let mut v = [0.0; FIELDS];
        for (i, x) in v.iter_mut().enumerate() {
            *x = self.value(r, i)?;
        }
        let c = |x: f64| nalgebra::convert::<f64, T>(x);
        let mut k = 0;
        let mut take = || {
            let x = c(v[k]);
            k += 1;
            x
        };
        let mut f = SensorFrame::<T> {
            tick: self.tick,
            time_s: take(),
            star_fresh: flags & 1 != 0,
            bus_gyro_fresh: flags & 2 != 0,
            up_gyro_fresh: flags & 4 != 0,
            struts_fresh: flags & 8 != 0,
            n_struts: match flags >> 4 {
                0 => self.n_struts,
                n => n - 1,
            },
            ..SensorFrame::default()
        };
        f.star_q_inertial_from_bus = core::array::from_fn(|_| take());
        f.omega_bus_rad_s = core::array::from_fn(|_| take());
        f.omega_up_rad_s = core::array::from_fn(|_| take());
        f.strut_length_m = core::array::from_fn(|_| take());
        f.strut_force_n = core::array::from_fn(|_| take());
        f.gimbal_angle_rad = core::array::from_fn(|_| take());
        f.gimbal_rate_rad_s = core::array::from_fn(|_| take());
        Some((f, repeats))
    }
}

impl Decoder {
    /// A command to submit at `tick` (module note: `command`).
    fn command(&mut self, r: &mut Bytes<'_>, tick: u64) -> Option<Command> {
        let sel = r.u8()?;
        let at_tick = match sel & 3 {
            0 => 0,
            1 => tick.saturating_add(u64::from(sel >> 2)),
            2 => tick.saturating_sub(u64::from(sel >> 2)),
            _ => u64::from_le_bytes(r.array::<8>()?),
        };
        let (opcode, arg, count, offset) = (r.u8()?, r.u8()?, r.u8()?, u32::from(r.u8()?));
        let mut words = [0u32; 4];
        for w in &mut words {
            *w = r.u32()?;
        }
        let cmd = Command { at_tick, opcode, arg, count, pad: 0, offset, words };
        if opcode == Opcode::Target as u8 && count & 0x80 != 0 {
            let q = words.map(|w| f64::from(w as i32));
            let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n > 0.0 {
                return Some(Command::target(q.map(|x| x / n)).at(at_tick));
            }
        }
        if opcode == Opcode::TableWrite as u8 {
            for (i, w) in words.iter().take(usize::from(count.min(4))).enumerate() {
                if let Some(slot) = self.table.get_mut(offset as usize + i) {
                    *slot = *w;
                }
            }
        }
        if opcode == Opcode::TableCommit as u8 && count & 0x80 != 0 {
            return Some(Command::table_commit(crc32_words(&self.table)).at(at_tick));
        }
        Some(cmd)
    }
}

/// The bounds of the contract, from the parameters.
struct Bounds {
    gimbal_rate_rad_s: f64,
    strut_force_n: f64,
}

impl Bounds {
    fn new<T: RealField + Copy>(p: &FaultAwareParams<T>) -> Self {
        let f = |x: T| nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN);
        let pre = &p.fdi.preload;
        let preload_max = pre.pattern_n.iter().fold(0.0f64, |m, &x| m.max(f(x).abs())) * (1.0 + f(pre.depth));
        // 1e-6 relative: the rounding of the limit's own arithmetic in f32.
        Self {
            gimbal_rate_rad_s: f(p.base.cmg.gimbal_rate_limit_rad_s) * (1.0 + 1e-6),
            strut_force_n: (f(p.fdi.dither.amplitude_n) + preload_max) * (1.0 + 1e-6),
        }
    }
}

fn drive<T: RealField + Copy>(p: &FaultAwareParams<T>, data: &[u8]) {
    let mut ctl = FaultAwareController::<T>::new(p).expect("the firmware's parameters are valid");
    let bounds = Bounds::new(p);
    let mut decoder = Decoder::new(p);
    let mut r = Bytes(data);
    let mut events = [Event::<T>::blank(); 4];
    while let Some((mut frame, repeats)) = decoder.frame::<T>(&mut r) {
        if decoder.command_follows {
            let Some(cmd) = decoder.command(&mut r, frame.tick) else { break };
            submit(&mut ctl, cmd, frame.tick);
        }
        for n in 0..=repeats {
            if n > 0 {
                decoder.tick = decoder.tick.wrapping_add(1);
                frame.tick = decoder.tick;
            }
            let cmd = ctl.step(&frame);
            check(&bounds, &frame, &cmd);
            while ctl.drain_events(&mut events) > 0 {}
        }
    }
}

/// Submits `cmd` and checks the answer against the counters: an acceptance counts once
/// in `accepted`, a refusal once in `rejected` with its reason as the last one.
fn submit<T: RealField + Copy>(ctl: &mut FaultAwareController<T>, cmd: Command, now_tick: u64) {
    let before = ctl.telemetry().commands;
    let result = ctl.submit(cmd, now_tick);
    let after = ctl.telemetry().commands;
    match result {
        Ok(()) => assert_eq!(
            (after.accepted, after.rejected),
            (before.accepted.saturating_add(1), before.rejected),
            "accepted {cmd:?} not counted once"
        ),
        Err(why) => {
            assert_eq!((after.accepted, after.rejected), (before.accepted, before.rejected.saturating_add(1)), "refused {cmd:?} ({why})");
            assert_eq!(after.last_reject, why.code(), "the last reject of {cmd:?}");
        }
    }
}

fn check<T: RealField + Copy>(b: &Bounds, frame: &SensorFrame<T>, cmd: &vip_fsw::ActuatorCommand<T>) {
    let f = |x: T| nalgebra::try_convert::<T, f64>(x).unwrap_or(f64::NAN);
    assert!(cmd.is_finite(), "non-finite command {cmd:?} for {frame:?}");
    assert_eq!(cmd.tick, frame.tick, "the command answers another tick");
    for &g in &cmd.gimbal_rate_cmd_rad_s {
        assert!(f(g).abs() <= b.gimbal_rate_rad_s, "gimbal rate {g:?} above the limit {} for {frame:?}", b.gimbal_rate_rad_s);
    }
    for &u in &cmd.strut_force_cmd_n {
        assert!(f(u).abs() <= b.strut_force_n, "strut force {u:?} above {} for {frame:?}", b.strut_force_n);
    }
}
