//! Newton-Euler dynamics of the two bodies joined by the struts (the paper's eq. 1).
//!
//! In generalised velocities `v = [t'; omega_p; d'; omega_q]` (velocities in e, rates
//! in each body's frame) the equations are `M v' + J^T lambda = Q` with
//!
//! ```text
//! Q_t  = A_eu F_ext + sum F_b,i
//! Q_wp = T_ext - omega_p x I_p omega_p + A_ue sum (A_eu p_i x F_b,i + tau_p,i)
//! Q_d  = A_ed F_bus + sum F_a,i
//! Q_wq = T_bus - omega_q x I_q omega_q + A_de sum (A_ed q_i x F_a,i + tau_q,i)
//! ```
//! where `F_b,i`, `F_a,i` are the forces strut `i` applies to the up platform at `b_i`
//! and to the bus at `a_i` (e), and `tau_*` its joint torques (e): see [`crate::strut`].
//! Fractured struts drop out of every sum; stuck struts contribute joint friction and,
//! in the two-piece model, inertia, while their axial force is the multiplier of
//! [`crate::constraint`].

use core::fmt;

use nalgebra::{Matrix3, SMatrix, Vector3};

use crate::config::VipConfig;
use crate::constraint::{self, Baumgarte, ConstraintError, ConstraintRow, Rows};
use crate::consts::MAX_STRUTS;
use crate::failure::StrutStatus;
use crate::kinematics::{BodyFrame, StrutKinematics, row_along, skew, strut_kinematics};
use crate::mass::{MassMat, MassMatrix, NotPositiveDefinite};
use crate::state::{BodyRate, GenVec, PlantRate, PlantState, quaternion_rate};
use crate::strut::{self, Strut, StrutModel};

/// External loads over one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Inputs {
    /// Force on the up platform at its centre of mass, up frame, N.
    pub force_up_n: Vector3<f64>,
    /// Torque on the up platform, up frame, N m.
    pub torque_up_nm: Vector3<f64>,
    /// Force on the bus at its centre of mass, bus frame, N.
    pub force_bus_n: Vector3<f64>,
    /// Torque on the bus, bus frame, N m.
    pub torque_bus_nm: Vector3<f64>,
    /// Actuator force of each strut (by index), N, positive extends; saturated at
    /// each strut's `actuator_force_limit`.
    pub strut_actuator_n: [f64; MAX_STRUTS],
}

/// What the dynamics reports of one strut.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StrutOutput {
    /// Length, m (a fractured strut: the distance between its joints).
    pub length_m: f64,
    /// Length rate, m/s.
    pub length_rate_m_s: f64,
    /// Axial force, tension positive, N (fractured: 0; stuck: the constraint force).
    pub force_n: f64,
    /// Part of `force_n` from the end stops, N.
    pub end_stop_force_n: f64,
    /// Condition.
    pub status: StrutStatus,
}

/// The outcome of one evaluation of the dynamics.
#[derive(Debug, Clone, Copy)]
pub struct Evaluation {
    /// Time derivative of the state.
    pub rate: PlantRate,
    /// Generalised acceleration `v'`.
    pub accel: GenVec,
    /// Each strut (by index; the first `n_struts` are meaningful).
    pub struts: [StrutOutput; MAX_STRUTS],
    /// Number of struts.
    pub n_struts: usize,
    /// Force the struts apply to the bus at its centre of mass, bus frame, N.
    pub bus_force_n: Vector3<f64>,
    /// Torque the struts apply to the bus about its centre of mass, bus frame, N m.
    pub bus_torque_nm: Vector3<f64>,
}

/// Why the dynamics could not be evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DynamicsError {
    /// The stuck-strut constraints are dependent.
    Constraint(ConstraintError),
    /// The assembled mass matrix is not positive definite.
    MassMatrix,
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DynamicsError::Constraint(e) => write!(f, "{e}"),
            DynamicsError::MassMatrix => write!(f, "the mass matrix is not positive definite (non-physical strut geometry in this state)"),
        }
    }
}

impl core::error::Error for DynamicsError {}

impl From<ConstraintError> for DynamicsError {
    fn from(e: ConstraintError) -> Self {
        DynamicsError::Constraint(e)
    }
}

impl From<NotPositiveDefinite> for DynamicsError {
    fn from(_: NotPositiveDefinite) -> Self {
        DynamicsError::MassMatrix
    }
}

/// The model: bodies, struts, fidelity and stabilisation gains. Immutable during a run.
#[derive(Debug, Clone)]
pub struct PlantModel {
    /// Struts, by index (id - 1).
    pub struts: heapless::Vec<Strut, MAX_STRUTS>,
    /// Up platform system mass, kg.
    pub mass_up_kg: f64,
    /// Its inertia, up frame, kg m^2.
    pub inertia_up: Matrix3<f64>,
    /// Bus mass, kg.
    pub mass_bus_kg: f64,
    /// Bus inertia, bus frame, kg m^2.
    pub inertia_bus: Matrix3<f64>,
    /// Up platform centre of mass in the bus frame at the reference pose, m.
    pub up_position_bus_m: Vector3<f64>,
    /// Strut fidelity.
    pub strut_model: StrutModel,
    /// Stuck-strut stabilisation.
    pub baumgarte: Baumgarte,
    inv_inertia_up: Matrix3<f64>,
    inv_inertia_bus: Matrix3<f64>,
}

/// Loads and kinematics of every strut at one state, before the solve.
struct Assembly {
    bus: BodyFrame,
    q: GenVec,
    mass: MassMatrix,
    rows: Rows,
    struts: [StrutOutput; MAX_STRUTS],
}

/// Adds `x` to rows `at..at+3`.
fn add3(v: &mut GenVec, at: usize, x: &Vector3<f64>) {
    let mut r = v.fixed_rows_mut::<3>(at);
    r += x;
}

impl PlantModel {
    /// Builds the model from a validated configuration.
    pub fn new(cfg: &VipConfig, strut_model: StrutModel, baumgarte: Baumgarte) -> Self {
        let mut struts = heapless::Vec::new();
        for s in &cfg.struts {
            let strut = Strut { id: s.id, q_bus_m: s.q_bus_m, p_up_m: s.p_up_m, natural_length_m: cfg.natural_length_m(s), params: s.params };
            // Same capacity as the configuration's strut list: cannot overflow.
            let _ = struts.push(strut);
        }
        let inv = |m: &Matrix3<f64>| m.try_inverse().unwrap_or_else(Matrix3::zeros);
        Self {
            struts,
            mass_up_kg: cfg.up.body.mass_kg,
            inertia_up: cfg.up.body.inertia_kg_m2,
            mass_bus_kg: cfg.bus.mass_kg,
            inertia_bus: cfg.bus.inertia_kg_m2,
            up_position_bus_m: cfg.up.position_bus_m,
            strut_model,
            baumgarte,
            inv_inertia_up: inv(&cfg.up.body.inertia_kg_m2),
            inv_inertia_bus: inv(&cfg.bus.inertia_kg_m2),
        }
    }

    /// Number of struts.
    pub fn n_struts(&self) -> usize {
        self.struts.len()
    }

    /// The reference state (both bodies at rest at the reference pose).
    pub fn reference_state(&self) -> PlantState {
        PlantState::reference(self.up_position_bus_m)
    }

    /// Kinematics of strut `i` in `state`.
    pub fn strut_kinematics(&self, state: &PlantState, i: usize) -> Option<StrutKinematics> {
        let s = self.struts.get(i)?;
        Some(strut_kinematics(&BodyFrame::new(&state.up), &BodyFrame::new(&state.bus), &s.q_bus_m, &s.p_up_m))
    }

    fn body_mass(&self) -> MassMatrix {
        MassMatrix::Bodies { inv_m_up: 1.0 / self.mass_up_kg, inv_i_up: self.inv_inertia_up, inv_m_bus: 1.0 / self.mass_bus_kg, inv_i_bus: self.inv_inertia_bus }
    }

    /// The dense generalised mass matrix in `state` (bodies plus, for two-piece
    /// struts, the parts of every strut that is not fractured).
    pub fn mass_matrix(&self, state: &PlantState, status: &[StrutStatus]) -> MassMat {
        let up = BodyFrame::new(&state.up);
        let bus = BodyFrame::new(&state.bus);
        let mut m = self.mass_matrix_bodies();
        if self.strut_model == StrutModel::TwoPiece {
            for (i, s) in self.struts.iter().enumerate() {
                if matches!(status.get(i), Some(StrutStatus::Fractured)) {
                    continue;
                }
                let k = strut_kinematics(&up, &bus, &s.q_bus_m, &s.p_up_m);
                let ti = strut::two_piece_inertia(&s.params, &k, &Vector3::zeros(), &Vector3::zeros());
                add_strut_mass(&mut m, &ti, &k, &up, &bus);
            }
        }
        m
    }

    fn assemble(&self, state: &PlantState, status: &[StrutStatus], inputs: &Inputs) -> Result<Assembly, DynamicsError> {
        let up = BodyFrame::new(&state.up);
        let bus = BodyFrame::new(&state.bus);
        let two_piece = self.strut_model == StrutModel::TwoPiece;
        let mut q = GenVec::zeros();
        // Sums in e: forces and moments about each body's centre of mass.
        let (mut f_up, mut m_up, mut f_bus, mut m_bus) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        let mut dense = if two_piece { Some(self.mass_matrix_bodies()) } else { None };
        let mut rows = Rows::new();
        let mut outs = [StrutOutput::default(); MAX_STRUTS];
        for (i, (s, out)) in self.struts.iter().zip(outs.iter_mut()).enumerate() {
            let st = status.get(i).copied().unwrap_or_default();
            let k = strut_kinematics(&up, &bus, &s.q_bus_m, &s.p_up_m);
            *out = StrutOutput { length_m: k.length_m, length_rate_m_s: k.length_rate_m_s, force_n: 0.0, end_stop_force_n: 0.0, status: st };
            if st == StrutStatus::Fractured {
                continue;
            }
            let mut force_b = Vector3::zeros();
            match st {
                StrutStatus::Healthy => {
                    let actuator = inputs.strut_actuator_n.get(i).copied().unwrap_or(0.0);
                    let (f, stop) = strut::axial_force(s, &k, actuator);
                    out.force_n = f;
                    out.end_stop_force_n = stop;
                    force_b -= k.dir * f;
                }
                StrutStatus::Stuck { length_m } => {
                    let a_bias = strut::joint_bias_accel(&bus, &k.arm_q);
                    let b_bias = strut::joint_bias_accel(&up, &k.arm_p);
                    let row = ConstraintRow {
                        strut_index: i,
                        jacobian: row_along(&up, &bus, &k.l_vec, &s.q_bus_m, &s.p_up_m),
                        phi: 0.5 * (k.l_vec.norm_squared() - length_m * length_m),
                        gamma: -(k.l_vec_rate.norm_squared() + k.l_vec.dot(&(b_bias - a_bias))),
                        length_m: k.length_m,
                    };
                    // One row per strut, capacity MAX_STRUTS: cannot overflow.
                    let _ = rows.push(row);
                }
                StrutStatus::Fractured => {}
            }
            let fr = strut::joint_friction(&s.params, &k, &up, &bus);
            force_b += fr.force_up;
            let mut force_a = -force_b;
            let (mut tau_up, tau_bus) = (fr.torque_up, fr.torque_bus);
            if let Some(m) = dense.as_mut() {
                let a_bias = strut::joint_bias_accel(&bus, &k.arm_q);
                let b_bias = strut::joint_bias_accel(&up, &k.arm_p);
                let ti = strut::two_piece_inertia(&s.params, &k, &a_bias, &b_bias);
                add_strut_mass(m, &ti, &k, &up, &bus);
                force_a += ti.bias_a;
                force_b += ti.bias_b;
            }
            f_up += force_b;
            tau_up += k.arm_p.cross(&force_b);
            m_up += tau_up;
            f_bus += force_a;
            m_bus += tau_bus + k.arm_q.cross(&force_a);
        }
        let gyro_up = up.omega_body.cross(&(self.inertia_up * up.omega_body));
        let gyro_bus = bus.omega_body.cross(&(self.inertia_bus * bus.omega_body));
        add3(&mut q, 0, &(f_up + up.rotation * inputs.force_up_n));
        add3(&mut q, 3, &(inputs.torque_up_nm - gyro_up + up.rotation.transpose() * m_up));
        add3(&mut q, 6, &(f_bus + bus.rotation * inputs.force_bus_n));
        add3(&mut q, 9, &(inputs.torque_bus_nm - gyro_bus + bus.rotation.transpose() * m_bus));
        let mass = match dense {
            Some(m) => MassMatrix::full(m)?,
            None => self.body_mass(),
        };
        Ok(Assembly { bus, q, mass, rows, struts: outs })
    }

    fn mass_matrix_bodies(&self) -> MassMat {
        let mut m = MassMat::zeros();
        for k in 0..3 {
            m[(k, k)] = self.mass_up_kg;
            m[(6 + k, 6 + k)] = self.mass_bus_kg;
        }
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.inertia_up);
        m.fixed_view_mut::<3, 3>(9, 9).copy_from(&self.inertia_bus);
        m
    }

    /// The generalised forces `Q` (without constraint forces) in `state`: used by the
    /// linearisation.
    pub fn generalised_forces(&self, state: &PlantState, status: &[StrutStatus], inputs: &Inputs) -> Result<GenVec, DynamicsError> {
        Ok(self.assemble(state, status, inputs)?.q)
    }

    /// The stuck-strut constraint rows in `state`.
    pub fn constraint_rows(&self, state: &PlantState, status: &[StrutStatus]) -> Result<Rows, DynamicsError> {
        Ok(self.assemble(state, status, &Inputs::default())?.rows)
    }

    /// Evaluates the dynamics: the state derivative and what the struts do.
    pub fn evaluate(&self, state: &PlantState, status: &[StrutStatus], inputs: &Inputs) -> Result<Evaluation, DynamicsError> {
        let asm = self.assemble(state, status, inputs)?;
        let v = state.velocity();
        let a0 = asm.mass.solve(&asm.q);
        let (accel, lambda) = constraint::constrained_acceleration(&asm.mass, &asm.rows, &a0, &v, &self.baumgarte)?;
        let mut struts = asm.struts;
        for (r, lk) in asm.rows.iter().zip(lambda.iter()) {
            if let Some(o) = struts.get_mut(r.strut_index) {
                o.force_n = lk * r.length_m;
            }
        }
        let part = |i: usize| Vector3::new(accel[i], accel[i + 1], accel[i + 2]);
        let (acc_up, alpha_up, acc_bus, alpha_bus) = (part(0), part(3), part(6), part(9));
        let rate = PlantRate {
            up: BodyRate {
                velocity_m_s: state.up.velocity_m_s,
                acceleration_m_s2: acc_up,
                attitude_rate: quaternion_rate(&state.up.attitude, &state.up.omega_rad_s),
                angular_acceleration_rad_s2: alpha_up,
            },
            bus: BodyRate {
                velocity_m_s: state.bus.velocity_m_s,
                acceleration_m_s2: acc_bus,
                attitude_rate: quaternion_rate(&state.bus.attitude, &state.bus.omega_rad_s),
                angular_acceleration_rad_s2: alpha_bus,
            },
        };
        // The struts' wrench on the bus follows from the bus's own equations, so it
        // includes constraint forces and the two-piece parts' inertia exactly.
        let w = asm.bus.omega_body;
        let bus_torque_nm = self.inertia_bus * alpha_bus + w.cross(&(self.inertia_bus * w)) - inputs.torque_bus_nm;
        let bus_force_n = asm.bus.rotation.transpose() * (acc_bus * self.mass_bus_kg) - inputs.force_bus_n;
        Ok(Evaluation { rate, accel, struts, n_struts: self.struts.len(), bus_force_n, bus_torque_nm })
    }

    /// The plastic-impact velocity projection for the stuck struts of `status`.
    pub fn project_velocity(&self, state: &PlantState, status: &[StrutStatus]) -> Result<GenVec, DynamicsError> {
        let asm = self.assemble(state, status, &Inputs::default())?;
        Ok(constraint::project_velocity(&asm.mass, &asm.rows, &state.velocity())?)
    }

    /// Total linear and angular momentum (about the inertial origin), e:
    /// the bodies plus, for two-piece struts, the parts of the struts not fractured.
    pub fn momentum(&self, state: &PlantState, status: &[StrutStatus]) -> (Vector3<f64>, Vector3<f64>) {
        let up = BodyFrame::new(&state.up);
        let bus = BodyFrame::new(&state.bus);
        let p_up = up.velocity_m_s * self.mass_up_kg;
        let p_bus = bus.velocity_m_s * self.mass_bus_kg;
        let mut lin = p_up + p_bus;
        let mut ang = up.position_m.cross(&p_up) + up.rotation * (self.inertia_up * up.omega_body) + bus.position_m.cross(&p_bus) + bus.rotation * (self.inertia_bus * bus.omega_body);
        if self.strut_model == StrutModel::TwoPiece {
            self.for_each_part(&up, &bus, status, |m, c, c_rate| {
                lin += c_rate * m;
                ang += c.cross(&(c_rate * m));
            });
        }
        (lin, ang)
    }

    /// Total mechanical energy: kinetic energy of bodies and strut parts, strain
    /// energy of the healthy struts and of their end stops, J.
    pub fn energy(&self, state: &PlantState, status: &[StrutStatus]) -> f64 {
        let up = BodyFrame::new(&state.up);
        let bus = BodyFrame::new(&state.bus);
        let mut e = 0.5 * self.mass_up_kg * up.velocity_m_s.norm_squared()
            + 0.5 * up.omega_body.dot(&(self.inertia_up * up.omega_body))
            + 0.5 * self.mass_bus_kg * bus.velocity_m_s.norm_squared()
            + 0.5 * bus.omega_body.dot(&(self.inertia_bus * bus.omega_body));
        for (i, s) in self.struts.iter().enumerate() {
            if status.get(i).copied().unwrap_or_default() == StrutStatus::Healthy {
                let k = strut_kinematics(&up, &bus, &s.q_bus_m, &s.p_up_m);
                let x = k.length_m - s.natural_length_m;
                e += 0.5 * s.params.stiffness_n_m * x * x + strut::end_stop_energy(&s.params, x);
            }
        }
        if self.strut_model == StrutModel::TwoPiece {
            self.for_each_part(&up, &bus, status, |m, _, c_rate| e += 0.5 * m * c_rate.norm_squared());
        }
        e
    }

    fn for_each_part(&self, up: &BodyFrame, bus: &BodyFrame, status: &[StrutStatus], mut f: impl FnMut(f64, &Vector3<f64>, &Vector3<f64>)) {
        for (i, s) in self.struts.iter().enumerate() {
            if matches!(status.get(i), Some(StrutStatus::Fractured)) {
                continue;
            }
            let k = strut_kinematics(up, bus, &s.q_bus_m, &s.p_up_m);
            let (_, b_rate, _) = up.point(&s.p_up_m);
            let (_, a_rate, _) = bus.point(&s.q_bus_m);
            let (c1, c1r, c2, c2r) = strut::part_motion(&s.params, &k, &a_rate, &b_rate);
            f(s.params.lower_mass_kg, &c1, &c1r);
            f(s.params.upper_mass_kg, &c2, &c2r);
        }
    }
}

/// Adds a two-piece strut's endpoint mass to the generalised mass matrix through
/// `a' = E_a [d'; omega_q]`, `b' = E_b [t'; omega_p]`, `E = [I, -A [r x]]`.
fn add_strut_mass(m: &mut MassMat, ti: &strut::TwoPieceInertia, k: &StrutKinematics, up: &BodyFrame, bus: &BodyFrame) {
    let s = &k.dir;
    let bb = -(up.rotation * skew_of_body(up, &k.arm_p));
    let ba = -(bus.rotation * skew_of_body(bus, &k.arm_q));
    let n_aa = ti.m_aa.matrix(s);
    let n_ab = ti.m_ab.matrix(s);
    let n_bb = ti.m_bb.matrix(s);
    let block = |e1: &Matrix3<f64>, n: &Matrix3<f64>, e2: &Matrix3<f64>| -> SMatrix<f64, 6, 6> {
        let mut out = SMatrix::<f64, 6, 6>::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(n);
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(n * e2));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&(e1.transpose() * n));
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&(e1.transpose() * n * e2));
        out
    };
    let uu = block(&bb, &n_bb, &bb);
    let dd = block(&ba, &n_aa, &ba);
    let ud = block(&bb, &n_ab, &ba);
    let mut v = m.fixed_view_mut::<6, 6>(0, 0);
    v += uu;
    let mut v = m.fixed_view_mut::<6, 6>(6, 6);
    v += dd;
    let mut v = m.fixed_view_mut::<6, 6>(0, 6);
    v += ud;
    let mut v = m.fixed_view_mut::<6, 6>(6, 0);
    v += ud.transpose();
}

/// `[r_body x]` from a lever arm given in e.
fn skew_of_body(frame: &BodyFrame, arm_e: &Vector3<f64>) -> Matrix3<f64> {
    skew(&(frame.rotation.transpose() * arm_e))
}
