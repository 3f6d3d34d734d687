//! Configuration, scenario and failure-set readers: TOML text to validated types, with
//! errors that name the file, the key, the value and the reason.
//!
//! - [`config`]: the platform configuration file -> `vip_model::VipConfig` (every
//!   physical check is `VipConfig::validate`'s);
//! - [`scenario`]: a scenario file -> [`scenario::Scenario`], the configuration it names
//!   read with [`config`];
//! - [`failures`]: the `--fail kind:strut` failure sets of the analysis commands;
//! - [`diagnostics`]: locating a problem in a TOML file (key path, value as written,
//!   line and column), shared by both readers.
//!
//! The bottom layer of the program: it depends on the crates only. A check that needs
//! the linear analysis (the step against the dynamics) runs later, in `run::prepare`,
//! from the places of the values a [`scenario::Scenario`] keeps.

pub mod config;
pub mod diagnostics;
pub mod failures;
pub mod scenario;
