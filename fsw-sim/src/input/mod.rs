//! Configuration, scenario and failure-set readers: TOML text to validated types, with
//! errors that name the file, the key, the value and the reason.

pub mod config;
pub mod diagnostics;
pub mod failures;
pub mod scenario;
