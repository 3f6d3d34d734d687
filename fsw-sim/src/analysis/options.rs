//! What the linear analyses are asked for: the bus condition and the options of a
//! linearisation, shared by [`linear`](crate::analysis::linear), [`modes`](crate::analysis::modes),
//! [`mechanism`](crate::analysis::mechanism) and [`margins`](crate::analysis::margins).

use serde::Serialize;
use vip_model::StrutModel;

/// Whether the bus floats freely or is held fixed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum BusMode {
    /// Free-floating bus (six rigid-body modes).
    Free,
    /// Bus held fixed (the up platform alone).
    Fixed,
}

impl BusMode {
    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            BusMode::Free => "free",
            BusMode::Fixed => "fixed",
        }
    }
}

/// What to linearise.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearOptions {
    /// Strut fidelity.
    pub strut_model: StrutModel,
    /// Bus free-floating or held.
    pub bus: BusMode,
    /// Eliminate the translation of the system's centre of mass (free bus only).
    pub fix_centre_of_mass: bool,
    /// Fractured struts (ids) whose end stop is taken as engaged: the strut then acts
    /// as a spring and damper of the end stop's stiffness and damping (a platform
    /// pressed against a stop, linearised on the contact).
    pub stops_engaged: Vec<u8>,
}

impl LinearOptions {
    /// Free or held bus, nothing else.
    pub fn new(strut_model: StrutModel, bus: BusMode) -> Self {
        Self { strut_model, bus, fix_centre_of_mass: false, stops_engaged: Vec::new() }
    }
}
