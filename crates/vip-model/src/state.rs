//! State of the two free rigid bodies (bus, up platform system) in inertial space.
//!
//! Each body: position and velocity of its centre of mass in the inertial frame `e`
//! (m, m/s), attitude as the quaternion `q_e_from_body` (maps body-frame vectors to
//! `e`), angular velocity in its own body frame (rad/s). The quaternion obeys
//! `q' = 1/2 q (x) [0, omega]` and is renormalised after every integrator step.

use nalgebra::{Matrix3, Quaternion, SVector, UnitQuaternion, Vector3};

use crate::consts::NV;

/// Generalised velocity `v = [t'; omega_p; d'; omega_q]`: up platform velocity (e),
/// up platform rate (u), bus velocity (e), bus rate (d).
pub type GenVec = SVector<f64, NV>;

/// State of one rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Centre of mass, inertial frame, m.
    pub position_m: Vector3<f64>,
    /// Centre-of-mass velocity, inertial frame, m/s.
    pub velocity_m_s: Vector3<f64>,
    /// Attitude `q_e_from_body` (unit after each step).
    pub attitude: Quaternion<f64>,
    /// Angular velocity, body frame, rad/s.
    pub omega_rad_s: Vector3<f64>,
}

impl BodyState {
    /// A body at rest at `position_m`, axes parallel to the inertial frame.
    pub fn at_rest(position_m: Vector3<f64>) -> Self {
        Self { position_m, velocity_m_s: Vector3::zeros(), attitude: Quaternion::identity(), omega_rad_s: Vector3::zeros() }
    }

    /// The attitude as a unit quaternion.
    #[inline]
    pub fn unit_attitude(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::new_normalize(self.attitude)
    }

    /// The rotation matrix `A_e_body`.
    #[inline]
    pub fn rotation(&self) -> Matrix3<f64> {
        self.unit_attitude().to_rotation_matrix().into_inner()
    }

    /// This state advanced by `h` times the derivative `d`.
    #[inline]
    pub fn advanced(&self, d: &BodyRate, h: f64) -> Self {
        Self {
            position_m: self.position_m + d.velocity_m_s * h,
            velocity_m_s: self.velocity_m_s + d.acceleration_m_s2 * h,
            attitude: self.attitude + d.attitude_rate * h,
            omega_rad_s: self.omega_rad_s + d.angular_acceleration_rad_s2 * h,
        }
    }

    /// Renormalises the quaternion (after an integrator step).
    #[inline]
    pub fn normalise(&mut self) {
        let n = self.attitude.norm();
        if n > 0.0 {
            self.attitude /= n;
        }
    }

    /// True if every component is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        // x * 0 is 0 for every finite x and NaN for an infinite or NaN one: one
        // branch-free sum instead of thirteen tests.
        let zero = |v: &[f64]| v.iter().fold(0.0, |acc, x| acc + x * 0.0);
        let sum = zero(self.position_m.as_slice())
            + zero(self.velocity_m_s.as_slice())
            + zero(self.attitude.coords.as_slice())
            + zero(self.omega_rad_s.as_slice());
        sum == 0.0
    }
}

/// Time derivative of a [`BodyState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyRate {
    /// Position rate, m/s (the velocity).
    pub velocity_m_s: Vector3<f64>,
    /// Acceleration, inertial, m/s^2.
    pub acceleration_m_s2: Vector3<f64>,
    /// Quaternion rate `1/2 q (x) [0, omega]`.
    pub attitude_rate: Quaternion<f64>,
    /// Angular acceleration, body frame, rad/s^2.
    pub angular_acceleration_rad_s2: Vector3<f64>,
}

impl BodyRate {
    /// Weighted sum `a + w b`, for the integrator.
    #[inline]
    pub fn plus_scaled(&self, b: &Self, w: f64) -> Self {
        Self {
            velocity_m_s: self.velocity_m_s + b.velocity_m_s * w,
            acceleration_m_s2: self.acceleration_m_s2 + b.acceleration_m_s2 * w,
            attitude_rate: self.attitude_rate + b.attitude_rate * w,
            angular_acceleration_rad_s2: self.angular_acceleration_rad_s2 + b.angular_acceleration_rad_s2 * w,
        }
    }
}

/// Kinematic part of the derivative: `q' = 1/2 q (x) [0, omega]`.
#[inline]
pub fn quaternion_rate(q: &Quaternion<f64>, omega_body: &Vector3<f64>) -> Quaternion<f64> {
    q * Quaternion::from_imag(*omega_body) * 0.5
}

/// State of the plant: the two bodies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantState {
    /// The up platform system (up platform + CMGs).
    pub up: BodyState,
    /// The bus (with the down platform).
    pub bus: BodyState,
}

impl PlantState {
    /// The reference pose: bus at the origin, up platform at its configured position,
    /// both at rest with axes parallel to the inertial frame.
    pub fn reference(up_position_bus_m: Vector3<f64>) -> Self {
        Self { up: BodyState::at_rest(up_position_bus_m), bus: BodyState::at_rest(Vector3::zeros()) }
    }

    /// The generalised velocity `[t'; omega_p; d'; omega_q]`.
    #[inline]
    pub fn velocity(&self) -> GenVec {
        let mut v = GenVec::zeros();
        v.fixed_rows_mut::<3>(0).copy_from(&self.up.velocity_m_s);
        v.fixed_rows_mut::<3>(3).copy_from(&self.up.omega_rad_s);
        v.fixed_rows_mut::<3>(6).copy_from(&self.bus.velocity_m_s);
        v.fixed_rows_mut::<3>(9).copy_from(&self.bus.omega_rad_s);
        v
    }

    /// Replaces the generalised velocity.
    pub fn set_velocity(&mut self, v: &GenVec) {
        self.up.velocity_m_s = v.fixed_rows::<3>(0).into_owned();
        self.up.omega_rad_s = v.fixed_rows::<3>(3).into_owned();
        self.bus.velocity_m_s = v.fixed_rows::<3>(6).into_owned();
        self.bus.omega_rad_s = v.fixed_rows::<3>(9).into_owned();
    }

    /// This state advanced by `h` times the derivative `d`.
    #[inline]
    pub fn advanced(&self, d: &PlantRate, h: f64) -> Self {
        Self { up: self.up.advanced(&d.up, h), bus: self.bus.advanced(&d.bus, h) }
    }

    /// Renormalises both quaternions.
    #[inline]
    pub fn normalise(&mut self) {
        self.up.normalise();
        self.bus.normalise();
    }

    /// True if every component is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.up.is_finite() && self.bus.is_finite()
    }

    /// Attitude of the up platform relative to the bus, `q_bus_from_up`.
    pub fn up_attitude_in_bus(&self) -> UnitQuaternion<f64> {
        self.bus.unit_attitude().inverse() * self.up.unit_attitude()
    }

    /// Position of the up platform's centre of mass relative to the bus's, bus frame, m.
    pub fn up_position_in_bus_m(&self) -> Vector3<f64> {
        self.bus.unit_attitude().inverse_transform_vector(&(self.up.position_m - self.bus.position_m))
    }
}

/// Time derivative of a [`PlantState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantRate {
    /// Of the up platform.
    pub up: BodyRate,
    /// Of the bus.
    pub bus: BodyRate,
}

impl PlantRate {
    /// All zero.
    #[inline]
    pub fn zero() -> Self {
        let body = BodyRate {
            velocity_m_s: Vector3::zeros(),
            acceleration_m_s2: Vector3::zeros(),
            attitude_rate: Quaternion::new(0.0, 0.0, 0.0, 0.0),
            angular_acceleration_rad_s2: Vector3::zeros(),
        };
        Self { up: body, bus: body }
    }

    /// Weighted sum `a + w b`, for the integrator.
    #[inline]
    pub fn plus_scaled(&self, b: &Self, w: f64) -> Self {
        Self { up: self.up.plus_scaled(&b.up, w), bus: self.bus.plus_scaled(&b.bus, w) }
    }
}
