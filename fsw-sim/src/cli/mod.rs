//! The `fsw-sim` commands.

pub mod commands;
pub mod firmware;
pub mod sil;
pub mod sil_bench;
