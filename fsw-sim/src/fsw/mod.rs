//! The host side of the flight software: the controller a scenario names, the
//! configuration turned into its parameters, and the parameter table for an onboard build.

pub mod cmg_fdi_params;
pub mod controllers;
pub mod fault_params;
pub mod fdi_params;
pub mod fsw_params;
pub mod gyro_fdi_params;
pub mod param_table;
