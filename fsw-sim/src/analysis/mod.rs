//! Linear analyses of the plant: modes, state-space models and frequency responses,
//! and the coupling of the platform with the attitude loop (margins).

pub mod linear;
pub mod margins;
pub mod mechanism;
pub mod modes;
pub mod study;
