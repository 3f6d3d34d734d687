//! What stops a free mechanism in hardware: the joints' angular limits and the
//! clearance between the up platform and the bus, as stiff, damped contacts like the
//! struts' end stops. Both are optional; a model without them has none of this.
//!
//! **Joint limits.** Each joint has a neutral axis `n`: the strut direction at the
//! reference pose, fixed in the body the joint is mounted on (universal joint: the bus,
//! `n_e = A_ed n_d`; spherical joint: the up platform, `n_e = A_eu n_u`). With the strut
//! direction `s` (e) and `theta = atan2(|s x n_e|, s . n_e)` the angle between them,
//! beyond the cone half-angle `theta_c`:
//!
//! ```text
//! e = (s x n_e) / |s x n_e|                 (rotating s about e turns it toward n_e)
//! theta' = (w_b - w_l) . e                  (w_b: the body's rate, w_l: the strut's, e)
//! T = max(0, k_j (theta - theta_c) + c_j theta')     N m
//! ```
//! The joint applies `+T e` to the strut and `-T e` to its body. The strut carries it as
//! joint friction is carried (`crate::strut`): the transverse torque `tau` on the strut is
//! balanced by the force couple `(tau x s) / l` on the up platform at `b`, its opposite
//! on the bus at `a`. A two-piece strut's parts share the strut's rate `w_l`, so a
//! transverse torque on the part at the joint enters the equations (Kane's generalised
//! force `tau . w_l`) as the same couple: one formula serves both fidelities. The
//! potential `1/2 k_j (theta - theta_c)^2` is counted in the energy. A fractured strut
//! transmits nothing, so its joints' limits do not act (eq. (2)).
//!
//! **Clearance.** `N` points `r_k` on a circle of radius `R` about the up frame's z axis,
//! in the plane of the spherical joints (their mean z), against a plane fixed in the bus,
//! normal to the bus's +z (the direction from the bus to the up platform of every shipped
//! configuration), `gap` below the points at the reference pose. With `x_k = t + A_eu r_k`,
//! `n_e = A_ed z` and `h = z_ref - gap` (`z_ref`: the points' bus-frame height at the
//! reference pose):
//!
//! ```text
//! delta_k = h - n_e . (x_k - d)                               (penetration, m)
//! delta_k' = -n_e . (x_k' - d' - w_q x (x_k - d))
//! F_k = max(0, k_c delta_k + c_c delta_k') n_e                (on the up platform at x_k, N)
//! ```
//! and `-F_k` on the bus at the same point, so the pair is internal (momentum is kept).
//! The potential is `sum 1/2 k_c delta_k^2`.

use nalgebra::Vector3;

use crate::config::{ClearanceConfig, MAX_CLEARANCE_POINTS, VipConfig};
use crate::consts::MAX_STRUTS;
use crate::failure::StrutStatus;
use crate::kinematics::{BodyFrame, StrutKinematics, mul3, strut_kinematics};

/// One joint's limit: neutral axis in its body's frame, cone half-angle, contact law.
#[derive(Debug, Clone, Copy, PartialEq)]
struct JointLimit {
    neutral: Vector3<f64>,
    limit_rad: f64,
    /// `cos(limit_rad)`: inside the cone when `s . n_e` is at least this.
    cos_limit: f64,
    stiffness: f64,
    damping: f64,
}

impl JointLimit {
    /// `(penetration, axis e, torque T)` against `n_e`, or `None` inside the cone.
    #[inline]
    fn contact(&self, s: &Vector3<f64>, w_strut: &Vector3<f64>, body: &BodyFrame) -> Option<(f64, Vector3<f64>, f64)> {
        let n_e = mul3(&body.rotation, &self.neutral);
        let cos = s.dot(&n_e);
        // Inside the cone (the usual case) costs one product; the margin leaves angles
        // within rounding of the limit to the exact test below.
        if cos > self.cos_limit + 1e-12 {
            return None;
        }
        let x = s.cross(&n_e);
        let sin = x.norm();
        let theta = libm::atan2(sin, cos);
        let pen = theta - self.limit_rad;
        if !positive(pen) || sin <= 0.0 {
            return None;
        }
        let e = x / sin;
        let rate = (body.omega_e - w_strut).dot(&e);
        Some((pen, e, (self.stiffness * pen + self.damping * rate).max(0.0)))
    }
}

/// The clearance as the dynamics uses it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Clearance {
    points_up: [Vector3<f64>; MAX_CLEARANCE_POINTS],
    n: usize,
    /// Plane height along the bus's +z, bus frame, m.
    plane_m: f64,
    stiffness: f64,
    damping: f64,
}

/// Loads of the contacts on the two bodies, e: force and moment about each centre of mass.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactLoads {
    /// Force on the up platform, N.
    pub force_up: Vector3<f64>,
    /// Moment on the up platform about its centre of mass, N m.
    pub moment_up: Vector3<f64>,
    /// Force on the bus, N.
    pub force_bus: Vector3<f64>,
    /// Moment on the bus about its centre of mass, N m.
    pub moment_bus: Vector3<f64>,
}

/// What the contacts do in one state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactReport {
    /// Universal-joint limit torque of each strut (by index), N m (0: inside the cone).
    pub universal_torque_nm: [f64; MAX_STRUTS],
    /// Spherical-joint limit torque of each strut, N m.
    pub spherical_torque_nm: [f64; MAX_STRUTS],
    /// Joints beyond their cone (penetrating), over all struts.
    pub joints_in_contact: u8,
    /// Clearance points penetrating the bus plane.
    pub clearance_points_in_contact: u8,
    /// Sum of the clearance contact forces (normal to the plane), N.
    pub clearance_force_n: f64,
    /// Largest clearance contact force at one point, N.
    pub clearance_point_force_max_n: f64,
}

/// The joint limits and clearance of a model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    universal: [Option<JointLimit>; MAX_STRUTS],
    spherical: [Option<JointLimit>; MAX_STRUTS],
    n_struts: usize,
    any_joint: bool,
    clearance: Option<Clearance>,
}

impl ContactModel {
    /// The contacts of a validated configuration.
    pub fn new(cfg: &VipConfig) -> Self {
        let mut universal = [None; MAX_STRUTS];
        let mut spherical = [None; MAX_STRUTS];
        for (i, s) in cfg.struts.iter().enumerate() {
            let j = &s.params.joint_limits;
            let l = cfg.up.position_bus_m + s.p_up_m - s.q_bus_m;
            let norm = l.norm();
            // The two frames are parallel at the reference pose: one axis serves both.
            let neutral = if norm > 0.0 { l / norm } else { Vector3::z() };
            let limit = |a: Option<f64>| {
                a.map(|limit_rad| JointLimit {
                    neutral,
                    limit_rad,
                    cos_limit: libm::cos(limit_rad),
                    stiffness: j.stiffness_nm_rad,
                    damping: j.damping_nms_rad,
                })
            };
            if let (Some(u), Some(p)) = (universal.get_mut(i), spherical.get_mut(i)) {
                *u = limit(j.universal_rad);
                *p = limit(j.spherical_rad);
            }
        }
        let any_joint = universal.iter().chain(spherical.iter()).any(Option::is_some);
        Self { universal, spherical, n_struts: cfg.struts.len(), any_joint, clearance: cfg.up.clearance.map(|c| clearance(cfg, &c)) }
    }

    /// True if any contact is modelled.
    #[inline]
    pub fn is_active(&self) -> bool {
        self.any_joint || self.clearance.is_some()
    }

    /// True if some joint is limited.
    pub fn has_joint_limits(&self) -> bool {
        self.any_joint
    }

    /// True if the clearance is modelled.
    pub fn has_clearance(&self) -> bool {
        self.clearance.is_some()
    }

    /// Visits every joint contact: `f(strut index, kinematics, universal?, penetration, e, T)`.
    #[inline]
    fn for_each_joint(
        &self,
        up: &BodyFrame,
        bus: &BodyFrame,
        struts: &[crate::strut::Strut],
        status: &[StrutStatus],
        mut f: impl FnMut(usize, &StrutKinematics, bool, f64, &Vector3<f64>, f64),
    ) {
        if !self.any_joint {
            return;
        }
        for (i, s) in struts.iter().enumerate().take(self.n_struts) {
            let (u, p) = (self.universal.get(i).copied().flatten(), self.spherical.get(i).copied().flatten());
            if (u.is_none() && p.is_none()) || matches!(status.get(i), Some(StrutStatus::Fractured)) {
                continue;
            }
            let k = strut_kinematics(up, bus, &s.q_bus_m, &s.p_up_m);
            for (lim, body, is_u) in [(u, bus, true), (p, up, false)] {
                if let Some((pen, e, t)) = lim.and_then(|l| l.contact(&k.dir, &k.omega_strut, body)) {
                    f(i, &k, is_u, pen, &e, t);
                }
            }
        }
    }

    /// Visits every clearance point in contact: `f(point e, arm on the up platform e,
    /// arm on the bus e, penetration, force on the up platform e)`.
    #[inline]
    fn for_each_point(&self, up: &BodyFrame, bus: &BodyFrame, mut f: impl FnMut(&Vector3<f64>, &Vector3<f64>, f64, &Vector3<f64>)) {
        let Some(c) = &self.clearance else { return };
        let n_e = bus.rotation.column(2).into_owned();
        // Height of point r above the bus centre along n_e: h0 + m . r, m = A_ue n_e:
        // three products per point to find the (usually none) in contact.
        let m = crate::kinematics::tr_mul3(&up.rotation, &n_e);
        let h0 = n_e.dot(&(up.position_m - bus.position_m));
        for r in c.points_up.iter().take(c.n) {
            if !positive(c.plane_m - (h0 + m.dot(r)) + 1e-12) {
                continue;
            }
            let (x, x_rate, arm_up) = up.point(r);
            let arm_bus = x - bus.position_m;
            let pen = c.plane_m - n_e.dot(&arm_bus);
            if !positive(pen) {
                continue;
            }
            let rel = x_rate - bus.velocity_m_s - bus.omega_e.cross(&arm_bus);
            let force = (c.stiffness * pen - c.damping * n_e.dot(&rel)).max(0.0);
            f(&arm_up, &arm_bus, pen, &(n_e * force));
        }
    }

    /// The contacts' loads on the two bodies in this state (e); `None` when nothing is in
    /// contact (so that nothing, not even a zero, is added to the other loads).
    #[inline]
    pub fn loads(&self, up: &BodyFrame, bus: &BodyFrame, struts: &[crate::strut::Strut], status: &[StrutStatus]) -> Option<ContactLoads> {
        let mut l = ContactLoads::default();
        let mut any = false;
        self.for_each_joint(up, bus, struts, status, |_, k, is_u, _, e, t| {
            any = true;
            let torque_strut = e * t;
            let couple = torque_strut.cross(&k.dir) * k.inv_length_m;
            l.force_up += couple;
            l.moment_up += k.arm_p.cross(&couple);
            l.force_bus -= couple;
            l.moment_bus -= k.arm_q.cross(&couple);
            if is_u {
                l.moment_bus -= torque_strut;
            } else {
                l.moment_up -= torque_strut;
            }
        });
        self.for_each_point(up, bus, |arm_up, arm_bus, _, f| {
            any = true;
            l.force_up += f;
            l.moment_up += arm_up.cross(f);
            l.force_bus -= f;
            l.moment_bus -= arm_bus.cross(f);
        });
        any.then_some(l)
    }

    /// What the contacts do in this state.
    pub fn report(&self, up: &BodyFrame, bus: &BodyFrame, struts: &[crate::strut::Strut], status: &[StrutStatus]) -> ContactReport {
        let mut r = ContactReport::default();
        self.for_each_joint(up, bus, struts, status, |i, _, is_u, _, _, t| {
            let slot = if is_u { r.universal_torque_nm.get_mut(i) } else { r.spherical_torque_nm.get_mut(i) };
            if let Some(x) = slot {
                *x = t;
            }
            r.joints_in_contact = r.joints_in_contact.saturating_add(1);
        });
        self.for_each_point(up, bus, |_, _, _, f| {
            let n = f.norm();
            r.clearance_points_in_contact = r.clearance_points_in_contact.saturating_add(1);
            r.clearance_force_n += n;
            r.clearance_point_force_max_n = r.clearance_point_force_max_n.max(n);
        });
        r
    }

    /// Potential energy stored in the contacts, J.
    pub fn energy(&self, up: &BodyFrame, bus: &BodyFrame, struts: &[crate::strut::Strut], status: &[StrutStatus]) -> f64 {
        let mut e = 0.0;
        self.for_each_joint(up, bus, struts, status, |i, _, is_u, pen, _, _| {
            let lim = if is_u { self.universal.get(i) } else { self.spherical.get(i) };
            let k = lim.copied().flatten().map_or(0.0, |l| l.stiffness);
            e += 0.5 * k * pen * pen;
        });
        let k = self.clearance.map_or(0.0, |c| c.stiffness);
        self.for_each_point(up, bus, |_, _, pen, _| e += 0.5 * k * pen * pen);
        e
    }
}

/// `x > 0` (false for NaN: a non-finite state makes no contact; the plant reports it).
#[inline]
fn positive(x: f64) -> bool {
    x > 0.0
}

/// The clearance's points and plane from the configuration.
fn clearance(cfg: &VipConfig, c: &ClearanceConfig) -> Clearance {
    let n = c.points.min(MAX_CLEARANCE_POINTS);
    let z = if cfg.struts.is_empty() { 0.0 } else { cfg.struts.iter().map(|s| s.p_up_m.z).sum::<f64>() / cfg.struts.len() as f64 };
    let mut points_up = [Vector3::zeros(); MAX_CLEARANCE_POINTS];
    for (k, p) in points_up.iter_mut().enumerate().take(n) {
        let phi = core::f64::consts::TAU * k as f64 / n as f64;
        *p = Vector3::new(c.radius_m * libm::cos(phi), c.radius_m * libm::sin(phi), z);
    }
    Clearance { points_up, n, plane_m: cfg.up.position_bus_m.z + z - c.gap_m, stiffness: c.stiffness_n_m, damping: c.damping_n_s_m }
}
