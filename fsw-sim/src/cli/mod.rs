//! The `fsw-sim` commands.

pub mod commands;
pub mod sil;
pub mod sil_bench;
