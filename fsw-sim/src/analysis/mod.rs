//! Linear analyses of the plant: modes (and, later, transfer functions and margins).

pub mod modes;
