//! Host-side simulator of the VIP strut-failure study.
//!
//! ```text
//!   main.rs      the `fsw-sim` command line
//!   commands     one function per subcommand (callable from tests)
//!   analysis     linear analyses: modes
//!   config       TOML configuration reader with key/value/reason errors
//!   failures     failure sets given on the command line
//!   fsw_params   the configuration into the flight software's parameters
//! ```

pub mod analysis;
pub mod commands;
pub mod config;
pub mod failures;
pub mod fsw_params;
