//! Linear state-space models `(A, B, C, D)` of the plant about the reference pose, for
//! any failure set and either strut model, and their frequency responses.
//!
//! Everything comes from the nonlinear code by central differences
//! ([`vip_model::linearise`] for `M`, `C`, `K`; [`PlantModel::generalised_forces`] for the
//! input matrix; [`PlantModel::evaluate`] for the outputs), so the linear model is the
//! tangent of what the simulator integrates.
//!
//! **Coordinates.** `x = [dt; theta_p; dd; theta_q]` (12): centre-of-mass displacements
//! (m, inertial frame) and small body rotations (rad) of the up platform and the bus.
//! Linear constraints are eliminated with an orthonormal null-space basis `T`, `x = T y`:
//! - a stuck strut's `J_k x = 0` (its length frozen);
//! - optionally, the total linear momentum `P x = 0` (the system's centre of mass at
//!   rest: the attitude loop cannot and need not move it, and its three free
//!   translations would otherwise show as poles at zero);
//! - with the bus held fixed, `dd = theta_q = 0` (only the first six coordinates remain).
//!   The held bus is a bus 10^8 times heavier, so that a stuck strut's multiplier (which
//!   depends on the accelerations) is that of a held bus to 1e-8.
//!
//! With `M_r = T^T M T` (and likewise `C_r`, `K_r`) and `B_r = T^T dQ/dw`:
//!
//! ```text
//!   M_r y'' + C_r y' + K_r y = B_r w
//!   z = [y; y'],   z' = A z + B w,   A = [0 I; -M_r^-1 K_r  -M_r^-1 C_r],  B = [0; M_r^-1 B_r]
//!   out = C z + D w = C_pos y + C_vel y' + D w
//! ```
//!
//! **Inputs** `w` (up platform, at its centre of mass, up frame = bus frame at the
//! reference): `force-x|y|z` (N), `torque-x|y|z` (N m), `strut-N` (actuator force, N,
//! positive extends). **Outputs**: `bus-force-x|y|z` (N) and `bus-torque-x|y|z` (N m), the
//! wrench the struts apply to the bus about its centre of mass, bus frame;
//! `bus-attitude-x|y|z` (rad, small rotation of the bus) and `bus-rate-x|y|z` (rad/s,
//! bus frame); `strut-N-length` (m, change from the natural length) and `strut-N-force`
//! (N, tension positive; a stuck strut's is its constraint force).

use anyhow::Context;
use nalgebra::{Complex, DMatrix, DVector, SymmetricEigen};
use vip_model::VipConfig;
use vip_model::consts::NV;
use vip_model::dynamics::{Inputs, PlantModel};
use vip_model::failure::{FailureKind, StrutStatus};
use vip_model::linearise::{FD_STEP, displaced, linearise};
use vip_model::state::{GenVec, PlantState};

use crate::analysis::options::{BusMode, LinearOptions};
use crate::input::failures::FailureSpec;

/// How much heavier the held bus is than the real one.
const HELD_BUS_FACTOR: f64 = 1e8;

/// Finite-difference amplitude of the inputs (N, N m). The generalised forces are linear
/// in the inputs (below the actuator saturation), so any small amplitude is exact.
const INPUT_STEP: f64 = 1e-3;

/// An input channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// Force on the up platform along an axis (0, 1, 2), N.
    Force(usize),
    /// Torque on the up platform about an axis, N m.
    Torque(usize),
    /// Actuator force of the strut with this index (0-based), N.
    Strut(usize),
}

/// An output channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// Force of the struts on the bus, bus frame, N.
    BusForce(usize),
    /// Torque of the struts on the bus about its centre of mass, bus frame, N m.
    BusTorque(usize),
    /// Small rotation of the bus, rad.
    BusAttitude(usize),
    /// Angular rate of the bus, bus frame, rad/s.
    BusRate(usize),
    /// Length change of a strut (index), m.
    StrutLength(usize),
    /// Axial force of a strut (index), tension positive, N.
    StrutForce(usize),
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn parse_axis(s: &str) -> Option<usize> {
    AXES.iter().position(|a| *a == s)
}

/// Index of the strut with `id` in `cfg`.
fn strut_index(cfg: &VipConfig, id: &str) -> Option<usize> {
    let id: u8 = id.parse().ok()?;
    cfg.struts.iter().position(|s| s.id == id)
}

impl Input {
    /// Parses `force-x`, `torque-z`, `strut-3` against `cfg`'s struts.
    pub fn parse(s: &str, cfg: &VipConfig) -> Result<Self, String> {
        let bad = || format!("input `{s}`: expected force-x|y|z, torque-x|y|z or strut-N with N a strut id (1 to {})", cfg.n_struts());
        let (head, tail) = s.split_once('-').ok_or_else(bad)?;
        match head {
            "force" => parse_axis(tail).map(Input::Force).ok_or_else(bad),
            "torque" => parse_axis(tail).map(Input::Torque).ok_or_else(bad),
            "strut" => strut_index(cfg, tail).map(Input::Strut).ok_or_else(bad),
            _ => Err(bad()),
        }
    }

    /// Its name (as parsed).
    pub fn name(&self, cfg: &VipConfig) -> String {
        match *self {
            Input::Force(a) => format!("force-{}", AXES[a]),
            Input::Torque(a) => format!("torque-{}", AXES[a]),
            Input::Strut(i) => format!("strut-{}", cfg.struts[i].id),
        }
    }

    /// Its unit.
    pub fn unit(&self) -> &'static str {
        match self {
            Input::Force(_) | Input::Strut(_) => "N",
            Input::Torque(_) => "N m",
        }
    }
}

impl Output {
    /// Parses `bus-force-x`, `bus-torque-y`, `bus-attitude-z`, `bus-rate-x`,
    /// `strut-N-length`, `strut-N-force` against `cfg`'s struts.
    pub fn parse(s: &str, cfg: &VipConfig) -> Result<Self, String> {
        let bad = || {
            format!(
                "output `{s}`: expected bus-force-x|y|z, bus-torque-x|y|z, bus-attitude-x|y|z, bus-rate-x|y|z, strut-N-length or \
                 strut-N-force with N a strut id (1 to {})",
                cfg.n_struts()
            )
        };
        let parts: Vec<&str> = s.split('-').collect();
        match parts.as_slice() {
            ["bus", "force", a] => parse_axis(a).map(Output::BusForce).ok_or_else(bad),
            ["bus", "torque", a] => parse_axis(a).map(Output::BusTorque).ok_or_else(bad),
            ["bus", "attitude", a] => parse_axis(a).map(Output::BusAttitude).ok_or_else(bad),
            ["bus", "rate", a] => parse_axis(a).map(Output::BusRate).ok_or_else(bad),
            ["strut", id, "length"] => strut_index(cfg, id).map(Output::StrutLength).ok_or_else(bad),
            ["strut", id, "force"] => strut_index(cfg, id).map(Output::StrutForce).ok_or_else(bad),
            _ => Err(bad()),
        }
    }

    /// Its name (as parsed).
    pub fn name(&self, cfg: &VipConfig) -> String {
        match *self {
            Output::BusForce(a) => format!("bus-force-{}", AXES[a]),
            Output::BusTorque(a) => format!("bus-torque-{}", AXES[a]),
            Output::BusAttitude(a) => format!("bus-attitude-{}", AXES[a]),
            Output::BusRate(a) => format!("bus-rate-{}", AXES[a]),
            Output::StrutLength(i) => format!("strut-{}-length", cfg.struts[i].id),
            Output::StrutForce(i) => format!("strut-{}-force", cfg.struts[i].id),
        }
    }

    /// Its unit.
    pub fn unit(&self) -> &'static str {
        match self {
            Output::BusForce(_) | Output::StrutForce(_) => "N",
            Output::BusTorque(_) => "N m",
            Output::BusAttitude(_) => "rad",
            Output::BusRate(_) => "rad/s",
            Output::StrutLength(_) => "m",
        }
    }
}

/// The linear model of one configuration.
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// `A` (2n x 2n).
    pub a: DMatrix<f64>,
    /// `B` (2n x inputs).
    pub b: DMatrix<f64>,
    /// `C` (outputs x 2n).
    pub c: DMatrix<f64>,
    /// `D` (outputs x inputs).
    pub d: DMatrix<f64>,
    /// Second-order form: `M_r`, `C_r`, `K_r` (n x n) and `B_r` (n x inputs).
    pub mass: DMatrix<f64>,
    /// `C_r`.
    pub damping: DMatrix<f64>,
    /// `K_r`.
    pub stiffness: DMatrix<f64>,
    /// `B_r = T^T dQ/dw`.
    pub input_forces: DMatrix<f64>,
    /// `T` (12 x n): `x = T y`.
    pub basis: DMatrix<f64>,
    /// The input channels, in column order.
    pub inputs: Vec<Input>,
    /// The output channels, in row order.
    pub outputs: Vec<Output>,
}

/// All input channels of a platform of `n_struts`.
pub fn all_inputs(n_struts: usize) -> Vec<Input> {
    (0..3).map(Input::Force).chain((0..3).map(Input::Torque)).chain((0..n_struts).map(Input::Strut)).collect()
}

/// All output channels of a platform of `n_struts`.
pub fn all_outputs(n_struts: usize) -> Vec<Output> {
    (0..3)
        .map(Output::BusForce)
        .chain((0..3).map(Output::BusTorque))
        .chain((0..3).map(Output::BusAttitude))
        .chain((0..3).map(Output::BusRate))
        .chain((0..n_struts).map(Output::StrutLength))
        .chain((0..n_struts).map(Output::StrutForce))
        .collect()
}

/// The model, strut conditions and configuration a linearisation uses.
struct Setup {
    model: PlantModel,
    status: Vec<StrutStatus>,
    reference: PlantState,
}

fn setup(cfg: &VipConfig, failures: &[FailureSpec], opts: &LinearOptions) -> anyhow::Result<Setup> {
    let mut cfg = cfg.clone();
    if opts.bus == BusMode::Fixed {
        cfg.bus.mass_kg *= HELD_BUS_FACTOR;
        cfg.bus.inertia_kg_m2 *= HELD_BUS_FACTOR;
    }
    let mut status = reference_status(&cfg, failures);
    for id in &opts.stops_engaged {
        let i = cfg.struts.iter().position(|s| s.id == *id).ok_or_else(|| anyhow::anyhow!("strut {id} does not exist"))?;
        if status[i] != StrutStatus::FracturedCaptive {
            anyhow::bail!(
                "strut {id} is not fractured-captive: only a captive fractured strut's end stop can be taken as engaged (a fractured strut of eq. 2 has none)"
            );
        }
        let p = &mut cfg.struts[i].params;
        p.stiffness_n_m = p.end_stop_stiffness_n_m;
        p.damping_n_s_m = p.end_stop_damping_n_s_m;
        status[i] = StrutStatus::Healthy;
    }
    let model = PlantModel::new(&cfg, opts.strut_model, vip_model::constraint::Baumgarte::for_step(5e-4));
    let reference = model.reference_state();
    Ok(Setup { model, status, reference })
}

/// Strut conditions at the reference pose for a failure set. A degradation is taken at
/// the end of its ramp (`k` or `c` times `1 - fraction`); a lost actuator leaves the
/// strut's spring and damper, and its actuator channel (`strut-N`) moves nothing.
pub fn reference_status(cfg: &VipConfig, failures: &[FailureSpec]) -> Vec<StrutStatus> {
    cfg.struts
        .iter()
        .map(|s| {
            let Some(f) = failures.iter().find(|f| f.strut == s.id) else { return StrutStatus::Healthy };
            let remaining = 1.0 - f.fraction.unwrap_or(0.0);
            match f.kind {
                FailureKind::Fractured => StrutStatus::Fractured,
                FailureKind::FracturedCaptive => StrutStatus::FracturedCaptive,
                FailureKind::Stuck => StrutStatus::Stuck { length_m: cfg.natural_length_m(s) },
                FailureKind::ActuatorLost => StrutStatus::ActuatorLost,
                FailureKind::StiffnessLoss => StrutStatus::StiffnessLoss { remaining },
                FailureKind::DampingLoss => StrutStatus::DampingLoss { remaining },
            }
        })
        .collect()
}

/// Orthonormal basis of the null space of the rows (each of length n).
pub fn null_space(rows: &[DVector<f64>], n: usize) -> DMatrix<f64> {
    if rows.is_empty() {
        return DMatrix::identity(n, n);
    }
    let mut jtj = DMatrix::<f64>::zeros(n, n);
    for r in rows {
        jtj += r * r.transpose();
    }
    let eig = SymmetricEigen::new(jtj);
    let max = eig.eigenvalues.iter().cloned().fold(0.0, f64::max);
    let cols: Vec<DVector<f64>> = eig
        .eigenvalues
        .iter()
        .zip(eig.eigenvectors.column_iter())
        .filter(|(e, _)| **e < 1e-10 * max)
        .map(|(_, v)| v.into_owned())
        .collect();
    DMatrix::from_columns(&cols)
}

fn to_dmatrix(m: &vip_model::mass::MassMat) -> DMatrix<f64> {
    DMatrix::from_iterator(NV, NV, m.iter().cloned())
}

fn to_gen(v: &DVector<f64>) -> GenVec {
    GenVec::from_iterator(v.iter().cloned())
}

/// The second-order reduced model `(M_r, C_r, K_r)` and the basis `T`.
pub struct Reduced {
    /// `M_r`.
    pub mass: DMatrix<f64>,
    /// `C_r`.
    pub damping: DMatrix<f64>,
    /// `K_r`.
    pub stiffness: DMatrix<f64>,
    /// `T` (12 x n).
    pub basis: DMatrix<f64>,
}

fn reduce(s: &Setup, opts: &LinearOptions) -> anyhow::Result<Reduced> {
    let lin = linearise(&s.model, &s.status, &s.reference).context("linearisation failed")?;
    let n_keep = match opts.bus {
        BusMode::Free => NV,
        BusMode::Fixed => 6,
    };
    let mut rows: Vec<DVector<f64>> =
        lin.constraints.iter().map(|r| DVector::from_iterator(n_keep, r.iter().take(n_keep).cloned())).collect();
    let n_stuck = rows.len();
    if opts.fix_centre_of_mass && opts.bus == BusMode::Free {
        // Rows of the total linear momentum, P v (at the reference x' = v, so P x is the
        // centre of mass's displacement times the total mass).
        let mut p = DMatrix::<f64>::zeros(3, NV);
        for j in 0..NV {
            let mut st = s.reference;
            let mut v = GenVec::zeros();
            v[j] = 1.0;
            st.set_velocity(&v);
            let (lin_m, _) = s.model.momentum(&st, &s.status);
            p.set_column(j, &lin_m);
        }
        for r in p.row_iter() {
            rows.push(r.transpose() / r.norm());
        }
    }
    let z = null_space(&rows, n_keep);
    if z.ncols() + rows.len() != n_keep {
        anyhow::bail!("the {n_stuck} stuck struts over-constrain the up platform: their constraints are dependent");
    }
    let t = DMatrix::<f64>::identity(NV, n_keep) * &z;
    let red = |m: &vip_model::mass::MassMat| t.transpose() * to_dmatrix(m) * &t;
    Ok(Reduced { mass: red(&lin.mass), damping: red(&lin.damping), stiffness: red(&lin.stiffness), basis: t })
}

/// The reduced second-order model of `cfg` for a failure set.
pub fn reduced(cfg: &VipConfig, failures: &[FailureSpec], opts: &LinearOptions) -> anyhow::Result<Reduced> {
    reduce(&setup(cfg, failures, opts)?, opts)
}

fn inputs_for(channel: Input, amount: f64) -> Inputs {
    let mut w = Inputs::default();
    match channel {
        Input::Force(a) => w.force_up_n[a] = amount,
        Input::Torque(a) => w.torque_up_nm[a] = amount,
        Input::Strut(i) => w.strut_actuator_n[i] = amount,
    }
    w
}

/// The output values of a state under inputs.
fn outputs_at(s: &Setup, state: &PlantState, w: &Inputs, outputs: &[Output]) -> anyhow::Result<DVector<f64>> {
    let e = s.model.evaluate(state, &s.status, w).context("evaluation failed")?;
    let bus_rot = (s.reference.bus.unit_attitude().inverse() * state.bus.unit_attitude()).scaled_axis();
    Ok(DVector::from_iterator(
        outputs.len(),
        outputs.iter().map(|o| match *o {
            Output::BusForce(a) => e.bus_force_n[a],
            Output::BusTorque(a) => e.bus_torque_nm[a],
            Output::BusAttitude(a) => bus_rot[a],
            Output::BusRate(a) => state.bus.omega_rad_s[a],
            Output::StrutLength(i) => e.struts[i].length_m - s.model.struts[i].natural_length_m,
            Output::StrutForce(i) => e.struts[i].force_n,
        }),
    ))
}

/// The linear model of `cfg` with a failure set (present from the start).
pub fn state_space(cfg: &VipConfig, failures: &[FailureSpec], opts: &LinearOptions) -> anyhow::Result<StateSpace> {
    let s = setup(cfg, failures, opts)?;
    let r = reduce(&s, opts)?;
    let n = r.basis.ncols();
    let inputs = all_inputs(cfg.n_struts());
    let outputs = all_outputs(cfg.n_struts());
    let (m_in, p_out) = (inputs.len(), outputs.len());
    let zero = Inputs::default();

    let mut bq = DMatrix::<f64>::zeros(NV, m_in);
    let mut d = DMatrix::<f64>::zeros(p_out, m_in);
    for (j, ch) in inputs.iter().enumerate() {
        let (wp, wm) = (inputs_for(*ch, INPUT_STEP), inputs_for(*ch, -INPUT_STEP));
        let q = |w: &Inputs| -> anyhow::Result<GenVec> { Ok(s.model.generalised_forces(&s.reference, &s.status, w)?) };
        bq.set_column(j, &((q(&wp)? - q(&wm)?) / (2.0 * INPUT_STEP)));
        let y = (outputs_at(&s, &s.reference, &wp, &outputs)? - outputs_at(&s, &s.reference, &wm, &outputs)?) / (2.0 * INPUT_STEP);
        d.set_column(j, &y);
    }
    let input_forces = r.basis.transpose() * DMatrix::from_iterator(NV, m_in, bq.iter().cloned());

    let mut c_pos = DMatrix::<f64>::zeros(p_out, n);
    let mut c_vel = DMatrix::<f64>::zeros(p_out, n);
    for i in 0..n {
        let dx = to_gen(&(r.basis.column(i) * FD_STEP));
        let yp = outputs_at(&s, &displaced(&s.reference, &dx), &zero, &outputs)?;
        let ym = outputs_at(&s, &displaced(&s.reference, &(-dx)), &zero, &outputs)?;
        c_pos.set_column(i, &((yp - ym) / (2.0 * FD_STEP)));
        let moving = |v: GenVec| {
            let mut st = s.reference;
            st.set_velocity(&v);
            st
        };
        let yp = outputs_at(&s, &moving(dx), &zero, &outputs)?;
        let ym = outputs_at(&s, &moving(-dx), &zero, &outputs)?;
        c_vel.set_column(i, &((yp - ym) / (2.0 * FD_STEP)));
    }

    let m_inv = r.mass.clone().try_inverse().ok_or_else(|| anyhow::anyhow!("the reduced mass matrix is singular"))?;
    let mut a = DMatrix::<f64>::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).copy_from(&DMatrix::identity(n, n));
    a.view_mut((n, 0), (n, n)).copy_from(&(-&m_inv * &r.stiffness));
    a.view_mut((n, n), (n, n)).copy_from(&(-&m_inv * &r.damping));
    let mut b = DMatrix::<f64>::zeros(2 * n, m_in);
    b.view_mut((n, 0), (n, m_in)).copy_from(&(&m_inv * &input_forces));
    let mut c = DMatrix::<f64>::zeros(p_out, 2 * n);
    c.view_mut((0, 0), (p_out, n)).copy_from(&c_pos);
    c.view_mut((0, n), (p_out, n)).copy_from(&c_vel);
    Ok(StateSpace { a, b, c, d, mass: r.mass, damping: r.damping, stiffness: r.stiffness, input_forces, basis: r.basis, inputs, outputs })
}

impl StateSpace {
    /// Number of second-order coordinates `n` (the state has `2 n`).
    pub fn n(&self) -> usize {
        self.mass.nrows()
    }

    /// Column of an input channel.
    pub fn input_index(&self, input: Input) -> Option<usize> {
        self.inputs.iter().position(|i| *i == input)
    }

    /// Row of an output channel.
    pub fn output_index(&self, output: Output) -> Option<usize> {
        self.outputs.iter().position(|o| *o == output)
    }

    /// The frequency response at `f_hz` from the input columns `cols` to the output rows
    /// `rows` (a `rows x cols` complex matrix), solved in second-order form:
    /// `(K_r - w^2 M_r + j w C_r) Y = B_r`, `H = (C_pos + j w C_vel) Y + D`.
    pub fn response(&self, f_hz: f64, rows: &[usize], cols: &[usize]) -> anyhow::Result<DMatrix<Complex<f64>>> {
        let n = self.n();
        let w = 2.0 * std::f64::consts::PI * f_hz;
        let cx = |m: &DMatrix<f64>| m.map(|x| Complex::new(x, 0.0));
        let dyn_stiffness = cx(&self.stiffness) - cx(&self.mass) * Complex::new(w * w, 0.0) + cx(&self.damping) * Complex::new(0.0, w);
        let rhs = DMatrix::from_fn(n, cols.len(), |i, j| Complex::new(self.input_forces[(i, cols[j])], 0.0));
        let y = dyn_stiffness
            .lu()
            .solve(&rhs)
            .ok_or_else(|| anyhow::anyhow!("the dynamic stiffness is singular at {f_hz} Hz (a mode without damping there)"))?;
        Ok(DMatrix::from_fn(rows.len(), cols.len(), |i, j| {
            let r = rows[i];
            let mut h = Complex::new(self.d[(r, cols[j])], 0.0);
            for k in 0..n {
                h += Complex::new(self.c[(r, k)], w * self.c[(r, n + k)]) * y[(k, j)];
            }
            h
        }))
    }
}

/// A rigid rotation of the whole satellite by the small rotation vector `theta` (rad)
/// about the system's centre of mass at the reference pose, in the 12 coordinates.
pub fn rigid_rotation(cfg: &VipConfig, theta: &nalgebra::Vector3<f64>) -> DVector<f64> {
    let (mb, mu) = (cfg.bus.mass_kg, cfg.up.body.mass_kg);
    let com = cfg.up.position_bus_m * (mu / (mb + mu));
    let up = theta.cross(&(cfg.up.position_bus_m - com));
    let bus = theta.cross(&(-com));
    DVector::from_iterator(NV, up.iter().chain(theta.iter()).chain(bus.iter()).chain(theta.iter()).cloned())
}

/// Log-spaced frequencies from `from` to `to` (both included), Hz.
pub fn log_space(from: f64, to: f64, points: usize) -> Vec<f64> {
    if points < 2 {
        return vec![from];
    }
    let (a, b) = (from.log10(), to.log10());
    (0..points).map(|i| 10f64.powf(a + (b - a) * i as f64 / (points - 1) as f64)).collect()
}

/// One point of a Bode diagram.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BodePoint {
    /// Hz.
    pub frequency_hz: f64,
    /// `20 log10 |H|`, dB.
    pub magnitude_db: f64,
    /// Phase, deg, unwrapped along the frequencies (the first in (-180, 180]).
    pub phase_deg: f64,
}

/// Unwraps a phase sequence (rad) so that neighbours differ by less than pi.
pub fn unwrap(phases: &mut [f64]) {
    for i in 1..phases.len() {
        let d = phases[i] - phases[i - 1];
        phases[i] -= (d / (2.0 * std::f64::consts::PI)).round() * 2.0 * std::f64::consts::PI;
    }
}

/// Finest log step between the frequencies the phase is unwrapped on, decades. The
/// sharpest phase swing is a lightly damped mode's: 180 deg over about `2 zeta` of its
/// frequency (0.025 decade at the reference's 2.9 %), so 1/200 decade moves it by well
/// under 180 deg per step.
pub const UNWRAP_STEP_DECADES: f64 = 1.0 / 200.0;

/// The Bode diagram of one channel pair. The phase is unwrapped on a grid at least
/// [`UNWRAP_STEP_DECADES`] fine between the requested frequencies (ascending), so it is
/// continuous however few points are asked for.
pub fn bode(ss: &StateSpace, input: Input, output: Output, freqs: &[f64]) -> anyhow::Result<Vec<BodePoint>> {
    let col = ss.input_index(input).ok_or_else(|| anyhow::anyhow!("no such input"))?;
    let row = ss.output_index(output).ok_or_else(|| anyhow::anyhow!("no such output"))?;
    bode_of(freqs, |f| Ok(ss.response(f, &[row], &[col])?[(0, 0)]))
}

/// The Bode points of any frequency response `h_at` at `freqs` (ascending), the phase
/// unwrapped as [`bode`] does.
pub fn bode_of(freqs: &[f64], mut h_at: impl FnMut(f64) -> anyhow::Result<Complex<f64>>) -> anyhow::Result<Vec<BodePoint>> {
    let mut points = Vec::with_capacity(freqs.len());
    let mut prev: Option<(f64, f64)> = None; // (frequency, unwrapped phase)
    for &f in freqs {
        let h = h_at(f)?;
        let phase = match prev {
            None => h.arg(),
            Some((f0, p0)) => {
                let sub = ((f / f0).log10().abs() / UNWRAP_STEP_DECADES).ceil().max(1.0) as usize;
                let mut p = p0;
                for k in 1..=sub {
                    let fk = f0 * (f / f0).powf(k as f64 / sub as f64);
                    let a = if k == sub { h.arg() } else { h_at(fk)?.arg() };
                    p += wrap_pi(a - p);
                }
                p
            }
        };
        prev = Some((f, phase));
        points.push(BodePoint { frequency_hz: f, magnitude_db: 20.0 * h.norm().log10(), phase_deg: phase.to_degrees() });
    }
    Ok(points)
}

/// `x` wrapped into [-pi, pi).
fn wrap_pi(x: f64) -> f64 {
    (x + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
}
