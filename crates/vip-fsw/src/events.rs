//! The event log: typed, fixed-size events in a fixed-capacity ring buffer, drained
//! into telemetry by the caller.
//!
//! An [`Event`] is plain data (`#[repr(C)]`, `Copy`, no pointers, no text): the tick it
//! happened at, a [`Severity`], an [`EventCode`], the strut it concerns (its 1-based id,
//! [`NO_STRUT`] when none) and two numbers whose meaning the code fixes (table on
//! [`EventCode`]). Nothing here formats text: the onboard build sends the numbers, the
//! host decodes them (`fsw_sim::fsw::fdi_params::EventText`).
//!
//! **Full log.** [`EventLog::push`] on a full log overwrites the oldest event, returns
//! it to the caller and counts it in [`EventLog::overwritten`]. Why overwrite rather than
//! refuse: the log is drained to telemetry every cycle, so it fills only when the
//! downlink is not keeping up, and then the newest events (the fault that just happened,
//! the mode the controller just took) are the ones the ground and the controller need;
//! the count tells the ground exactly how many older ones it lost. Nothing is lost
//! silently and nothing panics (a zero-capacity log counts every push as overwritten).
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
}

impl EventCode {
    /// Every code, for decoders.
    pub const ALL: [EventCode; 12] = [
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
        Self { buf: [Event::blank(); N], head: 0, len: 0, pushed: 0, overwritten: 0, drained: 0 }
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

    /// Events lost to a full log (the oldest, overwritten) since creation (saturating).
    pub fn overwritten(&self) -> u64 {
        self.overwritten
    }

    /// Events handed out by [`drain`](Self::drain) since creation (saturating).
    pub fn drained(&self) -> u64 {
        self.drained
    }

    /// Appends `event`. On a full log the oldest event is overwritten, counted and
    /// returned; otherwise `None`.
    pub fn push(&mut self, event: Event<T>) -> Option<Event<T>> {
        self.pushed = self.pushed.saturating_add(1);
        if N == 0 {
            self.overwritten = self.overwritten.saturating_add(1);
            return Some(event);
        }
        if self.len < N {
            let slot = wrap(self.head, self.len, N);
            if let Some(s) = self.buf.get_mut(slot) {
                *s = event;
            }
            self.len = self.len.saturating_add(1);
            None
        } else {
            // Full: the oldest slot takes the new event and the head moves on.
            let old = self.buf.get_mut(self.head).map(|s| core::mem::replace(s, event));
            self.head = wrap(self.head, 1, N);
            self.overwritten = self.overwritten.saturating_add(1);
            old
        }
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

    #[test]
    fn codes_round_trip() {
        for c in EventCode::ALL {
            assert_eq!(EventCode::from_code(c.code()), Some(c));
            assert!(!c.name().is_empty());
        }
        assert_eq!(EventCode::from_code(0), None);
        assert!(Severity::Critical > Severity::Warning);
    }
}
