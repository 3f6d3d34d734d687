//! The satellite's surroundings: an optional circular orbit with the gravity gradient on
//! both bodies, and an optional external torque on the bus (constant and/or periodic).
//!
//! **Orbit.** Circular, of rate `n` (rad/s), in the inertial `x-y` plane (orbit normal
//! `+z_e`). The unit position vector of the system's centre of mass from the Earth's
//! centre (nadir to zenith) is `r(t) = (cos(n t + u0), sin(n t + u0), 0)` in `e`, with
//! `u0` the orbit phase. The frame `e` of the model is not rotating and its origin moves
//! with the system's centre of mass in free fall, so gravity enters only as its gradient
//! across the satellite (first order in size / orbit radius, 1e-7 here):
//!
//! ```text
//!   torque on body k about its centre of mass, body frame k:
//!       T_k = 3 n^2 r_k x (I_k r_k),     r_k = A_ke r   (r in body k's frame)
//!   tidal force on body k at its centre of mass, e:
//!       F_k = m_k n^2 (3 r (r . rho_k) - rho_k),   rho_k = c_k - c,  c = (m_p c_p + m_q c_q) / (m_p + m_q)
//! ```
//!
//! The tidal forces sum to zero (`sum m_k rho_k = 0`): they act on the relative position
//! of the two bodies only, and their moment about `c` is the parallel-axis part of the
//! whole satellite's gravity-gradient torque (`mu d^2` with the reduced mass `mu`, 75.6
//! kg m^2 on the reference satellite, about 10 % of the bus's inertia). On a healthy
//! platform they are `mu 3 n^2 d` = 2.4e-4 N against struts of 1e5 N/m (a deflection of
//! nanometres); along a fractured platform's mechanism nothing resists them, which is why
//! they are kept. The two-piece struts' parts (a few kg) feel neither term.
//!
//! **External torque on the bus**, bus frame, N m: `T_c + A sin(2 pi t / P + phi)`.
//!
//! Given an altitude, the orbit rate is Kepler's `n = sqrt(mu_E / a^3)` with
//! `a = R_E + altitude` ([`Orbit::from_altitude_m`]).

use core::f64::consts::TAU;

use nalgebra::{Matrix3, Vector3};

use crate::dynamics::{Inputs, PlantModel};
use crate::state::PlantState;

/// Earth's gravitational parameter, m^3/s^2 (WGS 84).
pub const EARTH_MU_M3_S2: f64 = 3.986_004_418e14;
/// Earth's equatorial radius, m (WGS 84), taken as the radius of a spherical Earth.
pub const EARTH_RADIUS_M: f64 = 6_378_137.0;

/// A circular orbit in the inertial `x-y` plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// Orbit rate `n`, rad/s (> 0).
    pub rate_rad_s: f64,
    /// Argument of latitude at t = 0, `u0`, rad: the angle of `r` from `+x_e`.
    pub phase_rad: f64,
}

impl Orbit {
    /// The circular orbit at `altitude_m` above the spherical Earth:
    /// `n = sqrt(mu_E / (R_E + h)^3)` (Kepler's third law).
    pub fn from_altitude_m(altitude_m: f64, phase_rad: f64) -> Self {
        let a = EARTH_RADIUS_M + altitude_m;
        Self { rate_rad_s: libm::sqrt(EARTH_MU_M3_S2 / (a * a * a)), phase_rad }
    }

    /// Orbit period `2 pi / n`, s.
    pub fn period_s(&self) -> f64 {
        TAU / self.rate_rad_s
    }

    /// Unit position vector (nadir to zenith) at `t_s`, inertial frame.
    #[inline]
    pub fn radial(&self, t_s: f64) -> Vector3<f64> {
        let (s, c) = libm::sincos(self.rate_rad_s * t_s + self.phase_rad);
        Vector3::new(c, s, 0.0)
    }
}

/// A periodic torque `A sin(2 pi t / P + phi)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicTorque {
    /// Amplitude `A`, bus frame, N m.
    pub amplitude_nm: Vector3<f64>,
    /// Period `P`, s (> 0).
    pub period_s: f64,
    /// Phase `phi`, rad.
    pub phase_rad: f64,
}

impl PeriodicTorque {
    /// Its value at `t_s`, N m.
    #[inline]
    pub fn at(&self, t_s: f64) -> Vector3<f64> {
        self.amplitude_nm * libm::sin(TAU * t_s / self.period_s + self.phase_rad)
    }
}

/// The environment of a run. The default is none: no orbit, no external torque.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Environment {
    /// The orbit (gravity gradient on both bodies), if any.
    pub orbit: Option<Orbit>,
    /// Constant external torque on the bus, bus frame, N m.
    pub torque_bus_nm: Vector3<f64>,
    /// Periodic external torque on the bus, if any.
    pub periodic_torque_bus: Option<PeriodicTorque>,
}

/// What the environment needs of the plant: the two bodies' masses and inertias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bodies {
    /// Up platform system mass, kg.
    pub mass_up_kg: f64,
    /// Its inertia about its centre of mass, up frame, kg m^2.
    pub inertia_up: Matrix3<f64>,
    /// Bus mass, kg.
    pub mass_bus_kg: f64,
    /// Its inertia about its centre of mass, bus frame, kg m^2.
    pub inertia_bus: Matrix3<f64>,
}

impl Bodies {
    /// The bodies of `model`.
    pub fn of(model: &PlantModel) -> Self {
        Self { mass_up_kg: model.mass_up_kg, inertia_up: model.inertia_up, mass_bus_kg: model.mass_bus_kg, inertia_bus: model.inertia_bus }
    }
}

/// The environment's loads on the two bodies, each in its own frame (as [`Inputs`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnvironmentLoads {
    /// Tidal force on the up platform at its centre of mass, up frame, N.
    pub force_up_n: Vector3<f64>,
    /// Gravity-gradient torque on the up platform, up frame, N m.
    pub torque_up_nm: Vector3<f64>,
    /// Tidal force on the bus at its centre of mass, bus frame, N.
    pub force_bus_n: Vector3<f64>,
    /// Gravity-gradient plus external torque on the bus, bus frame, N m.
    pub torque_bus_nm: Vector3<f64>,
}

/// The gravity-gradient torque `3 n^2 r x (I r)` on a body of inertia `inertia` (about
/// its centre of mass, body frame) with the unit radial vector `r_body` in its frame, N m.
#[inline]
pub fn gravity_gradient_torque(rate_rad_s: f64, r_body: &Vector3<f64>, inertia: &Matrix3<f64>) -> Vector3<f64> {
    r_body.cross(&(inertia * r_body)) * (3.0 * rate_rad_s * rate_rad_s)
}

/// The tidal acceleration `n^2 (3 r (r . rho) - rho)` of a point at `rho` from the
/// centre of mass in free fall, with the unit radial vector `r` (same frame), m/s^2.
#[inline]
pub fn tidal_acceleration(rate_rad_s: f64, r: &Vector3<f64>, rho: &Vector3<f64>) -> Vector3<f64> {
    (r * (3.0 * r.dot(rho)) - rho) * (rate_rad_s * rate_rad_s)
}

impl Environment {
    /// True if the environment applies any load.
    pub fn is_active(&self) -> bool {
        self.orbit.is_some() || self.periodic_torque_bus.is_some() || self.torque_bus_nm != Vector3::zeros()
    }

    /// The loads at `t_s` on the bodies of `state` (module doc). Allocates nothing.
    pub fn loads(&self, bodies: &Bodies, t_s: f64, state: &PlantState) -> EnvironmentLoads {
        let mut out = EnvironmentLoads { torque_bus_nm: self.torque_bus_nm, ..EnvironmentLoads::default() };
        if let Some(p) = &self.periodic_torque_bus {
            out.torque_bus_nm += p.at(t_s);
        }
        if let Some(orbit) = &self.orbit {
            let n = orbit.rate_rad_s;
            let r = orbit.radial(t_s);
            let (q_up, q_bus) = (state.up.unit_attitude(), state.bus.unit_attitude());
            let (r_up, r_bus) = (q_up.inverse_transform_vector(&r), q_bus.inverse_transform_vector(&r));
            out.torque_up_nm += gravity_gradient_torque(n, &r_up, &bodies.inertia_up);
            out.torque_bus_nm += gravity_gradient_torque(n, &r_bus, &bodies.inertia_bus);
            let (m_up, m_bus) = (bodies.mass_up_kg, bodies.mass_bus_kg);
            let c = (state.up.position_m * m_up + state.bus.position_m * m_bus) / (m_up + m_bus);
            let f_up = tidal_acceleration(n, &r, &(state.up.position_m - c)) * m_up;
            let f_bus = tidal_acceleration(n, &r, &(state.bus.position_m - c)) * m_bus;
            out.force_up_n = q_up.inverse_transform_vector(&f_up);
            out.force_bus_n = q_bus.inverse_transform_vector(&f_bus);
        }
        out
    }

    /// Adds [`Environment::loads`] to `inputs`.
    #[inline]
    pub fn add_to(&self, bodies: &Bodies, t_s: f64, state: &PlantState, inputs: &mut Inputs) {
        let l = self.loads(bodies, t_s, state);
        inputs.force_up_n += l.force_up_n;
        inputs.torque_up_nm += l.torque_up_nm;
        inputs.force_bus_n += l.force_bus_n;
        inputs.torque_bus_nm += l.torque_bus_nm;
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::UnitQuaternion;

    use super::*;
    use crate::state::BodyState;

    /// A body with diagonal inertia turned by `theta` about its x axis, the radial vector
    /// along inertial y: in the body frame `r = (0, cos theta, -sin theta)`, so
    /// `3 n^2 r x (I r)` has the one component `T_x = 3 n^2 (Iy - Iz) sin(theta) cos(theta)`
    /// (derived by hand below).
    #[test]
    fn gravity_gradient_on_a_tilted_body_matches_the_closed_form() {
        let (ix, iy, iz) = (900.0, 800.0, 600.0);
        let inertia = Matrix3::from_diagonal(&Vector3::new(ix, iy, iz));
        let n = 1.1e-3;
        let theta = 0.3_f64;
        // r_body = A_be r_e with the body turned by +theta about x: r_e = y_e gives
        // r_body = (0, cos, -sin). I r = (0, Iy cos, -Iz sin);
        // r x I r: x = r_y (I r)_z - r_z (I r)_y = -Iz cos sin + Iy sin cos = (Iy - Iz) sin cos.
        let expected = Vector3::new(3.0 * n * n * (iy - iz) * theta.sin() * theta.cos(), 0.0, 0.0);
        let q = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), theta);
        let r_body = q.inverse_transform_vector(&Vector3::y());
        let t = gravity_gradient_torque(n, &r_body, &inertia);
        // Two rounding-level products of numbers near 1e-4: 1e-15 relative is 1e-19 N m.
        assert!((t - expected).norm() <= 1e-12 * expected.norm(), "{t} vs {expected}");
        // No torque along a principal axis (equilibria) and none on a sphere.
        assert_eq!(gravity_gradient_torque(n, &Vector3::y(), &inertia), Vector3::zeros());
        assert!(gravity_gradient_torque(n, &r_body, &(Matrix3::identity() * 5.0)).norm() < 1e-18);
    }

    /// Kepler's third law, written separately: T = 2 pi sqrt(a^3 / mu); and the 500 km
    /// orbit's published period, 94.62 min (e.g. any LEO period table).
    #[test]
    fn orbit_rate_from_the_altitude_is_keplers() {
        for h_km in [200.0, 500.0, 800.0, 35_786.0] {
            let a: f64 = 6_378_137.0 + h_km * 1e3;
            let period = 2.0 * core::f64::consts::PI * (a.powi(3) / 3.986_004_418e14).sqrt();
            let orbit = Orbit::from_altitude_m(h_km * 1e3, 0.0);
            assert!((orbit.period_s() - period).abs() <= 1e-12 * period, "{h_km} km: {} vs {period}", orbit.period_s());
        }
        // 94.62 min given to 0.01 min: 0.6 s.
        assert!((Orbit::from_altitude_m(500e3, 0.0).period_s() - 94.62 * 60.0).abs() < 0.6);
        // Geostationary: one sidereal day, 86 164.1 s, to the 0.1 s R_E and mu allow.
        assert!((Orbit::from_altitude_m(35_786e3, 0.0).period_s() - 86_164.1).abs() < 2.0);
    }

    /// The tidal forces sum to zero, and their moment about the centre of mass is the
    /// parallel-axis gravity-gradient torque `3 n^2 r x (J r)`, `J = mu (d^2 1 - d d^T)`.
    #[test]
    fn tidal_forces_are_internal_and_make_the_parallel_axis_torque() {
        let bodies = Bodies { mass_up_kg: 60.0, inertia_up: Matrix3::identity(), mass_bus_kg: 1200.0, inertia_bus: Matrix3::identity() };
        let env = Environment { orbit: Some(Orbit { rate_rad_s: 1e-3, phase_rad: 0.4 }), ..Environment::default() };
        let state =
            PlantState { up: BodyState::at_rest(Vector3::new(0.2, -0.1, 1.15)), bus: BodyState::at_rest(Vector3::new(0.01, 0.0, 0.0)) };
        let t = 123.0;
        let l = env.loads(&bodies, t, &state);
        assert!((l.force_up_n + l.force_bus_n).norm() < 1e-18);
        let m = 60.0 * 1200.0 / 1260.0;
        let d = state.up.position_m - state.bus.position_m;
        let j = (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * m;
        let r = env.orbit.map(|o| o.radial(t)).unwrap_or_default();
        let expected = r.cross(&(j * r)) * 3e-6;
        let c = (state.up.position_m * 60.0 + state.bus.position_m * 1200.0) / 1260.0;
        let moment = (state.up.position_m - c).cross(&l.force_up_n) + (state.bus.position_m - c).cross(&l.force_bus_n);
        assert!((moment - expected).norm() <= 1e-12 * expected.norm(), "{moment} vs {expected}");
    }

    #[test]
    fn periodic_and_constant_torques_add_on_the_bus() {
        let env = Environment {
            orbit: None,
            torque_bus_nm: Vector3::new(1e-5, 0.0, 0.0),
            periodic_torque_bus: Some(PeriodicTorque { amplitude_nm: Vector3::new(0.0, 2e-5, 0.0), period_s: 100.0, phase_rad: 0.5 }),
        };
        let b = Bodies { mass_up_kg: 1.0, inertia_up: Matrix3::identity(), mass_bus_kg: 1.0, inertia_bus: Matrix3::identity() };
        let l = env.loads(&b, 25.0, &PlantState::reference(Vector3::z()));
        let s = (core::f64::consts::FRAC_PI_2 + 0.5).sin();
        assert!((l.torque_bus_nm - Vector3::new(1e-5, 2e-5 * s, 0.0)).norm() < 1e-20);
        assert_eq!((l.force_up_n, l.torque_up_nm, l.force_bus_n), (Vector3::zeros(), Vector3::zeros(), Vector3::zeros()));
        assert!(env.is_active() && !Environment::default().is_active());
    }
}
