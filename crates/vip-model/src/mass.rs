//! The generalised mass matrix `M` of `M v' = Q` and its solve.
//!
//! With massless struts `M = diag(m_p I, I_p, m_q I, I_q)` is constant and inverted
//! block by block. Two-piece struts add their parts' endpoint inertia, which couples
//! the two bodies and depends on the pose: `M` is then assembled at each evaluation
//! and factorised as `L D L^T` (it is symmetric positive definite).
//!
//! **Assembly of the strut inertia.** Strut `i` adds `E^T N E` with
//! `E_b = [I, -A_eu [p x], 0, 0]`, `E_a = [0, 0, I, -A_ed [q x]]` (the maps of `v` to
//! the joint velocities `b'`, `a'`) and the endpoint blocks
//! `n_xy = c_xy I - beta_xy s s^T` (`c = alpha + beta` of [`crate::strut::IsoProj`]).
//! The `I` parts sum strut by strut into a few vectors and matrices, since
//! `[p x]^T [p x] = |p|^2 I - p p^T` is fixed in the body and
//! `[p x] A_ud [q x] = (q' p^T - (p . q') I) A_ud` with `q' = A_ud q`; the `s s^T`
//! parts are the rank-two updates `-beta_xy g_x g_y^T` with the length-rate rows
//! `g_b = [s; p x A_ue s]`, `g_a = [s; q x A_de s]`. Both are summed over the struts
//! and written into the lower triangle of `M` once per evaluation.

use nalgebra::{Matrix3, Vector3};

use crate::consts::NV;
use crate::kinematics::mul3;
use crate::state::GenVec;

/// The 12x12 generalised mass matrix.
pub type MassMat = nalgebra::SMatrix<f64, NV, NV>;

/// Solves `M x = r` for a factorised mass matrix.
pub trait MassSolve {
    /// `M^-1 r`.
    fn solve(&self, r: &GenVec) -> GenVec;
}

/// The inverse of the block-diagonal mass matrix of the two bodies alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyInverse {
    /// `1/m_p`.
    pub inv_m_up: f64,
    /// `I_p^-1`.
    pub inv_i_up: Matrix3<f64>,
    /// `1/m_q`.
    pub inv_m_bus: f64,
    /// `I_q^-1`.
    pub inv_i_bus: Matrix3<f64>,
}

impl MassSolve for BodyInverse {
    #[inline]
    fn solve(&self, r: &GenVec) -> GenVec {
        let part = |i: usize| Vector3::new(r[i], r[i + 1], r[i + 2]);
        let mut x = GenVec::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&(part(0) * self.inv_m_up));
        x.fixed_rows_mut::<3>(3).copy_from(&mul3(&self.inv_i_up, &part(3)));
        x.fixed_rows_mut::<3>(6).copy_from(&(part(6) * self.inv_m_bus));
        x.fixed_rows_mut::<3>(9).copy_from(&mul3(&self.inv_i_bus, &part(9)));
        x
    }
}

/// A fixed-size `L D L^T` factorisation of a symmetric positive definite 12x12
/// matrix, computed in place from its lower triangle (row-major: `a[i][j]`, `j <= i`).
#[derive(Debug, Clone, PartialEq)]
pub struct Ldl {
    /// Before [`Ldl::factor`]: the lower triangle of the matrix. After: `L` below the
    /// diagonal (unit diagonal implied); the diagonal entries are left as given.
    a: [[f64; NV]; NV],
    /// `1 / D`, after factorisation.
    inv_d: [f64; NV],
}

impl Default for Ldl {
    fn default() -> Self {
        Self::zero()
    }
}

impl Ldl {
    /// An all-zero lower triangle, to be filled and then factorised.
    #[inline]
    pub fn zero() -> Self {
        Self { a: [[0.0; NV]; NV], inv_d: [0.0; NV] }
    }

    /// The lower triangle of `m`, unfactorised.
    pub fn from_matrix(m: &MassMat) -> Self {
        let mut out = Self::zero();
        for (i, row) in out.a.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate().take(i + 1) {
                *e = m[(i, j)];
            }
        }
        out
    }

    /// The full symmetric matrix of the (unfactorised) lower triangle.
    pub fn to_matrix(&self) -> MassMat {
        MassMat::from_fn(|i, j| if j <= i { self.a[i][j] } else { self.a[j][i] })
    }

    /// Factorises in place. Fails if a pivot is not positive (or is NaN).
    ///
    /// Row by row (`u_ij = l_ij d_j = a_ij - sum_{k<j} u_ik l_jk`), each row its own
    /// monomorphised function so that all loop bounds are constants and the compiler
    /// unrolls them.
    #[inline]
    pub fn factor(&mut self) -> Result<(), NotPositiveDefinite> {
        let (a, inv_d) = (&mut self.a, &mut self.inv_d);
        ldl_row::<0>(a, inv_d)?;
        ldl_row::<1>(a, inv_d)?;
        ldl_row::<2>(a, inv_d)?;
        ldl_row::<3>(a, inv_d)?;
        ldl_row::<4>(a, inv_d)?;
        ldl_row::<5>(a, inv_d)?;
        ldl_row::<6>(a, inv_d)?;
        ldl_row::<7>(a, inv_d)?;
        ldl_row::<8>(a, inv_d)?;
        ldl_row::<9>(a, inv_d)?;
        ldl_row::<10>(a, inv_d)?;
        ldl_row::<11>(a, inv_d)
    }
}

/// Row `I` of the `L D L^T` factorisation, rows `0..I` done.
#[inline]
fn ldl_row<const I: usize>(a: &mut [[f64; NV]; NV], inv_d: &mut [f64; NV]) -> Result<(), NotPositiveDefinite> {
    const { assert!(I < NV) };
    let (done, rest) = a.split_at_mut(I);
    let Some(row) = rest.first_mut() else { return Err(NotPositiveDefinite) };
    for j in 0..I {
        let mut s = row[j];
        for k in 0..j {
            s -= row[k] * done[j][k];
        }
        row[j] = s;
    }
    let mut d = row[I];
    for j in 0..I {
        let u = row[j];
        let l = u * inv_d[j];
        d -= u * l;
        row[j] = l;
    }
    if d.is_nan() || d <= 0.0 {
        return Err(NotPositiveDefinite);
    }
    inv_d[I] = 1.0 / d;
    Ok(())
}

/// Valid after a successful [`Ldl::factor`].
impl MassSolve for Ldl {
    #[inline]
    fn solve(&self, r: &GenVec) -> GenVec {
        let a = &self.a;
        let mut x: [f64; NV] = core::array::from_fn(|i| r[i]);
        // L y = r, then z = D^-1 y, then L^T x = z; constant bounds throughout.
        macro_rules! forward {
            ($($i:literal)*) => {$(
                let mut s = x[$i];
                for k in 0..$i {
                    s -= a[$i][k] * x[k];
                }
                x[$i] = s;
            )*};
        }
        forward!(1 2 3 4 5 6 7 8 9 10 11);
        for (xi, d) in x.iter_mut().zip(self.inv_d.iter()) {
            *xi *= d;
        }
        macro_rules! backward {
            ($($i:literal)*) => {$(
                let xi = x[$i];
                for k in 0..$i {
                    x[k] -= a[$i][k] * xi;
                }
            )*};
        }
        backward!(11 10 9 8 7 6 5 4 3 2 1);
        GenVec::from(x)
    }
}

/// A factorised mass matrix. (The variants differ much in size; without a heap there
/// is no boxing the large one, and the hot path never builds this enum.)
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum MassMatrix {
    /// Block diagonal: the two bodies alone.
    Bodies(BodyInverse),
    /// Full, `L D L^T`-factorised.
    Full(Ldl),
}

/// The mass matrix is not positive definite (a bug or a non-physical state).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotPositiveDefinite;

impl MassMatrix {
    /// Factorises a full matrix.
    pub fn full(m: MassMat) -> Result<Self, NotPositiveDefinite> {
        let mut f = Ldl::from_matrix(&m);
        f.factor()?;
        Ok(MassMatrix::Full(f))
    }
}

impl MassSolve for MassMatrix {
    fn solve(&self, r: &GenVec) -> GenVec {
        match self {
            MassMatrix::Bodies(b) => b.solve(r),
            MassMatrix::Full(f) => f.solve(r),
        }
    }
}

/// The two-piece struts' inertia, gathered over the struts (module doc), and the
/// dense mass matrix it makes with the bodies'. Filled by `lanes::add_mass`.
#[derive(Debug, Clone)]
pub(crate) struct StrutMassSums {
    /// Lower triangle under construction (holds the rank-two parts until
    /// [`StrutMassSums::finish`]).
    pub(crate) ldl: Ldl,
    /// `sum c_bb`.
    pub(crate) c_bb: f64,
    /// `sum c_bb p` (up frame).
    pub(crate) p_bb: Vector3<f64>,
    /// `sum c_bb [p x]^T [p x]`.
    pub(crate) pp_bb: Matrix3<f64>,
    /// `sum c_aa`.
    pub(crate) c_aa: f64,
    /// `sum c_aa q` (bus frame).
    pub(crate) q_aa: Vector3<f64>,
    /// `sum c_aa [q x]^T [q x]`.
    pub(crate) qq_aa: Matrix3<f64>,
    /// `sum c_ab`.
    pub(crate) c_ab: f64,
    /// `sum c_ab p`.
    pub(crate) p_ab: Vector3<f64>,
    /// `sum c_ab q`.
    pub(crate) q_ab: Vector3<f64>,
    /// `S = sum c_ab (q' p^T - (p . q') I)`.
    pub(crate) s_ab: Matrix3<f64>,
}

impl StrutMassSums {
    /// No struts yet.
    #[inline]
    pub(crate) fn new() -> Self {
        Self {
            ldl: Ldl::zero(),
            c_bb: 0.0,
            p_bb: Vector3::zeros(),
            pp_bb: Matrix3::zeros(),
            c_aa: 0.0,
            q_aa: Vector3::zeros(),
            qq_aa: Matrix3::zeros(),
            c_ab: 0.0,
            p_ab: Vector3::zeros(),
            q_ab: Vector3::zeros(),
            s_ab: Matrix3::zeros(),
        }
    }

    /// Adds one strut's rank-two part `-beta_xy g_x g_y^T` (module doc), `beta` as
    /// `[beta_aa, beta_ab, beta_bb]`. Rows are updated in pairs of entries (fixed
    /// lengths, which the compiler vectorises); the few entries above the diagonal so
    /// touched are never read.
    #[inline]
    pub(crate) fn add_rank_two(&mut self, g_a: &[f64; 6], g_b: &[f64; 6], beta: [f64; 3]) {
        let [b_aa, b_ab, b_bb] = beta;
        let a = &mut self.ldl.a;
        let axpy = |row: &mut [f64], h: f64, g: &[f64; 6]| {
            for (r, x) in row.iter_mut().zip(g.iter()) {
                *r -= h * x;
            }
        };
        for i in 0..6 {
            // Row i of a diagonal block needs columns 0..=i: round up to even lengths.
            let len = (i + 2) / 2 * 2;
            axpy(&mut a[i][..len], b_bb * g_b[i], g_b);
            let (lo, hi) = a[6 + i].split_at_mut(6);
            axpy(&mut hi[..len], b_aa * g_a[i], g_a);
            axpy(lo, b_ab * g_a[i], g_b);
        }
    }

    /// Adds a two-piece strut's axial part inertia `j_a u u^T` to the bus rotation
    /// block, `u = A_de s` (bus frame).
    #[inline]
    pub(crate) fn add_bus_spin(&mut self, u: &Vector3<f64>, j_a: f64) {
        let a = &mut self.ldl.a;
        for i in 0..3 {
            for j in 0..=i {
                a[9 + i][9 + j] += j_a * u[i] * u[j];
            }
        }
    }

    /// Adds the bodies' mass and the gathered `I` parts: the lower triangle of `M`
    /// for the body rotations `A_eu` (`r_up`) and `A_ed` (`r_bus`).
    pub(crate) fn finish(
        &mut self,
        m_up: f64,
        i_up: &Matrix3<f64>,
        m_bus: f64,
        i_bus: &Matrix3<f64>,
        r_up: &Matrix3<f64>,
        r_bus: &Matrix3<f64>,
    ) {
        let row = |m: &Matrix3<f64>, j: usize| Vector3::new(m[(j, 0)], m[(j, 1)], m[(j, 2)]);
        let col = |m: &Matrix3<f64>, j: usize| Vector3::new(m[(0, j)], m[(1, j)], m[(2, j)]);
        // Column j of [x x] A^T is x x (row j of A); of A [x x] it is (A x) x (column j of A).
        let p_ab_e = mul3(r_up, &self.p_ab);
        // (Q,P) = -A_du S^T = -(S A_ud)^T, A_ud = A_ue A_ed.
        let r_ud = r_up.transpose() * r_bus;
        let qp = -(self.s_ab * r_ud);
        let (tt, dd, dt) = (m_up + self.c_bb, m_bus + self.c_aa, self.c_ab);
        let a = &mut self.ldl.a;
        for j in 0..3 {
            // (P,T) = [p_bb x] A_ue, (D,P) = -A_eu [p_ab x], (Q,T) = [q_ab x] A_de,
            // (Q,D) = [q_aa x] A_de; stored by rows, so column j goes down rows i.
            let pt = self.p_bb.cross(&row(r_up, j));
            let dp = -p_ab_e.cross(&col(r_up, j));
            let qt = self.q_ab.cross(&row(r_bus, j));
            let qd = self.q_aa.cross(&row(r_bus, j));
            for i in 0..3 {
                a[3 + i][j] += pt[i];
                a[6 + i][3 + j] += dp[i];
                a[9 + i][j] += qt[i];
                a[9 + i][3 + j] += qp[(j, i)];
                a[9 + i][6 + j] += qd[i];
            }
        }
        for i in 0..3 {
            a[i][i] += tt;
            a[6 + i][6 + i] += dd;
            a[6 + i][i] += dt;
            for j in 0..=i {
                // (P,P) = I_p + sum c_bb [p x]^T [p x], (Q,Q) likewise.
                a[3 + i][3 + j] += i_up[(i, j)] + self.pp_bb[(i, j)];
                a[9 + i][9 + j] += i_bus[(i, j)] + self.qq_aa[(i, j)];
            }
        }
    }
}
