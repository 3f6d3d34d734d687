//! Linearisation of the nonlinear model about a state (normally the reference pose).
//!
//! Coordinates `x = [dt; theta_p; dd; theta_q]`: centre-of-mass displacements in e (m)
//! and small body-frame rotations (rad, `q = q0 (x) exp(theta / 2)`), so that at the
//! reference `x' = v`. The linear model is
//!
//! ```text
//! M x'' + C x' + K x = B w,     K = -dQ/dx,  C = -dQ/dv   (central differences of Q)
//! ```
//! built from the very `Q` the nonlinear step integrates. Stuck struts are not springs
//! here: they are the linear constraints `J_k x = 0` (their rows in `constraints`), to
//! be eliminated with a null-space basis.

use nalgebra::{UnitQuaternion, Vector3};

use crate::consts::{MAX_STRUTS, NV};
use crate::dynamics::{DynamicsError, Inputs, PlantModel};
use crate::failure::StrutStatus;
use crate::mass::MassMat;
use crate::state::{GenVec, PlantState};

/// Finite-difference step on displacements (m) and rotations (rad). Strut forces are
/// smooth about the unloaded pose; at 1e-6 the truncation error (O(eps^2)) and the
/// rounding error (O(1e-16 / eps)) are both below 1e-9 relative.
pub const FD_STEP: f64 = 1e-6;

/// The second-order linear model.
#[derive(Debug, Clone)]
pub struct LinearModel {
    /// `M`.
    pub mass: MassMat,
    /// `C`.
    pub damping: MassMat,
    /// `K`.
    pub stiffness: MassMat,
    /// Rows `J_k` of the stuck-strut constraints `J_k x = 0`, unit-normalised.
    pub constraints: heapless::Vec<GenVec, MAX_STRUTS>,
}

/// `state` displaced by `x` (coordinates as in the module doc).
pub fn displaced(state: &PlantState, x: &GenVec) -> PlantState {
    let mut s = *state;
    let part = |i: usize| Vector3::new(x[i], x[i + 1], x[i + 2]);
    s.up.position_m += part(0);
    s.up.attitude = (s.up.unit_attitude() * UnitQuaternion::from_scaled_axis(part(3))).into_inner();
    s.bus.position_m += part(6);
    s.bus.attitude = (s.bus.unit_attitude() * UnitQuaternion::from_scaled_axis(part(9))).into_inner();
    s
}

/// Linearises `model` with strut conditions `status` about `state` with zero inputs.
pub fn linearise(model: &PlantModel, status: &[StrutStatus], state: &PlantState) -> Result<LinearModel, DynamicsError> {
    let zero = Inputs::default();
    let mut stiffness = MassMat::zeros();
    let mut damping = MassMat::zeros();
    for j in 0..NV {
        let mut dx = GenVec::zeros();
        dx[j] = FD_STEP;
        let qp = model.generalised_forces(&displaced(state, &dx), status, &zero)?;
        let qm = model.generalised_forces(&displaced(state, &(-dx)), status, &zero)?;
        stiffness.set_column(j, &(-(qp - qm) / (2.0 * FD_STEP)));
        let v0 = state.velocity();
        let mut sp = *state;
        sp.set_velocity(&(v0 + dx));
        let mut sm = *state;
        sm.set_velocity(&(v0 - dx));
        let qp = model.generalised_forces(&sp, status, &zero)?;
        let qm = model.generalised_forces(&sm, status, &zero)?;
        damping.set_column(j, &(-(qp - qm) / (2.0 * FD_STEP)));
    }
    let mut constraints = heapless::Vec::new();
    for r in model.constraint_rows(state, status)? {
        let n = r.jacobian.norm();
        let _ = constraints.push(if n > 0.0 { r.jacobian / n } else { r.jacobian });
    }
    Ok(LinearModel { mass: model.mass_matrix(state, status), damping, stiffness, constraints })
}
