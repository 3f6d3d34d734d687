//! Reconfiguration of the attitude law for a confirmed failure set: the gains table
//! computed ahead of time on the ground (from the linear models, `fsw-sim` builds it)
//! and the degraded torque law that uses it.
//!
//! **Fractured strut, six-strut platform.** The five struts left leave the up platform a
//! mechanism `q` that no strut force resists. Only a CMG torque with a component along
//! the table's unit direction `b` (bus frame) drives it; the system then conserves a
//! combination of the bus attitude about the lost axis `u` and `q`, so correcting the bus
//! about `u` would drive the platform tens of millimetres per milliradian, far past its
//! stroke. The degraded law therefore:
//!
//! ```text
//!   T = P_B (-K_p P_U e - K_d P_U w) + sum_k b_k tau_k     P_B, P_U: remove span{b_k}, span{u_k}
//!   tau_k = -(kp_k (l_k - l0_k) + kd_k r_k . (w_up - w_bus))   (N m)
//! ```
//!
//! - applies the PD torque only in the plane orthogonal to `b` (it then never drives the
//!   mechanism and still controls the two other bus axes), and only to the error and
//!   rate orthogonal to `u` (so that what it leaves alone is exactly the lost axis);
//! - holds the mechanism at its centre with the `b` component alone, a PD on the
//!   fractured strut's own encoder (`l_k`, m; it reads the joint distance, which only the
//!   mechanism changes) and on the relative rate of the up platform against the bus
//!   along the mechanism's rotation direction `r_k` (up-platform gyro against bus gyro;
//!   the frames are parallel to micro-radians);
//! - corrects the bus about `u` only through the mechanism, within a reservoir of its
//!   stroke: the hold's set point is `l_ref = clamp(x + I, +-reservoir)` with
//!   `x = 2 (u . e) dl/dtheta_u` and `I' = k_i x` (clamped alike): the conservation law
//!   turns a mechanism stretch into a bus turn about `u`, and the integral takes out the
//!   ramp of the drift while the reservoir lasts;
//! - beyond the reservoir, stops correcting the bus about `u`: that error is left to the conservation law. The
//!   momentum the satellite had along the uncontrollable direction at the failure (and
//!   that of the mechanism hold's torque) turns it at a constant rate no actuator on
//!   board can stop (no strut force does work on the mechanism, and the CMG torque cannot
//!   reach that momentum); the alternative, letting the mechanism absorb it, ends on the
//!   end stops. The drift is reported with the lost axis.
//!
//! Gains `kp_k = w_m^2 / (g_q s)`, `kd_k = 2 zeta_m w_m / (g_q |phi_r|)` put the mechanism
//! at `w_m`, `zeta_m` (`g_q`: its acceleration per N m along `b`, `s = dl/dq`, `phi_r` the
//! rotation per unit `q`; see `docs/fault-aware.md`).
//!
//! **Fractured strut, eight-strut platform; stuck strut.** No mechanism: the table holds
//! no `b`, and the law stays the PD (the linear analysis shows every single stuck strut
//! raises the gain margins, so the nominal gains stay; `docs/analysis.md`).
//!
//! **Several failures.** The `b` of every fractured strut is projected out (Gram-Schmidt,
//! bounded by the strut count) and each mechanism is held by its own single-failure gains:
//! an approximation (two fractures leave mechanisms that couple), reported as such.

use nalgebra::{RealField, Vector3};

use crate::consts::MAX_STRUTS;

/// The degraded-mode entry of one fractured strut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FractureGains<T> {
    /// Whether the fracture leaves a mechanism (false on an eight-strut platform).
    pub has_mechanism: bool,
    /// Unit torque direction `b` that drives the mechanism, bus frame.
    pub torque_dir: Vector3<T>,
    /// Unit bus attitude direction `u` lost with the mechanism, bus frame.
    pub lost_axis: Vector3<T>,
    /// Unit rotation direction `r` of the mechanism (up platform relative to the bus).
    pub rotation_dir: Vector3<T>,
    /// `kp`, N m per m of the strut's length change.
    pub kp_nm_per_m: T,
    /// `kd`, N m per rad/s of relative rate along `r`.
    pub kd_nms_per_rad: T,
    /// Strut stretch that turns the bus by one radian about `u` (from the conserved
    /// combination: `dl = s dq`, `c_R dtheta_u + c_q dq = 0`), m/rad.
    pub stretch_per_lost_rad_m: T,
    /// Largest stretch the hold may command to correct the lost axis, m (a share of the
    /// stroke: the rest keeps the platform off its stops).
    pub reservoir_m: T,
    /// Integral gain of the lost-axis correction, 1/s (the drift the momentum at the
    /// failure leaves is a ramp: a proportional set point alone only divides it).
    pub lost_axis_integral_per_s: T,
}

impl<T: RealField + Copy> Default for FractureGains<T> {
    fn default() -> Self {
        let z = Vector3::zeros();
        let zero = T::zero();
        Self {
            has_mechanism: false,
            torque_dir: z,
            lost_axis: z,
            rotation_dir: z,
            kp_nm_per_m: zero,
            kd_nms_per_rad: zero,
            stretch_per_lost_rad_m: zero,
            reservoir_m: zero,
            lost_axis_integral_per_s: zero,
        }
    }
}

/// The table of every single-strut fracture, by strut index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReconfigTable<T> {
    /// Struts in use.
    pub n_struts: u8,
    /// Natural lengths `l0`, m.
    pub natural_length_m: [T; MAX_STRUTS],
    /// What a fracture of each strut does to the law, by strut index (first `n_struts`
    /// used).
    pub fractured: [FractureGains<T>; MAX_STRUTS],
    /// Largest torque the mechanism hold may ask, N m (beyond, it is scaled down).
    pub hold_torque_limit_nm: T,
}

impl<T: RealField + Copy> Default for ReconfigTable<T> {
    fn default() -> Self {
        Self {
            n_struts: 0,
            natural_length_m: [T::zero(); MAX_STRUTS],
            fractured: [FractureGains::default(); MAX_STRUTS],
            hold_torque_limit_nm: T::zero(),
        }
    }
}

/// Why a table was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReconfigError {
    /// `n_struts` is not 6 to `MAX_STRUTS`.
    StrutCount,
    /// An entry (strut index) is not finite, a direction is not a unit vector, or a gain
    /// is negative.
    BadEntry {
        /// Strut index, 0-based.
        strut: usize,
    },
    /// The hold torque limit is not finite and positive.
    HoldLimit,
}

impl core::fmt::Display for ReconfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::StrutCount => write!(f, "reconfiguration table: n_struts must be 6 to {MAX_STRUTS}"),
            Self::BadEntry { strut } => {
                write!(f, "reconfiguration table: the entry of strut index {strut} is not finite, not unit or has a negative gain")
            }
            Self::HoldLimit => write!(f, "reconfiguration table: hold_torque_limit_nm must be finite and positive"),
        }
    }
}

impl core::error::Error for ReconfigError {}

fn is_unit<T: RealField + Copy>(v: &Vector3<T>) -> bool {
    let tol: T = nalgebra::convert(1e-3);
    v.iter().all(|x| x.is_finite()) && (v.norm() - T::one()).abs() < tol
}

impl<T: RealField + Copy> ReconfigTable<T> {
    /// Checks counts, finiteness, unit directions and gain signs.
    pub fn validate(&self) -> Result<(), ReconfigError> {
        let n = usize::from(self.n_struts);
        if !(6..=MAX_STRUTS).contains(&n) {
            return Err(ReconfigError::StrutCount);
        }
        if !(self.hold_torque_limit_nm.is_finite() && self.hold_torque_limit_nm > T::zero()) {
            return Err(ReconfigError::HoldLimit);
        }
        for (i, (g, l0)) in self.fractured.iter().zip(self.natural_length_m.iter()).take(n).enumerate() {
            let gains_ok = g.kp_nm_per_m.is_finite()
                && g.kd_nms_per_rad.is_finite()
                && g.kp_nm_per_m >= T::zero()
                && g.kd_nms_per_rad >= T::zero()
                && g.stretch_per_lost_rad_m.is_finite()
                && g.reservoir_m.is_finite()
                && g.reservoir_m >= T::zero()
                && g.lost_axis_integral_per_s.is_finite()
                && g.lost_axis_integral_per_s >= T::zero();
            let dirs_ok = !g.has_mechanism || (is_unit(&g.torque_dir) && is_unit(&g.lost_axis) && is_unit(&g.rotation_dir));
            if !(gains_ok && dirs_ok && l0.is_finite() && *l0 > T::zero()) {
                return Err(ReconfigError::BadEntry { strut: i });
            }
        }
        Ok(())
    }
}

/// What the degraded law reads of the sensors at an attitude tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldInputs<'a, T> {
    /// Latest valid strut lengths, m (by index; `None` where the encoder is faulty).
    pub strut_length_m: &'a [Option<T>; MAX_STRUTS],
    /// Up-platform rate (up frame), rad/s.
    pub omega_up_rad_s: Vector3<T>,
    /// Bus rate, rad/s.
    pub omega_bus_rad_s: Vector3<T>,
    /// Attitude period (the law's sample time), s.
    pub period_s: T,
}

/// Appends the component of `v` orthogonal to the first `n` vectors of `basis` to it
/// (Gram-Schmidt), if it is not (nearly) in their span.
fn extend_basis<T: RealField + Copy>(basis: &mut [Vector3<T>; 3], n: &mut usize, v: &Vector3<T>) {
    let mut w = *v;
    for e in basis.iter().take(*n) {
        w -= e * e.dot(&w);
    }
    let norm = w.norm();
    if norm > nalgebra::convert(1e-6)
        && let Some(slot) = basis.get_mut(*n)
    {
        *slot = w / norm;
        *n += 1;
    }
}

/// `v` without its components along the first `n` vectors of `basis`.
fn reject<T: RealField + Copy>(basis: &[Vector3<T>; 3], n: usize, v: &Vector3<T>) -> Vector3<T> {
    basis.iter().take(n).fold(*v, |acc, e| acc - e * e.dot(v))
}

/// The degraded torque for the fractured struts `fractured` (indices). Returns the
/// torque and how many mechanisms it holds. Bounded work: at most `MAX_STRUTS`
/// entries. A mechanism whose strut encoder is faulty is held on the rate term alone.
///
/// The PD acts on the error and rate without their components along the lost axes
/// (`P_U`), and its torque is applied without its components along the mechanism
/// torques (`P_B`): `T = P_B (-K_p P_U e - K_d P_U w) + sum_k b_k tau_k`. Removing the lost
/// axis from the error, not only the torque, makes the law's blind direction the
/// physical one: with `P_B` alone the PD would settle the error along `K_p^-1 b`, not
/// along `u`, and keep chasing the lost axis's drift through the other two.
pub fn degraded_torque<T: RealField + Copy>(
    table: &ReconfigTable<T>,
    fractured: &[bool; MAX_STRUTS],
    gains: (&Vector3<T>, &Vector3<T>),
    error: &Vector3<T>,
    inputs: &HoldInputs<'_, T>,
    integrals: &mut [T; MAX_STRUTS],
) -> (Vector3<T>, usize) {
    let (mut b_basis, mut nb) = ([Vector3::zeros(); 3], 0usize);
    let (mut u_basis, mut nu) = ([Vector3::zeros(); 3], 0usize);
    let mut hold = Vector3::zeros();
    let mut held = 0usize;
    let omega_rel = inputs.omega_up_rad_s - inputs.omega_bus_rad_s;
    let entries = table
        .fractured
        .iter()
        .zip(table.natural_length_m.iter())
        .zip(inputs.strut_length_m.iter())
        .zip(fractured.iter())
        .zip(integrals.iter_mut());
    for ((((g, l0), l), is_fractured), integral) in entries.take(usize::from(table.n_struts)) {
        if !*is_fractured || !g.has_mechanism {
            continue;
        }
        extend_basis(&mut b_basis, &mut nb, &g.torque_dir);
        extend_basis(&mut u_basis, &mut nu, &g.lost_axis);
        let stretch = l.map_or(T::zero(), |l| l - *l0);
        // The lost axis's error (rad; the error vector is sin(theta/2) axis) sets the
        // mechanism's set point, within the reservoir: moving the mechanism is the one
        // way left to turn the bus about u.
        let two: T = nalgebra::convert(2.0);
        let wanted = g.stretch_per_lost_rad_m * two * g.lost_axis.dot(error);
        *integral = (*integral + g.lost_axis_integral_per_s * inputs.period_s * wanted).clamp(-g.reservoir_m, g.reservoir_m);
        let reference = (wanted + *integral).clamp(-g.reservoir_m, g.reservoir_m);
        let tau = -(g.kp_nm_per_m * (stretch - reference) + g.kd_nms_per_rad * g.rotation_dir.dot(&omega_rel));
        hold += g.torque_dir * tau;
        held += 1;
    }
    let (kp, kd) = gains;
    let e = reject(&u_basis, nu, error);
    let w = reject(&u_basis, nu, &inputs.omega_bus_rad_s);
    let pd = -kp.component_mul(&e) - kd.component_mul(&w);
    let t = reject(&b_basis, nb, &pd);
    let limit = table.hold_torque_limit_nm;
    let hn = hold.norm();
    if hn > limit && hn > T::zero() {
        hold *= limit / hn;
    }
    (t + hold, held)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> ReconfigTable<f64> {
        let mut t = ReconfigTable { n_struts: 6, hold_torque_limit_nm: 1.0, ..Default::default() };
        t.natural_length_m = [0.3; MAX_STRUTS];
        t.fractured[0] = FractureGains {
            has_mechanism: true,
            torque_dir: Vector3::new(1.0, 0.0, 0.0),
            lost_axis: Vector3::new(1.0, 0.0, 0.0),
            rotation_dir: Vector3::new(0.0, 1.0, 0.0),
            kp_nm_per_m: 100.0,
            kd_nms_per_rad: 10.0,
            stretch_per_lost_rad_m: 0.0,
            reservoir_m: 0.0,
            lost_axis_integral_per_s: 0.0,
        };
        t
    }

    #[test]
    fn projects_out_the_mechanism_torque_and_holds_it() {
        let t = table();
        t.validate().unwrap();
        let mut f = [false; MAX_STRUTS];
        f[0] = true;
        let lengths = [Some(0.301), Some(0.3), Some(0.3), Some(0.3), Some(0.3), Some(0.3), None, None];
        let inputs = HoldInputs {
            strut_length_m: &lengths,
            omega_up_rad_s: Vector3::new(0.0, 0.002, 0.0),
            omega_bus_rad_s: Vector3::zeros(),
            period_s: 0.01,
        };
        let (kp, kd) = (Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.0, 0.0, 0.0));
        let e = Vector3::new(0.5, -0.1, 0.1);
        let (tau, held) = degraded_torque(&t, &f, (&kp, &kd), &e, &inputs, &mut [0.0; MAX_STRUTS]);
        assert_eq!(held, 1);
        // x: the hold alone, -(100 * 0.001 + 10 * 0.002) = -0.12; y, z: the PD's on the
        // error without its x (lost-axis) part.
        assert!((tau - Vector3::new(-0.12, 0.2, -0.3)).norm() < 1e-12, "{tau}");
        // Nothing fractured: the plain PD.
        let (tau, held) = degraded_torque(&t, &[false; MAX_STRUTS], (&kp, &kd), &e, &inputs, &mut [0.0; MAX_STRUTS]);
        assert!((tau - Vector3::new(-0.5, 0.2, -0.3)).norm() < 1e-12 && held == 0, "{tau}");
    }

    #[test]
    fn hold_torque_is_limited_and_bad_tables_refused() {
        let t = table();
        let mut f = [false; MAX_STRUTS];
        f[0] = true;
        let lengths = [Some(0.4), None, None, None, None, None, None, None];
        let inputs =
            HoldInputs { strut_length_m: &lengths, omega_up_rad_s: Vector3::zeros(), omega_bus_rad_s: Vector3::zeros(), period_s: 0.01 };
        let z = Vector3::zeros();
        let (tau, _) = degraded_torque(&t, &f, (&z, &z), &z, &inputs, &mut [0.0; MAX_STRUTS]);
        assert!((tau.norm() - 1.0).abs() < 1e-12);
        let mut bad = table();
        bad.fractured[2].kp_nm_per_m = f64::NAN;
        assert_eq!(bad.validate(), Err(ReconfigError::BadEntry { strut: 2 }));
        let mut bad = table();
        bad.fractured[0].torque_dir = Vector3::new(2.0, 0.0, 0.0);
        assert_eq!(bad.validate(), Err(ReconfigError::BadEntry { strut: 0 }));
        let mut bad = table();
        bad.n_struts = 3;
        assert_eq!(bad.validate(), Err(ReconfigError::StrutCount));
    }
}
