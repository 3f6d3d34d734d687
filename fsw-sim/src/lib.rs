//! Host-side simulator of the VIP strut-failure study.
//!
//! ```text
//!   main.rs      the `fsw-sim` command line
//!   commands     one function per subcommand (callable from tests)
//!   analysis     linear analyses: modes
//!   config       TOML configuration reader with key/value/reason errors
//!   failures     failure sets given on the command line
//!   fsw_params   the configuration into the flight software's parameters
//!   scenario     scenario files of closed-loop runs
//!   sim          the closed-loop run: plant + CMGs + sensors + flight software
//!   metrics      figures of merit (filters, windows, stability)
//!   report, plots  plots, report.md, compare
//! ```

pub mod analysis;
pub mod commands;
pub mod config;
pub mod failures;
pub mod fsw_params;
pub mod metrics;
pub mod plots;
pub mod report;
pub mod scenario;
pub mod sim;
