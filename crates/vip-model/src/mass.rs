//! The generalised mass matrix `M` of `M v' = Q` and its solve.
//!
//! With massless struts `M = diag(m_p I, I_p, m_q I, I_q)` is constant and inverted
//! block by block. Two-piece struts add their parts' endpoint inertia, which couples
//! the two bodies and depends on the pose: `M` is then assembled at each evaluation
//! and factorised by Cholesky (it is symmetric positive definite).

use nalgebra::{Cholesky, Const, Matrix3, SMatrix, Vector3};

use crate::consts::NV;
use crate::state::GenVec;

/// The 12x12 generalised mass matrix.
pub type MassMat = SMatrix<f64, NV, NV>;

/// A factorised mass matrix.
#[derive(Debug, Clone)]
pub enum MassMatrix {
    /// Block diagonal: the two bodies alone.
    Bodies {
        /// `1/m_p`.
        inv_m_up: f64,
        /// `I_p^-1`.
        inv_i_up: Matrix3<f64>,
        /// `1/m_q`.
        inv_m_bus: f64,
        /// `I_q^-1`.
        inv_i_bus: Matrix3<f64>,
    },
    /// Full, Cholesky-factorised.
    Full(Cholesky<f64, Const<NV>>),
}

/// The mass matrix is not positive definite (a bug or a non-physical state).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotPositiveDefinite;

impl MassMatrix {
    /// Factorises a full matrix.
    pub fn full(m: MassMat) -> Result<Self, NotPositiveDefinite> {
        Cholesky::new(m).map(MassMatrix::Full).ok_or(NotPositiveDefinite)
    }

    /// `M^-1 r`.
    pub fn solve(&self, r: &GenVec) -> GenVec {
        match self {
            MassMatrix::Bodies { inv_m_up, inv_i_up, inv_m_bus, inv_i_bus } => {
                let mut x = GenVec::zeros();
                let part = |i: usize| Vector3::new(r[i], r[i + 1], r[i + 2]);
                x.fixed_rows_mut::<3>(0).copy_from(&(part(0) * *inv_m_up));
                x.fixed_rows_mut::<3>(3).copy_from(&(inv_i_up * part(3)));
                x.fixed_rows_mut::<3>(6).copy_from(&(part(6) * *inv_m_bus));
                x.fixed_rows_mut::<3>(9).copy_from(&(inv_i_bus * part(9)));
                x
            }
            MassMatrix::Full(ch) => ch.solve(r),
        }
    }
}
