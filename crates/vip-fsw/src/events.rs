//! The event log: typed, fixed-size events in a fixed-capacity ring buffer, drained
//! into telemetry by the caller.
//!
//! An [`Event`] is plain data (`#[repr(C)]`, `Copy`, no pointers, no text): the tick it
//! happened at, a [`Severity`], an [`EventCode`], the strut it concerns (its 1-based id,
//! [`NO_STRUT`] when none) and two numbers whose meaning the code fixes (table on
//! [`EventCode`]). Nothing here formats text: the onboard build sends the numbers, the
//! host decodes them (`fsw_sim::fsw::fdi_params::EventText`).
//!
//! **Stable IDs.** An [`EventCode`]'s number is its identity on the wire, in telemetry
//! archives and in ground tools' dictionaries: a code's number never changes and is never
//! reused; a new kind of event takes the next free number.
//!
//! **Full log: severity first.** [`EventLog::push`] on a full log makes room by evicting
//! the oldest event of the *lowest* severity held; an event less severe than everything
//! held is refused instead. Either way the lost event is returned and counted in
//! [`EventLog::overwritten`]. So a critical event is lost only to a newer critical one
//! (counted again in [`EventLog::critical_lost`]), never to a burst of warnings: when
//! the downlink falls behind, what the ground still sees is the most severe and, within a
//! severity, the newest. Nothing is lost silently and nothing panics (a zero-capacity log
//! counts every push as overwritten).
//!
//! **Throttling** (a log made with [`EventLog::with_throttle`]; off for
//! [`EventLog::new`]): at most `limit` events of one code that are not critical are
//! taken per window of `window_ticks` ticks (the window starts at the first event of the
//! code after the last window ended); the rest of the window's events of that code are
//! suppressed and counted per code ([`EventLog::suppressed`]). A sensor flapping every
//! tick thus costs `limit` entries a window, not the whole log. Critical events are never
//! throttled.
//!
//! **Why a hand-written ring, not `heapless::Deque`.** Cost is no reason: with the log
//! on a `Deque` (push: `push_back`, on a full log `pop_front` then `push_back`),
//! `firmware/run` measured the same worst tick, 20 440 instructions (the reconfigure
//! tick, which pushes events), as with this ring. The monitor tick's median stayed at
//! 5 840. Flash grew by 128 bytes and the controller by 8 bytes (8-entry log, before
//! the log's capacity became `EVENT_LOG_CAPACITY`). The ring stays because
//! `heapless::Deque::new` refuses `N = 0` at compile time, while this log's contract
//! includes the zero-capacity log: it stores nothing and counts every push as
//! overwritten (a `FaultAwareController<T, 0>` that keeps no events). A `Deque` would
//! also stop the log being `Copy`. The FDI's sample windows, which need no zero
//! capacity, are `heapless::Deque`s ([`fdi`](crate::fdi)).

use core::fmt;

use nalgebra::RealField;

use crate::consts::EVENT_LOG_CAPACITY;

/// Number of event codes (the last code's number): sizes the per-code throttle state.
pub const EVENT_CODES: usize = 16;

/// `Event::strut` of an event that concerns no particular strut.
pub const NO_STRUT: u8 = 0;

/// How much an event matters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
#[repr(u8)]
pub enum Severity {
    /// Normal operation (a mode change asked for, a sensor back).
    #[default]
    Info = 0,
    /// Something is off but the system copes (a suspect strut, a sensor fault).
    Warning = 1,
    /// A confirmed failure of the hardware.
    Critical = 2,
}

/// What happened. `values` of each code:
///
/// | code | `values[0]` | `values[1]` |
/// |---|---|---|
/// | `FaultDetected` | residual energy statistic (dimensionless, `sum r^2 / sigma_r^2`) | matched-filter statistic (sigmas) |
/// | `FaultIsolated` | kind: 1 fractured, 2 stuck ([`crate::fdi::FaultKind::code`]) | load-cell statistic (`sum f^2 / sigma_f^2`) |
/// | `FaultCleared` | residual energy statistic | 0 |
/// | `SensorFault` | kind ([`crate::fdi::SensorFaultKind::code`]) | the offending reading (m, N, or ticks stale) |
/// | `SensorRecovered` | 0 | 0 |
/// | `ModeChange` | new mode | old mode |
/// | `AxisLost` | x of the lost axis (unit, bus frame; the whole axis is in `FaultAwareTelemetry::lost_axes`) | y of the lost axis |
/// | `Overrun` | ticks missed | 0 |
/// | `EstimatorRejected` | what: 1 gyro implausible, 2 star outlier (gated), 3 star malformed | gyro: the reading, rad/s; star outlier: its normalised innovation, sigmas; else 0 |
/// | `EstimatorStatus` | new status ([`crate::estimator::EstimateStatus::code`]) | old status |
/// | `SensorIsolated` | finding ([`crate::sensor_ref::SensorFinding::code`]); `strut` is the sensor's code | the size of what was found (sensor units), or 0 |
/// | `CmgFault` | finding ([`crate::sensor_ref::CmgFinding::code`]); `strut` is the CMG's id | the size of what was found (rad/s), or 0 |
/// | `SafeEntry` | cause ([`crate::modes::SafeCause::code`]) | what tripped it (ticks, rad, or the CMGs left), 0 when commanded |
/// | `CommandRejected` | opcode ([`crate::commands::Opcode`]) | reason ([`crate::commands::Reject::code`]) |
/// | `CommandExecuted` | opcode | the command's first argument (strut, sensor code, mode, flag) |
/// | `TableActivated` | table id | its CRC-32, low 16 bits (`strut` holds 0) |
///
/// The codes (the `= n` below) are stable: see the [module docs](self).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum EventCode {
    /// A strut's force-law residual failed its test (kind not yet known).
    #[default]
    FaultDetected = 1,
    /// A strut's failure kind was identified (fractured or stuck).
    FaultIsolated = 2,
    /// A detected strut passed its tests again before isolation (not a fault).
    FaultCleared = 3,
    /// A strut sensor reads non-finite, out of range or stale (not a strut fault).
    SensorFault = 4,
    /// A strut sensor reads valid again after a sensor fault.
    SensorRecovered = 5,
    /// The controller changed mode.
    ModeChange = 6,
    /// An attitude axis can no longer be controlled.
    AxisLost = 7,
    /// A base tick slipped (frames missing from the sequence).
    Overrun = 8,
    /// The attitude estimator refused a sample (an implausible gyro reading, a star
    /// tracker outlier or malformed quaternion).
    EstimatorRejected = 9,
    /// The attitude estimate's status changed (valid, gyro-only, stale).
    EstimatorStatus = 10,
    /// A sensor's fault was isolated: `strut` carries the sensor's code
    /// ([`crate::sensor_ref::SensorRef::code`]), not a strut id.
    SensorIsolated = 11,
    /// A CMG's fault was isolated: `strut` carries the CMG's 1-based id.
    CmgFault = 12,
    /// The controller entered safe mode ([`crate::modes`]).
    SafeEntry = 13,
    /// A command was refused, at submission or when it came due.
    CommandRejected = 14,
    /// A command was executed.
    CommandExecuted = 15,
    /// A parameter table was activated at the start of a tick.
    TableActivated = 16,
}

impl EventCode {
    /// Every code, for decoders.
    pub const ALL: [EventCode; EVENT_CODES] = [
        EventCode::FaultDetected,
        EventCode::FaultIsolated,
        EventCode::FaultCleared,
        EventCode::SensorFault,
        EventCode::SensorRecovered,
        EventCode::ModeChange,
        EventCode::AxisLost,
        EventCode::Overrun,
        EventCode::EstimatorRejected,
        EventCode::EstimatorStatus,
        EventCode::SensorIsolated,
        EventCode::CmgFault,
        EventCode::SafeEntry,
        EventCode::CommandRejected,
        EventCode::CommandExecuted,
        EventCode::TableActivated,
    ];

    /// The wire code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The code from its wire value.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.iter().copied().find(|c| c.code() == code)
    }

    /// Its name (a static string, no formatting).
    pub fn name(self) -> &'static str {
        match self {
            EventCode::FaultDetected => "fault-detected",
            EventCode::FaultIsolated => "fault-isolated",
            EventCode::FaultCleared => "fault-cleared",
            EventCode::SensorFault => "sensor-fault",
            EventCode::SensorRecovered => "sensor-recovered",
            EventCode::ModeChange => "mode-change",
            EventCode::AxisLost => "axis-lost",
            EventCode::Overrun => "overrun",
            EventCode::EstimatorRejected => "estimator-rejected",
            EventCode::EstimatorStatus => "estimator-status",
            EventCode::SensorIsolated => "sensor-isolated",
            EventCode::CmgFault => "cmg-fault",
            EventCode::SafeEntry => "safe-entry",
            EventCode::CommandRejected => "command-rejected",
            EventCode::CommandExecuted => "command-executed",
            EventCode::TableActivated => "table-activated",
        }
    }
}

impl Severity {
    /// Its name (a static string, no formatting).
    pub fn name(self) -> &'static str {
        match self {
            Severity::Info => "info",
            Severity::Warning => "warning",
            Severity::Critical => "critical",
        }
    }
}

/// One event.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct Event<T> {
    /// Base tick it happened at.
    pub tick: u64,
    /// How much it matters.
    pub severity: Severity,
    /// What happened.
    pub code: EventCode,
    /// The strut, 1-based id; [`NO_STRUT`] if none.
    pub strut: u8,
    /// Two numbers, meaning per [`EventCode`].
    pub values: [T; 2],
}

impl<T: RealField + Copy> Event<T> {
    /// An event.
    pub fn new(tick: u64, severity: Severity, code: EventCode, strut: u8, values: [T; 2]) -> Self {
        Self { tick, severity, code, strut, values }
    }

    /// A blank event (storage filler, never reported).
    pub fn blank() -> Self {
        Self { tick: 0, severity: Severity::Info, code: EventCode::FaultDetected, strut: NO_STRUT, values: [T::zero(); 2] }
    }
}

/// Why an operation on the log did nothing useful.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DrainError {
    /// The output buffer has no room.
    NoRoom,
}

impl fmt::Display for DrainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DrainError::NoRoom => f.write_str("the output buffer has no room"),
        }
    }
}

impl core::error::Error for DrainError {}

/// A ring buffer of at most `N` events ([`EVENT_LOG_CAPACITY`] unless said otherwise),
/// oldest first. See the [module docs](self) for the full-log policy.
#[derive(Debug, Clone, Copy)]
pub struct EventLog<T, const N: usize = EVENT_LOG_CAPACITY> {
    buf: [Event<T>; N],
    /// Slot of the oldest event.
    head: usize,
    len: usize,
    pushed: u64,
    overwritten: u64,
    drained: u64,
    critical_lost: u64,
    throttle: Throttle,
}

/// Per-code throttle state (module docs, **Throttling**).
#[derive(Debug, Clone, Copy)]
struct Throttle {
    /// Events of a code taken per window; 0: no throttling.
    limit: u16,
    window_ticks: u32,
    /// Start tick of each code's window (low 32 bits: windows are compared by wrapping
    /// difference), events taken in it, suppressed in all.
    start: [u32; EVENT_CODES],
    taken: [u16; EVENT_CODES],
    suppressed: [u32; EVENT_CODES],
    /// Their sum (telemetry reads it every tick).
    total: u32,
}

impl<T: RealField + Copy, const N: usize> Default for EventLog<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

/// `(a + b) mod n`, 0 for `n = 0`, without overflow for `a, b < n`.
fn wrap(a: usize, b: usize, n: usize) -> usize {
    a.checked_add(b).and_then(|s| s.checked_rem(n)).unwrap_or(0)
}

impl<T: RealField + Copy, const N: usize> EventLog<T, N> {
    /// An empty log.
    pub fn new() -> Self {
        Self::with_throttle(0, 0)
    }

    /// An empty log taking at most `limit` non-critical events of one code per
    /// `window_ticks` ticks (module docs; `limit = 0` turns throttling off).
    pub fn with_throttle(limit: u16, window_ticks: u32) -> Self {
        let throttle =
            Throttle { limit, window_ticks, start: [0; EVENT_CODES], taken: [0; EVENT_CODES], suppressed: [0; EVENT_CODES], total: 0 };
        Self { buf: [Event::blank(); N], head: 0, len: 0, pushed: 0, overwritten: 0, drained: 0, critical_lost: 0, throttle }
    }

    /// Critical events lost to newer critical ones (a full log of criticals).
    pub fn critical_lost(&self) -> u64 {
        self.critical_lost
    }

    /// Events of `code` suppressed by the throttle.
    pub fn suppressed(&self, code: EventCode) -> u32 {
        self.throttle.suppressed.get(usize::from(code.code()).wrapping_sub(1)).copied().unwrap_or(0)
    }

    /// Events of every code suppressed by the throttle.
    pub fn suppressed_total(&self) -> u32 {
        self.throttle.total
    }

    /// Whether the throttle takes `event` (module docs); counts it if not.
    fn admit(&mut self, event: &Event<T>) -> bool {
        let t = &mut self.throttle;
        if t.limit == 0 || event.severity == Severity::Critical {
            return true;
        }
        let k = usize::from(event.code.code()).wrapping_sub(1);
        let (Some(start), Some(taken), Some(suppressed)) = (t.start.get_mut(k), t.taken.get_mut(k), t.suppressed.get_mut(k)) else {
            return true;
        };
        let now = (event.tick & 0xffff_ffff) as u32;
        if *taken == 0 || now.wrapping_sub(*start) >= t.window_ticks {
            *start = now;
            *taken = 0;
        }
        if *taken >= t.limit {
            *suppressed = suppressed.saturating_add(1);
            t.total = t.total.saturating_add(1);
            return false;
        }
        *taken = taken.saturating_add(1);
        true
    }

    /// Capacity `N`.
    pub const fn capacity(&self) -> usize {
        N
    }

    /// Events held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True if it holds no event.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Events pushed since creation (saturating).
    pub fn pushed(&self) -> u64 {
        self.pushed
    }

    /// Events lost to a full log (evicted, or refused as the least severe) since
    /// creation (saturating).
    pub fn overwritten(&self) -> u64 {
        self.overwritten
    }

    /// Events handed out by [`drain`](Self::drain) since creation (saturating).
    pub fn drained(&self) -> u64 {
        self.drained
    }

    /// Appends `event`, unless the throttle suppresses it (counted, `None`). On a full
    /// log the oldest event of the lowest severity held is evicted, or `event` itself is
    /// refused when it is less severe than everything held (module docs); the lost event
    /// is counted and returned. Otherwise `None`.
    pub fn push(&mut self, event: Event<T>) -> Option<Event<T>> {
        self.pushed = self.pushed.saturating_add(1);
        if !self.admit(&event) {
            return None;
        }
        if N == 0 {
            self.overwritten = self.overwritten.saturating_add(1);
            return Some(event);
        }
        let mut lost = None;
        if self.len >= N {
            // The lowest severity held, and its oldest event (logical index from the head).
            let mut victim = (Severity::Critical, 0usize);
            for (k, e) in self.iter().enumerate() {
                if k == 0 || e.severity < victim.0 {
                    victim = (e.severity, k);
                }
            }
            self.overwritten = self.overwritten.saturating_add(1);
            if event.severity < victim.0 {
                return Some(event);
            }
            if victim.0 == Severity::Critical {
                self.critical_lost = self.critical_lost.saturating_add(1);
            }
            lost = self.buf.get(wrap(self.head, victim.1, N)).copied();
            // Close the gap: the events older than the victim move one slot up.
            for k in (0..victim.1).rev() {
                let from = self.buf.get(wrap(self.head, k, N)).copied();
                if let (Some(e), Some(to)) = (from, self.buf.get_mut(wrap(self.head, k.saturating_add(1), N))) {
                    *to = e;
                }
            }
            self.head = wrap(self.head, 1, N);
            self.len = self.len.saturating_sub(1);
        }
        let slot = wrap(self.head, self.len, N);
        if let Some(s) = self.buf.get_mut(slot) {
            *s = event;
        }
        self.len = self.len.saturating_add(1);
        lost
    }

    /// Moves the oldest events into `out`, as many as fit; returns how many. The rest
    /// stay for the next call.
    pub fn drain(&mut self, out: &mut [Event<T>]) -> usize {
        let n = out.len().min(self.len);
        for (k, o) in out.iter_mut().take(n).enumerate() {
            if let Some(e) = self.buf.get(wrap(self.head, k, N)) {
                *o = *e;
            }
        }
        self.head = wrap(self.head, n, N);
        self.len = self.len.saturating_sub(n);
        self.drained = self.drained.saturating_add(n as u64);
        n
    }

    /// Like [`drain`](Self::drain), but an empty `out` with events waiting is an error.
    pub fn try_drain(&mut self, out: &mut [Event<T>]) -> Result<usize, DrainError> {
        if out.is_empty() && !self.is_empty() { Err(DrainError::NoRoom) } else { Ok(self.drain(out)) }
    }

    /// The events held, oldest first (not removed).
    pub fn iter(&self) -> impl Iterator<Item = &Event<T>> + '_ {
        (0..self.len).filter_map(move |k| self.buf.get(wrap(self.head, k, N)))
    }

    /// Drops every event held (counters kept).
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    extern crate std;

    fn ev(tick: u64) -> Event<f64> {
        Event::new(tick, Severity::Warning, EventCode::FaultDetected, 1, [tick as f64, 0.0])
    }

    #[test]
    fn push_drain_in_order() {
        let mut log = EventLog::<f64, 4>::new();
        assert!(log.is_empty());
        for t in 0..3 {
            assert_eq!(log.push(ev(t)), None);
        }
        let mut out = [Event::blank(); 2];
        assert_eq!(log.drain(&mut out), 2);
        assert_eq!([out[0].tick, out[1].tick], [0, 1]);
        assert_eq!(log.len(), 1);
        assert_eq!(log.drain(&mut out), 1);
        assert_eq!(out[0].tick, 2);
        assert_eq!((log.pushed(), log.drained(), log.overwritten()), (3, 3, 0));
    }

    #[test]
    fn wraparound_overwrites_oldest_and_counts() {
        let mut log = EventLog::<f64, 4>::new();
        for t in 0..4 {
            assert_eq!(log.push(ev(t)), None);
        }
        // Full: each push hands back the oldest.
        assert_eq!(log.push(ev(4)).map(|e| e.tick), Some(0));
        assert_eq!(log.push(ev(5)).map(|e| e.tick), Some(1));
        assert_eq!(log.overwritten(), 2);
        let ticks: [u64; 4] = core::array::from_fn(|k| log.iter().nth(k).map_or(99, |e| e.tick));
        assert_eq!(ticks, [2, 3, 4, 5]);
        // Drain across the wrap point, then refill: order is kept.
        let mut out = [Event::blank(); 3];
        assert_eq!(log.drain(&mut out), 3);
        assert_eq!([out[0].tick, out[1].tick, out[2].tick], [2, 3, 4]);
        for t in 6..9 {
            assert_eq!(log.push(ev(t)), None);
        }
        let mut all = [Event::blank(); 8];
        assert_eq!(log.drain(&mut all), 4);
        assert_eq!([all[0].tick, all[1].tick, all[2].tick, all[3].tick], [5, 6, 7, 8]);
        assert!(log.is_empty());
        assert_eq!((log.pushed(), log.drained(), log.overwritten()), (9, 7, 2));
    }

    #[test]
    fn zero_capacity_and_empty_buffer() {
        let mut log = EventLog::<f32, 0>::new();
        assert!(log.push(Event::blank()).is_some());
        assert_eq!((log.len(), log.overwritten()), (0, 1));
        let mut out: [Event<f32>; 0] = [];
        assert_eq!(log.drain(&mut out), 0);
        let mut log = EventLog::<f32, 2>::new();
        log.push(Event::blank());
        assert_eq!(log.try_drain(&mut out), Err(DrainError::NoRoom));
        log.clear();
        assert_eq!(log.try_drain(&mut out), Ok(0));
    }

    fn sev(tick: u64, severity: Severity, code: EventCode) -> Event<f64> {
        Event::new(tick, severity, code, 1, [tick as f64, 0.0])
    }

    /// The case at the firmware's capacity: a few critical events, then a burst
    /// of warnings and infos (each tick, far more than the log holds, no drain): every
    /// critical is still there, oldest first, and each lost event was counted.
    #[test]
    fn a_burst_of_low_severity_events_never_displaces_a_critical_one() {
        let mut log = EventLog::<f64, EVENT_LOG_CAPACITY>::new();
        let criticals = [3u64, 7, 11];
        for t in 0..20u64 {
            if criticals.contains(&t) {
                assert_eq!(log.push(sev(t, Severity::Critical, EventCode::FaultIsolated)), None);
            }
        }
        let mut pushed = criticals.len() as u64;
        for t in 20..2000u64 {
            let severity = if t % 3 == 0 { Severity::Info } else { Severity::Warning };
            let lost = log.push(sev(t, severity, EventCode::SensorFault));
            pushed += 1;
            if let Some(e) = lost {
                assert_ne!(e.severity, Severity::Critical, "tick {t}: a critical was lost");
            }
        }
        let held: std::vec::Vec<_> = log.iter().filter(|e| e.severity == Severity::Critical).map(|e| e.tick).collect();
        assert_eq!(held, criticals);
        assert_eq!(log.len(), EVENT_LOG_CAPACITY);
        assert_eq!(log.overwritten(), pushed - EVENT_LOG_CAPACITY as u64);
        assert_eq!(log.critical_lost(), 0);
        // The rest of the log is the newest warnings (infos went first).
        assert!(log.iter().filter(|e| e.severity != Severity::Critical).all(|e| e.severity == Severity::Warning && e.tick > 1900));
        // Drained, the criticals come out first (oldest first), then the warnings in order.
        let mut out = [Event::blank(); EVENT_LOG_CAPACITY];
        assert_eq!(log.drain(&mut out), EVENT_LOG_CAPACITY);
        assert_eq!([out[0].tick, out[1].tick, out[2].tick], criticals);
        assert!(out.windows(2).all(|w| w[0].tick < w[1].tick));
    }

    #[test]
    fn a_critical_is_evicted_only_by_a_newer_critical_and_counted() {
        let mut log = EventLog::<f64, 4>::new();
        for t in 0..4 {
            log.push(sev(t, Severity::Critical, EventCode::AxisLost));
        }
        // A warning is refused (less severe than everything held).
        assert_eq!(log.push(sev(9, Severity::Warning, EventCode::SensorFault)).map(|e| e.tick), Some(9));
        assert_eq!(log.critical_lost(), 0);
        // A newer critical evicts the oldest critical.
        assert_eq!(log.push(sev(10, Severity::Critical, EventCode::AxisLost)).map(|e| e.tick), Some(0));
        assert_eq!(log.critical_lost(), 1);
        assert_eq!(log.overwritten(), 2);
        let ticks: std::vec::Vec<u64> = log.iter().map(|e| e.tick).collect();
        assert_eq!(ticks, [1, 2, 3, 10]);
    }

    #[test]
    fn eviction_in_the_middle_keeps_the_order_across_the_wrap() {
        let mut log = EventLog::<f64, 4>::new();
        // Wrap the ring first.
        for t in 0..3 {
            log.push(sev(t, Severity::Warning, EventCode::SensorFault));
        }
        let mut out = [Event::blank(); 2];
        log.drain(&mut out);
        log.push(sev(3, Severity::Critical, EventCode::AxisLost));
        log.push(sev(4, Severity::Info, EventCode::SensorRecovered));
        log.push(sev(5, Severity::Warning, EventCode::SensorFault));
        // Held: 2 (W), 3 (C), 4 (I), 5 (W). A warning evicts the info at tick 4.
        assert_eq!(log.push(sev(6, Severity::Warning, EventCode::SensorFault)).map(|e| e.tick), Some(4));
        let ticks: std::vec::Vec<u64> = log.iter().map(|e| e.tick).collect();
        assert_eq!(ticks, [2, 3, 5, 6]);
        // Then the oldest warning (tick 2).
        assert_eq!(log.push(sev(7, Severity::Warning, EventCode::SensorFault)).map(|e| e.tick), Some(2));
        let ticks: std::vec::Vec<u64> = log.iter().map(|e| e.tick).collect();
        assert_eq!(ticks, [3, 5, 6, 7]);
    }

    #[test]
    fn the_throttle_takes_limit_events_per_code_and_window_and_counts_the_rest() {
        let mut log = EventLog::<f64, 64>::with_throttle(3, 100);
        // One flapping code every tick for 250 ticks, another code at ticks 0 and 50.
        for t in 0..250u64 {
            log.push(sev(t, Severity::Warning, EventCode::SensorFault));
            if t % 50 == 0 {
                log.push(sev(t, Severity::Info, EventCode::SensorRecovered));
            }
        }
        // Windows start at 0, 100, 200: three events taken in each.
        let taken: std::vec::Vec<u64> = log.iter().filter(|e| e.code == EventCode::SensorFault).map(|e| e.tick).collect();
        assert_eq!(taken, [0, 1, 2, 100, 101, 102, 200, 201, 202]);
        assert_eq!(log.suppressed(EventCode::SensorFault), 250 - 9);
        // Its own window: two events a window, under the limit, none suppressed.
        assert_eq!(log.suppressed(EventCode::SensorRecovered), 0);
        assert_eq!(log.suppressed_total(), 241);
        // Critical events pass whatever the count.
        for t in 0..10 {
            assert_eq!(log.push(sev(300 + t, Severity::Critical, EventCode::FaultIsolated)), None);
        }
        assert_eq!(log.suppressed(EventCode::FaultIsolated), 0);
    }

    #[test]
    fn codes_round_trip() {
        for c in EventCode::ALL {
            assert_eq!(EventCode::from_code(c.code()), Some(c));
            assert!(!c.name().is_empty());
        }
        assert_eq!(EventCode::from_code(0), None);
        // The stable numbers: 1 to EVENT_CODES in order, none skipped or reused.
        for (k, c) in EventCode::ALL.iter().enumerate() {
            assert_eq!(usize::from(c.code()), k + 1);
        }
        assert_eq!(EventCode::TableActivated.code(), 16);
        assert!(Severity::Critical > Severity::Warning);
    }
}
