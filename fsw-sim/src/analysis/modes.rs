//! Modes of the linearised plant about the reference pose, for any failure set.
//!
//! The linear model comes from [`vip_model::linearise`], i.e. from finite differences
//! of the same generalised forces the nonlinear step integrates. Coordinates
//! `x = [dt; theta_p; dd; theta_q]` (12); with the bus held fixed only the first six
//! remain. Stuck struts are linear constraints `J_k x = 0`, eliminated with an
//! orthonormal null-space basis `Z` (`x = Z y`), never as stiff springs; a fractured
//! strut simply contributes nothing.
//!
//! Two eigenproblems are solved on the reduced model `(M_r, C_r, K_r)`:
//! - undamped, `K_r phi = w^2 M_r phi` (symmetric, by Cholesky of `M_r`): natural
//!   frequencies, mass-normalised mode shapes, and the count of zero modes
//!   (rigid-body and mechanism modes, `w < ZERO_MODE_RATIO * w_max`);
//! - damped, the eigenvalues `s` of `[0 I; -M^-1 K  -M^-1 C]`: each flexible mode's
//!   frequency `|s| / 2 pi` and damping ratio `-Re(s) / |s|`.

use nalgebra::{Complex, DMatrix, SymmetricEigen};
use serde::Serialize;
use vip_model::consts::NV;
use vip_model::{StrutModel, VipConfig};

use crate::analysis::linear::{Reduced, reduced};
use crate::analysis::options::{BusMode, LinearOptions};
use crate::input::failures::FailureSpec;

/// A mode below this fraction of the highest natural frequency is a zero mode. The
/// finite-difference noise on a rigid-body mode is about 1e-6 Hz against 14 Hz
/// (ratio 1e-7); the softest flexible mode of any configuration here is above 1 Hz.
pub const ZERO_MODE_RATIO: f64 = 1e-4;

/// One flexible mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mode {
    /// Natural frequency `|s| / 2 pi`, Hz.
    pub frequency_hz: f64,
    /// Damping ratio `-Re(s) / |s|`.
    pub damping_ratio: f64,
}

/// The reduced linear model and how it maps back to the 12 coordinates.
pub type ReducedModel = Reduced;

/// Undamped modes: natural frequencies and mass-normalised shapes in full coordinates.
#[derive(Debug, Clone)]
pub struct UndampedModes {
    /// Natural frequencies, ascending, Hz (zero modes included, first).
    pub frequencies_hz: Vec<f64>,
    /// Shapes (12 x n), column `i` for `frequencies_hz[i]`, with `phi^T M phi = 1`.
    pub shapes: DMatrix<f64>,
    /// How many are zero modes.
    pub zero_modes: usize,
}

/// The modal analysis of one configuration.
#[derive(Debug, Clone, Serialize)]
pub struct ModalResult {
    /// The bus condition.
    pub bus: BusMode,
    /// The failure set.
    pub failures: Vec<FailureSpec>,
    /// Rigid-body plus mechanism modes.
    pub zero_modes: usize,
    /// Flexible modes, ascending in frequency.
    pub modes: Vec<Mode>,
}

/// Builds the reduced linear model of `cfg` for a failure set.
pub fn reduced_model(cfg: &VipConfig, strut_model: StrutModel, failures: &[FailureSpec], bus: BusMode) -> anyhow::Result<ReducedModel> {
    reduced(cfg, failures, &LinearOptions::new(strut_model, bus))
}

/// Undamped modes of a reduced model.
pub fn undamped_modes(r: &ReducedModel) -> anyhow::Result<UndampedModes> {
    let n = r.mass.nrows();
    let chol = r.mass.clone().cholesky().ok_or_else(|| anyhow::anyhow!("the reduced mass matrix is not positive definite"))?;
    let l = chol.l();
    let l_inv = l.clone().try_inverse().ok_or_else(|| anyhow::anyhow!("singular mass matrix"))?;
    let k_sym = (&r.stiffness + r.stiffness.transpose()) * 0.5;
    let a = &l_inv * k_sym * l_inv.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(a);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let w: Vec<f64> = order.iter().map(|&i| eig.eigenvalues[i].max(0.0).sqrt()).collect();
    let w_max = w.iter().cloned().fold(0.0, f64::max);
    let zero_modes = w.iter().filter(|&&x| x < ZERO_MODE_RATIO * w_max).count();
    let mut shapes = DMatrix::<f64>::zeros(NV, n);
    for (c, &i) in order.iter().enumerate() {
        let y = eig.eigenvectors.column(i);
        let phi = l_inv.transpose() * y;
        shapes.set_column(c, &(&r.basis * phi));
    }
    Ok(UndampedModes { frequencies_hz: w.iter().map(|x| x / (2.0 * std::f64::consts::PI)).collect(), shapes, zero_modes })
}

/// Flexible modes with damping, from the state-space eigenvalues. The `2 n0`
/// eigenvalues closest to zero belong to the `n0` zero modes and are dropped.
pub fn damped_modes(r: &ReducedModel, zero_modes: usize) -> anyhow::Result<Vec<Mode>> {
    let n = r.mass.nrows();
    let m_inv = r.mass.clone().try_inverse().ok_or_else(|| anyhow::anyhow!("singular mass matrix"))?;
    let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).copy_from(&DMatrix::identity(n, n));
    a.view_mut((n, 0), (n, n)).copy_from(&(-&m_inv * &r.stiffness));
    a.view_mut((n, n), (n, n)).copy_from(&(-&m_inv * &r.damping));
    let mut eig: Vec<Complex<f64>> = a.complex_eigenvalues().iter().cloned().collect();
    eig.sort_by(|x, y| x.norm().total_cmp(&y.norm()));
    let rest = eig.get(2 * zero_modes..).unwrap_or(&[]);
    let scale = rest.iter().map(|s| s.norm()).fold(0.0, f64::max);
    let mut modes: Vec<Mode> = rest
        .iter()
        .filter(|s| s.im > 1e-9 * scale)
        .map(|s| Mode { frequency_hz: s.norm() / (2.0 * std::f64::consts::PI), damping_ratio: -s.re / s.norm() })
        .collect();
    // Overdamped modes show as pairs of real eigenvalues: pair them in order.
    let mut reals: Vec<f64> = rest.iter().filter(|s| s.im.abs() <= 1e-9 * scale).map(|s| s.re).collect();
    reals.sort_by(|x, y| y.total_cmp(x));
    for pair in reals.chunks(2) {
        if let [s1, s2] = pair {
            let w = (s1 * s2).abs().sqrt();
            if w > 0.0 {
                modes.push(Mode { frequency_hz: w / (2.0 * std::f64::consts::PI), damping_ratio: -(s1 + s2) / (2.0 * w) });
            }
        }
    }
    modes.sort_by(|x, y| x.frequency_hz.total_cmp(&y.frequency_hz));
    Ok(modes)
}

/// The whole modal analysis of `cfg` for a failure set.
pub fn modes(cfg: &VipConfig, strut_model: StrutModel, failures: &[FailureSpec], bus: BusMode) -> anyhow::Result<ModalResult> {
    let r = reduced_model(cfg, strut_model, failures, bus)?;
    let und = undamped_modes(&r)?;
    let modes = damped_modes(&r, und.zero_modes)?;
    Ok(ModalResult { bus, failures: failures.to_vec(), zero_modes: und.zero_modes, modes })
}

/// Names the dominant motion of a mode shape (12 coordinates), e.g. `up rz`.
pub fn describe_shape(shape: &[f64], radius_m: f64) -> String {
    const NAMES: [&str; 12] = ["up x", "up y", "up z", "up rx", "up ry", "up rz", "bus x", "bus y", "bus z", "bus rx", "bus ry", "bus rz"];
    // Rotations weigh by a radius so that a rotation and a translation moving the
    // joints alike count alike.
    let w: Vec<f64> = shape.iter().enumerate().map(|(i, x)| if i % 6 >= 3 { x.abs() * radius_m } else { x.abs() }).collect();
    let total: f64 = w.iter().map(|x| x * x).sum();
    let mut idx: Vec<usize> = (0..w.len()).collect();
    idx.sort_by(|&a, &b| w[b].total_cmp(&w[a]));
    let mut parts = Vec::new();
    for &i in idx.iter().take(3) {
        let share = w[i] * w[i] / total.max(f64::MIN_POSITIVE);
        if share >= 0.1 {
            parts.push(format!("{} {:.0}%", NAMES[i], 100.0 * share));
        }
    }
    parts.join(", ")
}
