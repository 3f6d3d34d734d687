//! Capacities of the model, in one place.
//!
//! Every fixed-size container of the crate is sized by these constants, so an
//! onboard build knows its memory at compile time.

/// Fewest struts a platform may have: six hold the up platform's six degrees of freedom.
pub const MIN_STRUTS: usize = 6;
/// Most struts a platform may have (the redundant eight-strut platform).
pub const MAX_STRUTS: usize = 8;
/// Number of control moment gyros in the cluster.
pub const NUM_CMGS: usize = 4;
/// Generalised velocities of the two free bodies: `[t'; omega_p; d'; omega_q]`.
pub const NV: usize = 12;
