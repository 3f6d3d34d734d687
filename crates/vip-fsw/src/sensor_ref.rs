//! Which sensor an isolated sensor fault concerns, and what the flight software found
//! wrong with it: the one-byte codes of the `SensorIsolated` event
//! ([`EventCode::SensorIsolated`](crate::events::EventCode::SensorIsolated)).
//!
//! A sensor code packs the class in the high nibble and the unit (strut or CMG, 1-based)
//! in the low one, so a ground tool decodes it without a table:
//!
//! ```text
//!   0x01 bus gyro    0x02 up gyro    0x03 star tracker
//!   0x1i load cell of strut i        0x2i length encoder of strut i    (i = 1..=8)
//!   0x3j gimbal angle encoder of CMG j   0x4j gimbal rate sensor of CMG j   (j = 1..=4)
//! ```

use crate::consts::{MAX_STRUTS, NUM_CMGS};

/// One sensor of the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorRef {
    /// The bus gyro.
    BusGyro,
    /// The up-platform gyro.
    UpGyro,
    /// The star tracker.
    StarTracker,
    /// The load cell of strut index `i` (0-based).
    LoadCell(u8),
    /// The length encoder of strut index `i` (0-based).
    Length(u8),
    /// The gimbal angle encoder of CMG index `j` (0-based).
    GimbalAngle(u8),
    /// The gimbal rate sensor of CMG index `j` (0-based).
    GimbalRate(u8),
}

impl SensorRef {
    /// The one-byte code (module docs).
    pub fn code(self) -> u8 {
        let unit = |i: u8| i.saturating_add(1) & 0x0f;
        match self {
            SensorRef::BusGyro => 0x01,
            SensorRef::UpGyro => 0x02,
            SensorRef::StarTracker => 0x03,
            SensorRef::LoadCell(i) => 0x10 | unit(i),
            SensorRef::Length(i) => 0x20 | unit(i),
            SensorRef::GimbalAngle(j) => 0x30 | unit(j),
            SensorRef::GimbalRate(j) => 0x40 | unit(j),
        }
    }

    /// The sensor of a code, if the code names one (units within `MAX_STRUTS` struts
    /// and `NUM_CMGS` CMGs).
    pub fn from_code(code: u8) -> Option<Self> {
        let (class, unit) = (code >> 4, code & 0x0f);
        let idx = unit.checked_sub(1);
        let strut = idx.filter(|i| usize::from(*i) < MAX_STRUTS);
        let cmg = idx.filter(|j| usize::from(*j) < NUM_CMGS);
        match (class, unit) {
            (0, 1) => Some(SensorRef::BusGyro),
            (0, 2) => Some(SensorRef::UpGyro),
            (0, 3) => Some(SensorRef::StarTracker),
            (1, _) => strut.map(SensorRef::LoadCell),
            (2, _) => strut.map(SensorRef::Length),
            (3, _) => cmg.map(SensorRef::GimbalAngle),
            (4, _) => cmg.map(SensorRef::GimbalRate),
            _ => None,
        }
    }
}

/// What the flight software isolated as wrong with a sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum SensorFinding {
    /// Reads exactly zero, sample after sample (no noise at all).
    Dead = 1,
    /// Repeats one nonzero value exactly, sample after sample.
    Frozen = 2,
    /// Offset from what the redundant measurements say, constant.
    Bias = 3,
    /// Offset growing with time.
    Drift = 4,
    /// Scatter beyond its error model.
    Noisy = 5,
    /// Isolated outliers.
    Spikes = 6,
    /// No fresh sample for longer than its limit.
    Stale = 7,
    /// NaN, infinite or outside its physical range.
    Invalid = 8,
    /// Disagrees with the redundant measurements in a way none of the above names.
    Inconsistent = 9,
}

impl SensorFinding {
    /// Every finding, in code order.
    pub const ALL: [SensorFinding; 9] = [
        SensorFinding::Dead,
        SensorFinding::Frozen,
        SensorFinding::Bias,
        SensorFinding::Drift,
        SensorFinding::Noisy,
        SensorFinding::Spikes,
        SensorFinding::Stale,
        SensorFinding::Invalid,
        SensorFinding::Inconsistent,
    ];

    /// The wire code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// From the wire code.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.code() == code)
    }

    /// Its name (the scenario's fault names where they coincide).
    pub fn name(self) -> &'static str {
        match self {
            SensorFinding::Dead => "dead",
            SensorFinding::Frozen => "frozen",
            SensorFinding::Bias => "bias",
            SensorFinding::Drift => "drift",
            SensorFinding::Noisy => "noisy",
            SensorFinding::Spikes => "spikes",
            SensorFinding::Stale => "stale",
            SensorFinding::Invalid => "invalid",
            SensorFinding::Inconsistent => "inconsistent",
        }
    }
}

/// What the flight software isolated as wrong with a CMG (the `CmgFault` event,
/// [`EventCode::CmgFault`](crate::events::EventCode::CmgFault)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum CmgFinding {
    /// The gimbal does not move when commanded.
    GimbalStuck = 1,
    /// The gimbal rate departs from its command by a steady offset.
    GimbalRateBias = 2,
    /// The rotor has lost its speed (no momentum: no torque from this gimbal).
    RotorStop = 3,
}

impl CmgFinding {
    /// Every finding, in code order.
    pub const ALL: [CmgFinding; 3] = [CmgFinding::GimbalStuck, CmgFinding::GimbalRateBias, CmgFinding::RotorStop];

    /// The wire code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// From the wire code.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.code() == code)
    }

    /// Its name, as in scenario files (`[[cmg_failures]]` `kind`).
    pub fn name(self) -> &'static str {
        match self {
            CmgFinding::GimbalStuck => "gimbal-stuck",
            CmgFinding::GimbalRateBias => "gimbal-rate-bias",
            CmgFinding::RotorStop => "rotor-stop",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    extern crate std;
    use std::vec::Vec;

    #[test]
    fn every_sensor_code_round_trips() {
        let mut all: Vec<SensorRef> = [SensorRef::BusGyro, SensorRef::UpGyro, SensorRef::StarTracker].into();
        for i in 0..MAX_STRUTS as u8 {
            all.push(SensorRef::LoadCell(i));
            all.push(SensorRef::Length(i));
        }
        for j in 0..NUM_CMGS as u8 {
            all.push(SensorRef::GimbalAngle(j));
            all.push(SensorRef::GimbalRate(j));
        }
        for s in all {
            assert_eq!(SensorRef::from_code(s.code()), Some(s), "{s:?}");
        }
        assert_eq!(SensorRef::LoadCell(2).code(), 0x13);
        for bad in [0x00, 0x04, 0x10, 0x19, 0x35, 0x50, 0xff] {
            assert_eq!(SensorRef::from_code(bad), None, "{bad:#x}");
        }
    }

    #[test]
    fn finding_codes_round_trip() {
        for k in SensorFinding::ALL {
            assert_eq!(SensorFinding::from_code(k.code()), Some(k));
        }
        for k in CmgFinding::ALL {
            assert_eq!(CmgFinding::from_code(k.code()), Some(k));
        }
    }
}
