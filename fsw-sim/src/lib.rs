//! Host-side simulator of the VIP strut-failure study.
//!
//! ```text
//!   main.rs      the `fsw-sim` command line
//!   commands     one function per subcommand (callable from tests)
//!   analysis     linear analyses: modes
//!   config       TOML configuration reader with key/value/reason errors
//!   failures     failure sets given on the command line
//!   fsw_params   the configuration into the flight software's parameters
//!   fdi_params   the configuration into the strut FDI's parameters; event text
//!   scenario     scenario files of closed-loop runs
//!   sim          the closed-loop run: plant + CMGs + sensors + flight software
//!   sil          software in the loop: plant and flight-software node over iceoryx2
//!   metrics      figures of merit (filters, windows, stability)
//!   param_table  the fault-aware parameters as Rust source for the firmware
//!   record       recorded sensor frames and f64 commands for the firmware's check
//!   report, plots  plots, report.md, compare
//! ```

pub mod analysis;
pub mod commands;
pub mod config;
pub mod failures;
pub mod fault_aware;
pub mod fault_metrics;
pub mod fault_params;
pub mod fdi_params;
pub mod fsw_params;
pub mod metrics;
pub mod param_table;
pub mod plots;
pub mod record;
pub mod report;
pub mod scenario;
pub mod sil;
pub mod sim;
