//! The mechanism a fractured strut leaves, from the linear model: which torque drives
//! it, which bus attitude direction is lost, how far the platform must travel to
//! correct that direction, and the gains of the fault-aware controller's degraded mode.
//!
//! **Subspace.** With the bus free and the system's centre of mass held, the motions no
//! strut resists are the three rigid rotations `R` of the whole satellite about its centre
//! of mass and the mechanism `q`: the held-bus zero mode `phi` (mass-normalised, up
//! platform's six coordinates) relative to the bus, both carried by the translation
//! `-m_up / (m_up + m_bus) phi_t` that keeps the centre of mass. In the coordinates `r = [R; q]` (12 x 4 basis `V`):
//!
//! ```text
//!   M4 r'' = F tau,      M4 = V^T M V,   F = V^T B_tau      (tau: CMG torque on the up platform)
//! ```
//!
//! `F` has rank 3 in a 4-dimensional space, so with `n` spanning the null space of `F^T`
//! the combination `n^T M4 r` is conserved whatever torque is applied (it starts and stays
//! at its initial value, a position-level invariant: the bodies start at rest). Hence:
//! - the **lost axis** `u = normalise((n^T M4)_R)`: the bus attitude component along
//!   `u` changes only if the mechanism moves, by `dq = -(n^T M4)_R . u / (n^T M4)_q` per
//!   radian; the fractured strut's length changes by `s dq` (`s = dl/dq`);
//! - the **mechanism torque** `b = normalise(row q of M4^-1 F)`: torques orthogonal to `b`
//!   leave `q'' = 0`; the degraded mode applies the attitude law in that plane and uses
//!   the `b` component only to hold the mechanism: `tau_b = -(w_m^2 q + 2 zeta_m w_m q') /
//!   g_q` with `g_q = (M4^-1 F b)_q`, `q` from the fractured strut's encoder (`q = dl / s`)
//!   and `q'` from the up-platform gyro against the bus gyro
//!   (`w_up - w_bus = phi_r q'` for the relative rotation `phi_r` of the shape).

use nalgebra::{DMatrix, DVector, Vector3};
use serde::Serialize;
use vip_model::{FailureKind, StrutModel, VipConfig};

use crate::analysis::linear;
use crate::analysis::modes;
use crate::analysis::options::{BusMode, LinearOptions};
use crate::input::failures::FailureSpec;

/// The mechanism of one fractured strut.
#[derive(Debug, Clone, Serialize)]
pub struct Mechanism {
    /// The fractured strut's id.
    pub strut: u8,
    /// Held-bus mechanism shape, mass-normalised: up platform displacement (m) and
    /// rotation (rad) per unit `q`.
    pub shape: [f64; 6],
    /// Unit direction of the shape's rotation part (up = bus frame at the reference).
    pub rotation_dir: [f64; 3],
    /// Norm of the shape's rotation part, rad per unit `q`.
    pub rotation_per_q: f64,
    /// `s = dl/dq`: the fractured strut's length per unit `q`, m.
    pub length_per_q: f64,
    /// Unit torque direction `b` that drives the mechanism (bus frame).
    pub torque_dir: [f64; 3],
    /// `g_q = q''` per N m of torque along `b`.
    pub q_accel_per_nm: f64,
    /// Unit bus attitude direction `u` that cannot be corrected without the mechanism.
    pub lost_axis: [f64; 3],
    /// Fractured strut travel needed to turn the bus by 1 mrad about the lost axis, m.
    pub travel_per_mrad_m: f64,
    /// The conserved combination `c_R . theta_bus + c_q q` (from rest it stays 0): `c_R`,
    /// normalised so that `|c_R| = 1`.
    pub conserved_rotation: [f64; 3],
    /// `c_q`, per unit `q` (same normalisation).
    pub conserved_q: f64,
    /// Largest share of the mechanism's `q''` that a unit torque orthogonal to `b`
    /// produces, relative to a unit torque along `b` (0 in exact arithmetic).
    pub leak_orthogonal: f64,
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The held-bus mechanism shape `phi` (up platform's six coordinates, mass-normalised,
/// signed so that `s > 0`) and `s = dl/dq` of strut `strut` fractured, or `None` if
/// the fracture leaves no mechanism.
fn held_mechanism(cfg: &VipConfig, strut_model: StrutModel, strut: u8) -> anyhow::Result<Option<([f64; 6], f64)>> {
    let fail = [FailureSpec::new(strut, FailureKind::Fractured)];
    let held = modes::reduced_model(cfg, strut_model, &fail, BusMode::Fixed)?;
    let und = modes::undamped_modes(&held)?;
    if und.zero_modes == 0 {
        return Ok(None);
    }
    if und.zero_modes > 1 {
        anyhow::bail!("strut {strut} fractured leaves {} mechanisms; one expected", und.zero_modes);
    }
    let mut phi = [0.0; 6];
    for (p, x) in phi.iter_mut().zip(und.shapes.column(0).iter()) {
        *p = *x;
    }
    // s = dl/dq from the linear model's strut-length output with the strut fractured;
    // the shape's sign is chosen so that s > 0 (q grows as the strut extends).
    let ss = linear::state_space(cfg, &fail, &LinearOptions::new(strut_model, BusMode::Fixed))?;
    let idx = cfg.struts.iter().position(|s| s.id == strut).ok_or_else(|| anyhow::anyhow!("no strut {strut}"))?;
    let row = ss.output_index(linear::Output::StrutLength(idx)).ok_or_else(|| anyhow::anyhow!("no length output"))?;
    let y_phi = ss.basis.transpose() * DVector::from_iterator(12, phi.iter().cloned().chain(std::iter::repeat_n(0.0, 6)));
    let mut s = (0..ss.n()).map(|k| ss.c[(row, k)] * y_phi[k]).sum::<f64>();
    if s < 0.0 {
        phi.iter_mut().for_each(|x| *x = -*x);
        s = -s;
    }
    Ok(Some((phi, s)))
}

/// `M4 = V^T M V` and `F = V^T B_tau` in the coordinates `r = [R; q]` of the rigid
/// rotations and the mechanism `phi`, carried so that the centre of mass stays.
fn subspace(
    cfg: &VipConfig,
    strut_model: StrutModel,
    phi_t: &Vector3<f64>,
    phi_r: &Vector3<f64>,
) -> anyhow::Result<(DMatrix<f64>, DMatrix<f64>)> {
    // The free model's mass matrix in full coordinates and the basis V.
    let free = linear::reduced(cfg, &[], &LinearOptions::new(strut_model, BusMode::Free))?;
    let t = &free.basis;
    let m_full = t * &free.mass * t.transpose(); // T is orthonormal and square for the free nominal model
    let (mb, mu) = (cfg.bus.mass_kg, cfg.up.body.mass_kg);
    let mut v = DMatrix::<f64>::zeros(12, 4);
    for (k, axis) in [Vector3::x(), Vector3::y(), Vector3::z()].iter().enumerate() {
        v.set_column(k, &linear::rigid_rotation(cfg, axis));
    }
    // The mechanism is a motion of the platform relative to the bus: carried by a common
    // translation that keeps the centre of mass, it stays in the null space of K.
    let carry = -phi_t * (mu / (mu + mb));
    for i in 0..3 {
        v[(i, 3)] = phi_t[i] + carry[i];
        v[(3 + i, 3)] = phi_r[i];
        v[(6 + i, 3)] = carry[i];
    }
    let m4 = v.transpose() * &m_full * &v;
    // A pure torque on the up platform: generalised force on its rotation coordinates.
    let mut b_tau = DMatrix::<f64>::zeros(12, 3);
    for i in 0..3 {
        b_tau[(3 + i, i)] = 1.0;
    }
    let f = v.transpose() * &b_tau;
    Ok((m4, f))
}

/// The mechanism of `cfg` with strut `strut` (id) fractured, or `None` if that leaves no
/// mechanism (an eight-strut platform).
pub fn mechanism(cfg: &VipConfig, strut_model: StrutModel, strut: u8) -> anyhow::Result<Option<Mechanism>> {
    let Some((phi, s)) = held_mechanism(cfg, strut_model, strut)? else {
        return Ok(None);
    };
    let phi_t = Vector3::new(phi[0], phi[1], phi[2]);
    let phi_r = Vector3::new(phi[3], phi[4], phi[5]);
    let (m4, f) = subspace(cfg, strut_model, &phi_t, &phi_r)?;
    let m4_inv = m4.clone().try_inverse().ok_or_else(|| anyhow::anyhow!("singular mechanism mass matrix"))?;
    let acc = &m4_inv * &f; // 4 x 3: r'' per unit torque
    let g_row = Vector3::new(acc[(3, 0)], acc[(3, 1)], acc[(3, 2)]);
    let b = g_row.normalize();
    let g_q = g_row.dot(&b);
    // Null space of F^T (F is 4 x 3 of rank 3): the eigenvector of F F^T with the
    // smallest eigenvalue.
    let eig = nalgebra::SymmetricEigen::new(&f * f.transpose());
    let k_min = eig.eigenvalues.imin();
    let n: DVector<f64> = eig.eigenvectors.column(k_min).into_owned();
    let w = m4.transpose() * &n;
    let w_r = Vector3::new(w[0], w[1], w[2]);
    let u = w_r.normalize();
    let dq_per_rad = -w_r.dot(&u) / w[3];

    let mut leak: f64 = 0.0;
    for e in [Vector3::x(), Vector3::y(), Vector3::z()] {
        let o = e - b * b.dot(&e);
        if o.norm() > 1e-6 {
            leak = leak.max((g_row.dot(&o.normalize()) / g_q).abs());
        }
    }
    Ok(Some(Mechanism {
        strut,
        shape: phi,
        rotation_dir: arr(&phi_r.normalize()),
        rotation_per_q: phi_r.norm(),
        length_per_q: s,
        torque_dir: arr(&b),
        q_accel_per_nm: g_q,
        lost_axis: arr(&u),
        travel_per_mrad_m: (s * dq_per_rad * 1e-3).abs(),
        conserved_rotation: arr(&u),
        conserved_q: w[3] / w_r.norm(),
        leak_orthogonal: leak,
    }))
}
