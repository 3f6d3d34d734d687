//! What the strut FDI decides and reports: failure kinds, strut-sensor fault kinds, the
//! decision on each strut, its report and the frame-level counters.

use nalgebra::RealField;

use crate::sensor_ref::{SensorFinding, SensorRef};

/// A strut failure kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum FaultKind {
    /// Transmits no force.
    Fractured = 1,
    /// Length frozen.
    Stuck = 2,
    /// A passive spring and damper: the actuator's force is gone.
    ActuatorLost = 3,
    /// Part of the axial stiffness lost.
    StiffnessLoss = 4,
    /// Part of the axial damping lost.
    DampingLoss = 5,
}

impl FaultKind {
    /// Wire code (`FaultIsolated` event `values[0]`).
    pub fn code(self) -> u8 {
        self as u8
    }

    /// From the wire code.
    pub fn from_code(code: u8) -> Option<Self> {
        [FaultKind::Fractured, FaultKind::Stuck, FaultKind::ActuatorLost, FaultKind::StiffnessLoss, FaultKind::DampingLoss]
            .into_iter()
            .find(|k| k.code() == code)
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            FaultKind::Fractured => "fractured",
            FaultKind::Stuck => "stuck",
            FaultKind::ActuatorLost => "actuator-lost",
            FaultKind::StiffnessLoss => "stiffness-loss",
            FaultKind::DampingLoss => "damping-loss",
        }
    }
}

/// A strut sensor fault kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum SensorFaultKind {
    /// A reading is NaN or infinite.
    NonFinite = 1,
    /// `|l - l0|` beyond stroke plus margin.
    LengthOutOfRange = 2,
    /// `|f|` beyond the configured maximum.
    ForceOutOfRange = 3,
    /// No fresh strut sample for more than `stale_limit_ticks`.
    Stale = 4,
}

impl SensorFaultKind {
    /// Wire code (`SensorFault` event `values[0]`).
    pub fn code(self) -> u8 {
        self as u8
    }

    /// From the wire code.
    pub fn from_code(code: u8) -> Option<Self> {
        [Self::NonFinite, Self::LengthOutOfRange, Self::ForceOutOfRange, Self::Stale].into_iter().find(|k| k.code() == code)
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            SensorFaultKind::NonFinite => "non-finite",
            SensorFaultKind::LengthOutOfRange => "length-out-of-range",
            SensorFaultKind::ForceOutOfRange => "force-out-of-range",
            SensorFaultKind::Stale => "stale",
        }
    }
}

/// The FDI's decision on one strut.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum StrutDecision {
    /// Tests pass (or not enough samples yet).
    #[default]
    Healthy = 0,
    /// Detected, kind not yet isolated.
    Suspect = 1,
    /// Isolated: fractured (latched).
    Fractured = 2,
    /// Isolated: stuck (latched).
    Stuck = 3,
    /// Its sensors are faulty: the strut cannot be judged (not a strut fault).
    SensorFault = 4,
    /// Isolated: actuator lost (latched).
    ActuatorLost = 5,
    /// Isolated: stiffness loss (latched).
    StiffnessLoss = 6,
    /// Isolated: damping loss (latched).
    DampingLoss = 7,
}

impl StrutDecision {
    /// The isolated failure kind, if any.
    pub fn fault(self) -> Option<FaultKind> {
        match self {
            StrutDecision::Fractured => Some(FaultKind::Fractured),
            StrutDecision::Stuck => Some(FaultKind::Stuck),
            StrutDecision::ActuatorLost => Some(FaultKind::ActuatorLost),
            StrutDecision::StiffnessLoss => Some(FaultKind::StiffnessLoss),
            StrutDecision::DampingLoss => Some(FaultKind::DampingLoss),
            _ => None,
        }
    }

    /// The decision that latches `kind`.
    pub fn of(kind: FaultKind) -> Self {
        match kind {
            FaultKind::Fractured => StrutDecision::Fractured,
            FaultKind::Stuck => StrutDecision::Stuck,
            FaultKind::ActuatorLost => StrutDecision::ActuatorLost,
            FaultKind::StiffnessLoss => StrutDecision::StiffnessLoss,
            FaultKind::DampingLoss => StrutDecision::DampingLoss,
        }
    }
}

/// What the FDI reports of one strut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrutReport<T> {
    /// Where the strut stands now: healthy, suspect, isolated (fractured or stuck,
    /// latched) or not judged for a sensor fault.
    pub decision: StrutDecision,
    /// Tick of the detection (the last one, if cleared and detected again).
    pub detected_tick: Option<u64>,
    /// Tick of the isolation.
    pub isolated_tick: Option<u64>,
    /// Present sensor fault, if any (also set on an isolated strut).
    pub sensor_fault: Option<SensorFaultKind>,
    /// A sensor of this strut isolated as faulty (latched): which, and what was found.
    pub sensor_finding: Option<(SensorRef, SensorFinding)>,
    /// The lost fraction of an isolated stiffness or damping loss (0 otherwise).
    pub lost_fraction: T,
    /// Last energy statistic `E` (0 until the window is full).
    pub energy: T,
    /// Last matched-filter statistic `z`, sigmas.
    pub matched: T,
    /// Last residual `r`, N.
    pub residual_n: T,
}

impl<T: RealField + Copy> Default for StrutReport<T> {
    fn default() -> Self {
        Self {
            decision: StrutDecision::Healthy,
            detected_tick: None,
            isolated_tick: None,
            sensor_fault: None,
            sensor_finding: None,
            lost_fraction: T::zero(),
            energy: T::zero(),
            matched: T::zero(),
            residual_n: T::zero(),
        }
    }
}

/// Frame-level counters (saturating).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FdiTelemetry {
    /// Calls of [`StrutFdi::step`](super::StrutFdi::step).
    pub frames: u64,
    /// Fresh strut samples processed.
    pub samples: u64,
    /// Frames whose tick was not after the last one (ignored).
    pub ticks_out_of_order: u64,
    /// Gaps in the tick sequence (each costs its samples, not the windows).
    pub gaps: u64,
    /// Frames with a strut count other than the parameters' (treated as no sample).
    pub frames_rejected: u64,
    /// Ticks without a fresh strut sample.
    pub stale_ticks: u64,
    /// Events the log overwrote while this FDI pushed.
    pub events_overwritten: u64,
    /// Blind time now: the longest any strut not isolated has gone without a new
    /// residual, ticks past the fit's lag (0 while every sample arrives; one lost frame
    /// makes it 1 for a tick).
    pub blind_ticks: u64,
    /// The largest [`blind_ticks`](Self::blind_ticks) seen.
    pub max_blind_ticks: u64,
}
