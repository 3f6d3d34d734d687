//! The stuck-strut constraint.
//!
//! A strut stuck at length `l*` imposes one holonomic constraint
//!
//! ```text
//! Phi   = 1/2 (L . L - l*^2) = 0
//! Phi'  = L . L' = J v,          J = [L^T, (p x A_ue L)^T, -L^T, -(q x A_de L)^T]
//! Phi'' = J v' - gamma,          gamma = -(|L'|^2 + L . (b_bias - a_bias))
//! ```
//! (`a_bias`, `b_bias`: the joints' centripetal accelerations). With the multipliers
//! `lambda` the equations of motion become `M v' + J^T lambda = Q`, and Baumgarte
//! stabilisation `Phi'' + 2 alpha Phi' + beta^2 Phi = 0` closes them:
//!
//! ```text
//! [ M  J^T ] [ v'     ]   [ Q                                ]
//! [ J  0   ] [ lambda ] = [ gamma - 2 alpha J v - beta^2 Phi ]
//! ```
//! solved by the Schur complement `S = J M^-1 J^T`. The constraint force on the up
//! joint is `-lambda L`, so the stuck strut's axial force (tension positive) is
//! `f = lambda l`.
//!
//! At the sticking instant `Phi' = l l'` is generally not zero: sticking is a plastic
//! impact, `v+ = v- - M^-1 J^T S^-1 J v-`, after which Baumgarte holds the length.

use core::fmt;

use heapless::Vec;

use crate::consts::MAX_STRUTS;
use crate::mass::MassSolve;
use crate::state::GenVec;

/// Baumgarte stabilisation gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Baumgarte {
    /// Velocity gain `alpha`, 1/s.
    pub alpha: f64,
    /// Position gain `beta`, 1/s.
    pub beta: f64,
}

impl Baumgarte {
    /// Critically damped (`alpha = beta`) with `beta = 1/(10 h)`: the constraint error
    /// decays with a time constant of ten steps, slow enough that RK4 resolves it
    /// (`beta h = 0.1`, deep inside RK4's stability region) and fast against every mode
    /// of the platform (at h = 0.5 ms, beta = 200 1/s against 91 rad/s for the highest
    /// mode). See `docs/model.md`.
    pub fn for_step(h_s: f64) -> Self {
        let beta = 1.0 / (10.0 * h_s);
        Self { alpha: beta, beta }
    }
}

/// One constraint row.
#[derive(Debug, Clone, Copy)]
pub struct ConstraintRow {
    /// Index of the strut (0-based).
    pub strut_index: usize,
    /// `J`.
    pub jacobian: GenVec,
    /// `Phi`, m^2.
    pub phi: f64,
    /// `gamma`, m^2/s^2.
    pub gamma: f64,
    /// Length of the strut `l`, m.
    pub length_m: f64,
}

/// Why the constrained equations could not be solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConstraintError {
    /// The stuck struts' constraints are dependent (`J` rank-deficient): the set of
    /// stuck struts over-constrains the platform.
    Dependent {
        /// Number of stuck struts.
        n_stuck: usize,
        /// Ratio of the smallest to the largest pivot of `S`.
        pivot_ratio: f64,
    },
}

impl fmt::Display for ConstraintError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConstraintError::Dependent { n_stuck, pivot_ratio } => write!(
                f,
                "the {n_stuck} stuck struts over-constrain the up platform: their constraints are dependent (pivot ratio {pivot_ratio:e}); at most six independent struts can be stuck"
            ),
        }
    }
}

impl core::error::Error for ConstraintError {}

/// Smallest accepted pivot of `S`, relative to its largest diagonal entry.
pub const DEPENDENCE_TOLERANCE: f64 = 1e-10;

/// Rows of `J`, at most one per strut.
pub type Rows = Vec<ConstraintRow, MAX_STRUTS>;

/// A factorised Schur complement `S = J M^-1 J^T` with the columns `Y = M^-1 J^T`.
/// Built in place ([`Schur::empty`], then [`Schur::factor`]): it is a kilobyte.
struct Schur {
    n: usize,
    y: Vec<GenVec, MAX_STRUTS>,
    l: [[f64; MAX_STRUTS]; MAX_STRUTS],
}

impl Schur {
    #[inline]
    fn empty() -> Self {
        Self { n: 0, y: Vec::new(), l: [[0.0; MAX_STRUTS]; MAX_STRUTS] }
    }

    // Triangular index loops read as the textbook algorithm; `!(x > tol)` also rejects NaN.
    #[allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
    #[inline]
    fn factor<M: MassSolve + ?Sized>(&mut self, mass: &M, rows: &Rows) -> Result<(), ConstraintError> {
        let n = rows.len();
        self.n = n;
        let y = &mut self.y;
        y.clear();
        for r in rows {
            // Capacity MAX_STRUTS, one per row: cannot overflow.
            let _ = y.push(mass.solve(&r.jacobian));
        }
        let l = &mut self.l;
        let mut max_diag = 0.0f64;
        for (i, ri) in rows.iter().enumerate() {
            for (j, yj) in self.y.iter().enumerate().take(i + 1) {
                if let Some(e) = l.get_mut(i).and_then(|r| r.get_mut(j)) {
                    *e = ri.jacobian.dot(yj);
                }
            }
            max_diag = max_diag.max(l.get(i).and_then(|r| r.get(i)).copied().unwrap_or(0.0));
        }
        // In-place Cholesky of the lower triangle, with a relative pivot test.
        let mut min_ratio = f64::INFINITY;
        for j in 0..n {
            let mut d = l[j][j];
            for k in 0..j {
                d -= l[j][k] * l[j][k];
            }
            let ratio = if max_diag > 0.0 { d / max_diag } else { 0.0 };
            min_ratio = min_ratio.min(ratio);
            if !(ratio > DEPENDENCE_TOLERANCE) {
                return Err(ConstraintError::Dependent { n_stuck: n, pivot_ratio: ratio.max(0.0) });
            }
            let d = libm::sqrt(d);
            l[j][j] = d;
            for i in (j + 1)..n {
                let mut s = l[i][j];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                l[i][j] = s / d;
            }
        }
        Ok(())
    }

    /// Solves `S x = b` in place.
    #[allow(clippy::needless_range_loop)]
    fn solve(&self, b: &mut [f64; MAX_STRUTS]) {
        let n = self.n;
        for i in 0..n {
            let mut s = b[i];
            for k in 0..i {
                s -= self.l[i][k] * b[k];
            }
            b[i] = s / self.l[i][i];
        }
        for i in (0..n).rev() {
            let mut s = b[i];
            for k in (i + 1)..n {
                s -= self.l[k][i] * b[k];
            }
            b[i] = s / self.l[i][i];
        }
    }
}

/// Solves the constrained equations for `v'` given the unconstrained acceleration
/// `a0 = M^-1 Q`. Returns `v'` and the multipliers (by row).
pub fn constrained_acceleration<M: MassSolve + ?Sized>(
    mass: &M,
    rows: &Rows,
    a0: &GenVec,
    v: &GenVec,
    gains: &Baumgarte,
) -> Result<(GenVec, [f64; MAX_STRUTS]), ConstraintError> {
    let mut lambda = [0.0; MAX_STRUTS];
    if rows.is_empty() {
        return Ok((*a0, lambda));
    }
    let mut schur = Schur::empty();
    schur.factor(mass, rows)?;
    for (lk, r) in lambda.iter_mut().zip(rows.iter()) {
        let jv = r.jacobian.dot(v);
        let rhs = r.gamma - 2.0 * gains.alpha * jv - gains.beta * gains.beta * r.phi;
        *lk = r.jacobian.dot(a0) - rhs;
    }
    schur.solve(&mut lambda);
    let mut acc = *a0;
    for (yk, lk) in schur.y.iter().zip(lambda.iter()) {
        acc -= yk * *lk;
    }
    Ok((acc, lambda))
}

/// The plastic-impact projection `v+ = v - M^-1 J^T S^-1 J v`: removes every velocity
/// component that changes a stuck strut's length.
pub fn project_velocity<M: MassSolve + ?Sized>(mass: &M, rows: &Rows, v: &GenVec) -> Result<GenVec, ConstraintError> {
    if rows.is_empty() {
        return Ok(*v);
    }
    let mut schur = Schur::empty();
    schur.factor(mass, rows)?;
    let mut mu = [0.0; MAX_STRUTS];
    for (m, r) in mu.iter_mut().zip(rows.iter()) {
        *m = r.jacobian.dot(v);
    }
    schur.solve(&mut mu);
    let mut out = *v;
    for (yk, m) in schur.y.iter().zip(mu.iter()) {
        out -= yk * *m;
    }
    Ok(out)
}
