//! All struts at once: the per-strut work of an evaluation (kinematics, axial force,
//! joint friction, two-piece inertia, the loads on the bodies), lane by lane.
//!
//! Each lane does exactly the operations, in the same order, of the scalar functions
//! [`crate::kinematics::strut_kinematics`], [`crate::strut::axial_force`],
//! [`crate::strut::joint_friction`], [`crate::strut::joint_bias_accel`] and
//! [`crate::strut::two_piece_inertia`], so its results are the same to the bit. Written
//! on arrays of struts, each operation compiles to a few independent SIMD instructions
//! and the long dependency chain of one strut (square root, division, then the
//! force laws) overlaps with the others'. Lane counts: [`N_SMALL`] for platforms of up
//! to six struts, [`MAX_STRUTS`] otherwise; unused lanes repeat the last strut and are
//! masked out of every sum.
//!
//! The two-piece mass matrix terms ([`add_mass`]) are new sums (see [`crate::mass`]),
//! taken lane-parallel: equal to the direct products to rounding.

use core::ops::{Add, Mul, Neg, Sub};

use nalgebra::{Matrix3, Vector3};

use crate::consts::MAX_STRUTS;
use crate::kinematics::BodyFrame;
use crate::mass::StrutMassSums;
use crate::strut::{self, Strut};

/// Lanes for platforms of up to six struts.
pub(crate) const N_SMALL: usize = 6;

/// A number per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct X<const N: usize>(pub [f64; N]);

impl<const N: usize> Default for X<N> {
    #[inline]
    fn default() -> Self {
        Self([0.0; N])
    }
}

impl<const N: usize> X<N> {
    #[inline]
    pub(crate) fn splat(x: f64) -> Self {
        Self([x; N])
    }

    #[inline]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self(self.0.map(f))
    }

    #[inline]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = self;
        for (a, b) in out.0.iter_mut().zip(o.0.iter()) {
            *a = f(*a, *b);
        }
        out
    }

    /// Lane `l`.
    #[inline]
    pub(crate) fn lane(&self, l: usize) -> f64 {
        self.0.get(l).copied().unwrap_or(f64::NAN)
    }

    /// The first `N` entries of `v` (missing ones: the last given, or zero).
    fn gather(v: &[f64]) -> Self {
        let last = v.last().copied().unwrap_or(0.0);
        Self(core::array::from_fn(|i| v.get(i).copied().unwrap_or(last)))
    }
}

impl<const N: usize> Add for X<N> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        self.zip(o, |a, b| a + b)
    }
}

impl<const N: usize> Sub for X<N> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        self.zip(o, |a, b| a - b)
    }
}

impl<const N: usize> Mul for X<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        self.zip(o, |a, b| a * b)
    }
}

impl<const N: usize> Neg for X<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

/// A 3-vector per lane.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct V<const N: usize> {
    x: X<N>,
    y: X<N>,
    z: X<N>,
}

impl<const N: usize> V<N> {
    #[inline]
    fn splat(v: &Vector3<f64>) -> Self {
        Self { x: X::splat(v.x), y: X::splat(v.y), z: X::splat(v.z) }
    }

    /// `f(s)` of the first `N` struts (missing lanes repeat the last).
    fn gather(struts: &[Strut], f: impl Fn(&Strut) -> Vector3<f64>) -> Self {
        let mut xs = [0.0; MAX_STRUTS];
        let mut ys = [0.0; MAX_STRUTS];
        let mut zs = [0.0; MAX_STRUTS];
        for (i, s) in struts.iter().enumerate().take(MAX_STRUTS) {
            let v = f(s);
            (xs[i], ys[i], zs[i]) = (v.x, v.y, v.z);
        }
        let n = struts.len().min(MAX_STRUTS);
        Self { x: X::gather(&xs[..n]), y: X::gather(&ys[..n]), z: X::gather(&zs[..n]) }
    }

    /// Lane `l`.
    #[inline]
    pub(crate) fn lane(&self, l: usize) -> Vector3<f64> {
        Vector3::new(self.x.lane(l), self.y.lane(l), self.z.lane(l))
    }

    #[inline]
    fn scale(self, s: X<N>) -> Self {
        Self { x: self.x * s, y: self.y * s, z: self.z * s }
    }

    #[inline]
    fn dot(&self, o: &Self) -> X<N> {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    #[inline]
    fn norm_squared(&self) -> X<N> {
        self.x * self.x + self.y * self.y + self.z * self.z
    }

    #[inline]
    fn cross(&self, o: &Self) -> Self {
        Self { x: self.y * o.z - self.z * o.y, y: self.z * o.x - self.x * o.z, z: self.x * o.y - self.y * o.x }
    }
}

impl<const N: usize> Add for V<N> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}

impl<const N: usize> Sub for V<N> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}

impl<const N: usize> Neg for V<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self { x: -self.x, y: -self.y, z: -self.z }
    }
}

/// `m v` for each lane's `v` ([`crate::kinematics::mul3`]).
// Always inlined: called with the same rotation for every lane group.
#[inline(always)]
fn mul3<const N: usize>(m: &Matrix3<f64>, v: &V<N>) -> V<N> {
    let e = |i: usize, j: usize| X::splat(m[(i, j)]);
    V {
        x: e(0, 0) * v.x + e(0, 1) * v.y + e(0, 2) * v.z,
        y: e(1, 0) * v.x + e(1, 1) * v.y + e(1, 2) * v.z,
        z: e(2, 0) * v.x + e(2, 1) * v.y + e(2, 2) * v.z,
    }
}

/// `m^T v` for each lane's `v` ([`crate::kinematics::tr_mul3`]).
// Always inlined: called with the same rotation for every lane group.
#[inline(always)]
fn tr_mul3<const N: usize>(m: &Matrix3<f64>, v: &V<N>) -> V<N> {
    let e = |i: usize, j: usize| X::splat(m[(i, j)]);
    V {
        x: e(0, 0) * v.x + e(1, 0) * v.y + e(2, 0) * v.z,
        y: e(0, 1) * v.x + e(1, 1) * v.y + e(2, 1) * v.z,
        z: e(0, 2) * v.x + e(1, 2) * v.y + e(2, 2) * v.z,
    }
}

/// The strut constants in as many lanes as the platform needs. (Without a heap there
/// is no boxing the larger variant; the enum keeps one of the two, not both.)
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub(crate) enum StrutLanes {
    /// Up to [`N_SMALL`] struts.
    Small(Consts<N_SMALL>),
    /// Up to [`MAX_STRUTS`].
    All(Consts<MAX_STRUTS>),
}

impl StrutLanes {
    /// For `struts`.
    pub(crate) fn new(struts: &[Strut]) -> Self {
        if struts.len() <= N_SMALL { StrutLanes::Small(Consts::new(struts)) } else { StrutLanes::All(Consts::new(struts)) }
    }
}

/// The constants of the struts, by lane.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Consts<const N: usize> {
    p: V<N>,
    q: V<N>,
    natural_length: X<N>,
    stiffness: X<N>,
    damping: X<N>,
    actuator_limit: X<N>,
    stroke: X<N>,
    stop_stiffness: X<N>,
    stop_damping: X<N>,
    c_s: X<N>,
    c_u: X<N>,
    m1: X<N>,
    m2: X<N>,
    e1: X<N>,
    e2: X<N>,
    /// The parts' summed transverse inertia `J_t` about their centres.
    jt: X<N>,
    /// The parts' summed axial inertia `J_a`.
    ja: X<N>,
    /// Some strut has an axial inertia (else its terms are skipped).
    any_axial: bool,
    /// `[p x]^T [p x] = |p|^2 I - p p^T`: entries xx, yx, yy, zx, zy, zz.
    p_gram: [X<N>; 6],
    /// `[q x]^T [q x]`, likewise.
    q_gram: [X<N>; 6],
}

/// The six entries `xx, yx, yy, zx, zy, zz` of `|r|^2 I - r r^T`, by lane.
fn gram<const N: usize>(r: &V<N>) -> [X<N>; 6] {
    let n2 = r.norm_squared();
    [n2 - r.x * r.x, -(r.y * r.x), n2 - r.y * r.y, -(r.z * r.x), -(r.z * r.y), n2 - r.z * r.z]
}

impl<const N: usize> Consts<N> {
    /// The first `N` of `struts`.
    pub(crate) fn new(struts: &[Strut]) -> Self {
        let x = |f: fn(&Strut) -> f64| {
            let mut v = [0.0; MAX_STRUTS];
            for (e, s) in v.iter_mut().zip(struts) {
                *e = f(s);
            }
            X::gather(v.get(..struts.len().min(MAX_STRUTS)).unwrap_or(&[]))
        };
        let (p, q) = (V::gather(struts, |s| s.p_up_m), V::gather(struts, |s| s.q_bus_m));
        Self {
            p,
            q,
            p_gram: gram(&p),
            q_gram: gram(&q),
            natural_length: x(|s| s.natural_length_m),
            stiffness: x(|s| s.params.stiffness_n_m),
            damping: x(|s| s.params.damping_n_s_m),
            actuator_limit: x(|s| s.params.actuator_force_limit_n),
            stroke: x(|s| s.params.stroke_limit_m),
            stop_stiffness: x(|s| s.params.end_stop_stiffness_n_m),
            stop_damping: x(|s| s.params.end_stop_damping_n_s_m),
            c_s: x(|s| s.params.spherical_joint_friction_nms),
            c_u: x(|s| s.params.universal_joint_friction_nms),
            m1: x(|s| s.params.lower_mass_kg),
            m2: x(|s| s.params.upper_mass_kg),
            e1: x(|s| s.params.lower_length_m),
            e2: x(|s| s.params.upper_length_m),
            jt: x(|s| s.params.lower_inertia_kg_m2[0] + s.params.upper_inertia_kg_m2[0]),
            ja: x(|s| s.params.lower_inertia_kg_m2[1] + s.params.upper_inertia_kg_m2[1]),
            any_axial: struts.iter().any(|s| s.params.lower_inertia_kg_m2[1] + s.params.upper_inertia_kg_m2[1] != 0.0),
        }
    }
}

/// Everything an evaluation needs of the struts (all vectors in e unless said).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Eval<const N: usize> {
    /// Force on the up platform at `b`.
    pub force_b: V<N>,
    /// Force on the bus at `a`.
    pub force_a: V<N>,
    /// Torque on the up platform about its centre of mass.
    pub torque_up: V<N>,
    /// Torque on the bus about its centre of mass.
    pub torque_bus: V<N>,
    /// The kinematics and axial forces, if asked for.
    pub detail: Option<Detail<N>>,
    /// Two-piece struts: their inertia terms.
    pub two_piece: Option<TwoPieceLanes<N>>,
}

/// The kinematics and axial forces of the struts, by lane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Detail<const N: usize> {
    /// Lever arm of the down joint from the bus centre of mass.
    pub arm_q: V<N>,
    /// Lever arm of the up joint from the up platform's centre of mass.
    pub arm_p: V<N>,
    /// `L`.
    pub l_vec: V<N>,
    /// `L'`.
    pub l_vec_rate: V<N>,
    /// `l`.
    pub length: X<N>,
    /// `l'`.
    pub length_rate: X<N>,
    /// Axial force (zero in the lanes without a force law).
    pub force: X<N>,
    /// Its end-stop part.
    pub stop: X<N>,
}

/// The terms of the two-piece mass matrix, by lane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TwoPieceLanes<const N: usize> {
    /// `s`.
    pub dir: V<N>,
    /// The `beta` of `m_aa`, `m_ab`, `m_bb`.
    pub beta: [X<N>; 3],
    /// `p x A_ue s` (up frame).
    pub rp: V<N>,
    /// `q x A_de s` (bus frame).
    pub rq: V<N>,
    /// `A_ue arm_q`, the down joint's lever arm in the up frame.
    pub q_in_up: V<N>,
    /// `A_de s` (bus frame), for the parts' axial inertia; `None` if no strut has one.
    pub s_in_bus: Option<V<N>>,
}

/// Which lanes have a force law, and the factors on their stiffness and damping.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ForceLaw<const N: usize> {
    /// Lane `l` has the force law (spring, damper, actuator, end stops).
    pub on: [bool; N],
    /// Factor on `k` (1: as configured; a stiffness loss is below 1).
    pub stiffness_scale: X<N>,
    /// Factor on `c`.
    pub damping_scale: X<N>,
}

/// Evaluates the struts. `law.on[l]`: lane `l` has a force law (spring, damper,
/// actuator, end stops; `k` and `c` times the lane's factors); otherwise its axial
/// force is zero (stuck: the constraint force is added after the solve; fractured: the
/// caller ignores the lane). `detail`: also return the kinematics (for reports and
/// stuck-strut constraints).
#[inline]
pub(crate) fn eval<const N: usize>(
    c: &Consts<N>,
    up: &BodyFrame,
    bus: &BodyFrame,
    actuator: X<N>,
    law: &ForceLaw<N>,
    two_piece: bool,
    detail: bool,
) -> Eval<N> {
    // BodyFrame::point, strut_kinematics.
    let arm_p = mul3(&up.rotation, &c.p);
    let b = V::splat(&up.position_m) + arm_p;
    let b_rate = V::splat(&up.velocity_m_s) + V::splat(&up.omega_e).cross(&arm_p);
    let arm_q = mul3(&bus.rotation, &c.q);
    let a = V::splat(&bus.position_m) + arm_q;
    let a_rate = V::splat(&bus.velocity_m_s) + V::splat(&bus.omega_e).cross(&arm_q);
    let l_vec = b - a;
    let l_vec_rate = b_rate - a_rate;
    let length = l_vec.norm_squared().map(libm::sqrt);
    let inv = length.map(|l| if l > 0.0 { 1.0 / l } else { f64::NAN });
    let dir = l_vec.scale(inv);
    let length_rate = dir.dot(&l_vec_rate);
    let omega_strut = dir.cross(&l_vec_rate).scale(inv);

    // axial_force, end_stop_force, saturate.
    let x = length - c.natural_length;
    let mut stop = X::default();
    let mut force = X::default();
    // A factor of 1 is exact: the healthy struts' forces are those of the scalar law.
    let linear = (c.stiffness * law.stiffness_scale) * x + (c.damping * law.damping_scale) * length_rate;
    for (l, _) in law.on.iter().enumerate().filter(|(_, on)| **on) {
        let s = end_stop_force(c.stroke.0[l], c.stop_stiffness.0[l], c.stop_damping.0[l], x.0[l], length_rate.0[l]);
        stop.0[l] = s;
        force.0[l] = linear.0[l] - strut::saturate(actuator.0[l], c.actuator_limit.0[l]) + s;
    }

    // joint_friction.
    let w_up = V::splat(&up.omega_e);
    let w_bus = V::splat(&bus.omega_e);
    let w_strut = omega_strut + dir.scale(dir.dot(&w_bus));
    let f_p = (w_strut - w_up).scale(c.c_s);
    let f_q = (w_strut - w_bus).scale(c.c_u);
    let tau = -(f_p + f_q);
    let force_up = tau.cross(&dir).scale(inv);
    let torque_bus = f_q + dir.scale(dir.dot(&tau));

    // The loads on the bodies (PlantModel::accumulate).
    let mut force_b = V::default() - dir.scale(force);
    force_b = force_b + force_up;
    let mut force_a = -force_b;
    let mut tp = None;
    let mut spin_bus = V::default();
    if two_piece {
        // joint_bias_accel, two_piece_inertia.
        let a_bias = w_bus.cross(&w_bus.cross(&arm_q));
        let b_bias = w_up.cross(&w_up.cross(&arm_p));
        let (m1, m2, e1, e2) = (c.m1, c.m2, c.e1, c.e2);
        let (mu1, mu2) = (e1 * inv, e2 * inv);
        let proj = |v: &V<N>| *v - dir.scale(dir.dot(v));
        let s_rate = (l_vec_rate - dir.scale(length_rate)).scale(inv);
        let kappa = -(s_rate.scale(X::splat(2.0) * length_rate * inv) + dir.scale(s_rate.norm_squared()));
        let d_bias = proj(&(b_bias - a_bias));
        let c1 = a_bias + d_bias.scale(mu1) + kappa.scale(e1);
        let c2 = b_bias - d_bias.scale(mu2) - kappa.scale(e2);
        let (p1, p2) = (proj(&c1), proj(&c2));
        // The parts' own inertia (strut::two_piece_inertia).
        let jl2 = c.jt * inv * inv;
        let sigma = dir.dot(&w_bus);
        let two = X::splat(2.0);
        let f_rot = -(d_bias.scale(jl2)) + s_rate.scale(two * jl2 * length_rate) + omega_strut.scale(c.ja * sigma * inv);
        let bias_a = -((c1 - p1.scale(mu1)).scale(m1) + p2.scale(mu2 * m2)) - f_rot;
        let bias_b = -(p1.scale(mu1 * m1) + (c2 - p2.scale(mu2)).scale(m2)) + f_rot;
        let one = X::splat(1.0);
        let beta = [
            m1 * (mu1 * mu1 - two * mu1) + m2 * mu2 * mu2 + jl2,
            m1 * mu1 * (one - mu1) + m2 * mu2 * (one - mu2) - jl2,
            m1 * mu1 * mu1 + m2 * (mu2 * mu2 - two * mu2) + jl2,
        ];
        tp = Some(TwoPieceLanes {
            dir,
            beta,
            rp: c.p.cross(&tr_mul3(&up.rotation, &dir)),
            rq: c.q.cross(&tr_mul3(&bus.rotation, &dir)),
            q_in_up: tr_mul3(&up.rotation, &arm_q),
            s_in_bus: c.any_axial.then(|| tr_mul3(&bus.rotation, &dir)),
        });
        force_a = force_a + bias_a;
        force_b = force_b + bias_b;
        if c.any_axial {
            spin_bus = -(dir.scale(c.ja * s_rate.dot(&w_bus)));
        }
    }
    Eval {
        detail: detail.then_some(Detail { arm_q, arm_p, l_vec, l_vec_rate, length, length_rate, force, stop }),
        torque_up: f_p + arm_p.cross(&force_b),
        torque_bus: torque_bus + arm_q.cross(&force_a) + spin_bus,
        force_a,
        force_b,
        two_piece: tp,
    }
}

/// The sum of the lanes, pairwise (two running sums, then their sum).
#[inline]
fn hsum<const N: usize>(x: X<N>) -> f64 {
    const { assert!(N.is_multiple_of(2)) };
    let mut acc = [0.0; 2];
    for pair in x.0.chunks_exact(2) {
        acc[0] += pair[0];
        acc[1] += pair[1];
    }
    acc[0] + acc[1]
}

/// `sum_l a_l b_l`.
#[inline]
fn hdot<const N: usize>(a: X<N>, b: X<N>) -> f64 {
    hsum(a * b)
}

/// Gathers the two-piece struts' endpoint inertia of the `active` lanes into `m`: the
/// sums of [`crate::mass`] (`c = alpha + beta` with `alpha = m1, 0, m2`).
#[inline]
pub(crate) fn add_mass<const N: usize>(m: &mut StrutMassSums, c: &Consts<N>, tp: &TwoPieceLanes<N>, active: [bool; N]) {
    let mask = |x: X<N>| {
        let mut o = x;
        for (e, a) in o.0.iter_mut().zip(active.iter()) {
            if !a {
                *e = 0.0;
            }
        }
        o
    };
    let b_ab = mask(tp.beta[1]);
    let c_aa = mask(c.m1 + tp.beta[0]);
    let c_ab = b_ab;
    let c_bb = mask(c.m2 + tp.beta[2]);
    let v3 = |w: X<N>, r: &V<N>| Vector3::new(hdot(w, r.x), hdot(w, r.y), hdot(w, r.z));
    let sym = |w: X<N>, g: &[X<N>; 6]| {
        let e = |k: usize| hdot(w, g[k]);
        let (xx, yx, yy, zx, zy, zz) = (e(0), e(1), e(2), e(3), e(4), e(5));
        Matrix3::new(xx, yx, zx, yx, yy, zy, zx, zy, zz)
    };
    m.c_bb += hsum(c_bb);
    m.p_bb += v3(c_bb, &c.p);
    m.pp_bb += sym(c_bb, &c.p_gram);
    m.c_aa += hsum(c_aa);
    m.q_aa += v3(c_aa, &c.q);
    m.qq_aa += sym(c_aa, &c.q_gram);
    m.c_ab += hsum(c_ab);
    m.p_ab += v3(c_ab, &c.p);
    m.q_ab += v3(c_ab, &c.q);
    let qp = tp.q_in_up;
    let pq = hdot(c_ab, c.p.dot(&qp));
    let w = [c_ab * qp.x, c_ab * qp.y, c_ab * qp.z];
    let pj = [c.p.x, c.p.y, c.p.z];
    for (i, wi) in w.iter().enumerate() {
        for (j, pj) in pj.iter().enumerate() {
            m.s_ab[(i, j)] += hdot(*wi, *pj) - if i == j { pq } else { 0.0 };
        }
    }
    for l in (0..N).filter(|&l| active[l]) {
        let (d, rp, rq) = (tp.dir.lane(l), tp.rp.lane(l), tp.rq.lane(l));
        let g_b = [d.x, d.y, d.z, rp.x, rp.y, rp.z];
        let g_a = [d.x, d.y, d.z, rq.x, rq.y, rq.z];
        m.add_rank_two(&g_a, &g_b, tp.beta.map(|b| b.lane(l)));
    }
    if let Some(u) = &tp.s_in_bus {
        for l in (0..N).filter(|&l| active[l]) {
            m.add_bus_spin(&u.lane(l), c.ja.lane(l));
        }
    }
}

/// [`crate::strut::end_stop_force`] on the parameters it reads.
#[inline]
fn end_stop_force(lim: f64, stiffness: f64, damping: f64, extension_m: f64, rate_m_s: f64) -> f64 {
    if extension_m > lim {
        (stiffness * (extension_m - lim) + damping * rate_m_s).max(0.0)
    } else if extension_m < -lim {
        (stiffness * (extension_m + lim) + damping * rate_m_s).min(0.0)
    } else {
        0.0
    }
}
