//! Isolation: after a detection, the next `K` fresh samples decide what changed, and for
//! a residual that is a plain offset a slow regression over a preload period decides
//! between a passive-law loss and a sensor's offset (tests and the signature table in
//! the [parent module](super)).
//!
//! Over the `K` samples (residual `r`, actuator force `u` and the load cell `f` at each
//! fit centre; the newest length `l`):
//!
//! ```text
//!   F     = sum f^2 / sigma_f^2                     zero force          -> fractured
//!   A     = sum (r - u)^2 / sigma_r^2               passive law holds   -> actuator lost
//!   O     = sum (r - r_bar)^2 / sigma_r^2           constant residual   -> slow regression
//!   Lv    = sum (l - l_bar)^2 / sigma_l^2           frozen length       -> stuck
//!   D2    = sum d2^2 / (6 sigma_l^2)                encoder at fault    -> length noisy / spikes
//! ```
//!
//! (`d2 = l_j - 2 l_(j-1) + l_(j-2)` over consecutive raw samples, the round's and the raw
//! window's at its start: an encoder's spike a few ticks before the detection is in it.
//! White noise gives `var d2 = 6 sigma_l^2`; neighbours correlate by -2/3 and 1/6, which
//! raises the variance of the sum by 1.9, within the residual thresholds' `alpha = 2`.)
//!
//! A lost actuator: the passive law fits (`A` small) and `r - u` scatters about its mean
//! within the sensors' noise alone (`sum (a - a_w)^2 / v_j` below the offset threshold,
//! `a = r - u`: the dither is in the residual, all of it); a round whose energy `sum r^2 / sigma_j^2` is
//! within its chi-square bound (`alpha = 1`) is quiet and ends inconclusive, it does not
//! start the slow regression.
//!
//! Stuck needs `Lv` within the noise and a second sign that the strut is a rigid link:
//!
//! - the platform moves around it: another healthy strut's length scatters beyond
//!   [`platform_motion_threshold`](super::IsolationParams) over the rate-fit window
//!   while this one's does not (the kinematic consistency of the lengths), or
//! - the held-strut signature: over the newest `K + 6` residuals, the fit
//!   `r = a + b u + c cos(w t) + s sin(w t)`, `w` the CMG rotors' line. A held strut's
//!   load cell reads the constraint force, which carries the rotors' imbalance force
//!   the suspension kept from the bus (about a newton at 100 Hz on the reference
//!   platform, `F` of `(c, s)` in the hundreds) and, at the dither's 250 Hz, far above
//!   the suspension modes, what keeps the mass-dominated platform from accelerating
//!   along the strut: `b = 1 - sum_j (G_ij / G_ii) cos(phi_j - phi_i)` with `G` the
//!   struts' mobility, not the quasi-static 1 (-1.1 for strut 4 of the reference
//!   platform). Either `F` or `t^2` of `b` beyond its white-noise tail
//!   ([`FDI_HELD_TAIL_PROBABILITY`](crate::consts::FDI_HELD_TAIL_PROBABILITY) each)
//!   marks the strut held.
//!
//! A load cell's noise or spikes on a quiet platform are white: neither test passes but
//! at that tail probability per round, and the rounds end as the sensor's finding: the
//! encoder's if `D2` passes its bound, else the load cell's; spikes if one outlier carries
//! the round (for the encoder: its footprint `s, -2 s, s`, 1.5 times the largest `d2^2`,
//! taken out, the rest within the nominal noise; for the load cell: one term above the
//! detection's energy threshold, the rest within the noise), noisy otherwise.
//!
//! The slow regression over `N` samples, `r_j = a + b t_j + g p_j` (`p_j` the preload
//! acting at the sample: a command, so without the encoder's noise, which in the measured
//! spring force would bias `g` towards -1; `t_j` in `[-1/2, 1/2]`), with each coefficient's
//! significance from the fit's own scatter. A stiffness loss `phi` leaves the six-strut
//! platform's strut forces at zero in equilibrium (six struts, six degrees of freedom), so
//! the spring stretches to `p / ((1 - phi) k)` and `r = -p phi / (1 - phi)`: `g < 0`
//! significant is a stiffness loss of fraction `-g / (1 - g)`; else a
//! significant slope `b` is a sensor's drift and a significant `a` a sensor's bias,
//! the load cell's if the up platform's force balance `n_i . sum_j n_j f_j` (zero for
//! true forces: the platform's only external forces are the struts') moves with the
//! residual, the encoder's if it does not.

use nalgebra::{Matrix3, Matrix4, RealField, Vector3, Vector4};

use super::kinds::{FaultKind, StrutDecision};
use super::params::{FdiParams, chi_square_bound};
use super::window::{RAW_LEN, RawSample, ResidualSample, Ring};
use super::{Monitor, c, from_usize};
use crate::consts::FDI_MAX_WINDOW;
use crate::events::{Event, EventCode, Severity};
use crate::sensor_ref::{SensorFinding, SensorRef};

/// Isolation accumulators over `K` fresh samples.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Isolation<T> {
    pub(crate) n: usize,
    pub(crate) sum_f2: T,
    /// Lengths relative to the first sample (keeps f32 digits).
    pub(crate) ref_dl: T,
    pub(crate) sum_x: T,
    pub(crate) sum_x2: T,
    /// `sum (r - u)^2 / sigma_j^2` (each sample's own variance).
    sum_a2: T,
    /// `sum (r - u - ref_a) / v_j` and `sum (r - u - ref_a)^2 / v_j` (`v_j` as below,
    /// `ref_a` the first sample's `r - u`): the passive-law residual's scatter.
    ref_a: T,
    sum_wa: T,
    sum_wa2: T,
    /// Weighted residual sums about `ref_r`: `sum 1/v_j`, `sum x/v_j`, `sum x^2/v_j`
    /// (`x = r - ref_r`, `v_j` the sensors' and the fit's variance of sample `j`), and
    /// `sum v_j` (their mean).
    sum_w: T,
    sum_wr: T,
    sum_wr2: T,
    sum_var: T,
    /// Residual sums, relative to the first sample's (keeps f32 digits).
    ref_r: T,
    sum_r: T,
    sum_r2: T,
    /// Largest single energy term and the sum of them (a spike dominates its window).
    max_q: T,
    sum_q: T,
    /// The encoder's second differences `d2 = l_j - 2 l_(j-1) + l_(j-2)` over consecutive
    /// raw samples (the round's and the raw window's at its start): the last two lengths
    /// with their ticks, `sum d2^2`, the largest `d2^2` and the count, m^2.
    len_prev: [Option<(u64, T)>; 2],
    sum_d2: T,
    max_d2: T,
    n_d2: usize,
}

impl<T: RealField + Copy> Isolation<T> {
    pub(crate) fn new() -> Self {
        let z = T::zero();
        Self {
            n: 0,
            sum_f2: z,
            ref_dl: z,
            sum_x: z,
            sum_x2: z,
            sum_a2: z,
            ref_a: z,
            sum_wa: z,
            sum_wa2: z,
            sum_w: z,
            sum_wr: z,
            sum_wr2: z,
            sum_var: z,
            ref_r: z,
            sum_r: z,
            sum_r2: z,
            max_q: z,
            sum_q: z,
            len_prev: [None, None],
            sum_d2: z,
            max_d2: z,
            n_d2: 0,
        }
    }

    /// A new round seeded with the raw window's lengths (a spike of the encoder a few
    /// ticks before the detection is still in it).
    pub(crate) fn seeded(raw: &Ring<RawSample<T>, RAW_LEN>) -> Self {
        let mut iso = Self::new();
        for s in raw.newest(RAW_LEN) {
            iso.add_length(s.tick, s.dl);
        }
        iso
    }

    /// One raw encoder sample `l - l0` of base tick `tick`: its second difference with the
    /// two before it, if they are the two ticks before (a lost sample breaks the chain).
    pub(crate) fn add_length(&mut self, tick: u64, dl: T) {
        if let [Some((t1, l1)), Some((t2, l2))] = self.len_prev
            && t1.saturating_add(1) == tick
            && t2.saturating_add(2) == tick
        {
            let d2 = dl - l1 - l1 + l2;
            let q = d2 * d2;
            self.sum_d2 += q;
            self.max_d2 = self.max_d2.max(q);
            self.n_d2 = self.n_d2.saturating_add(1);
        }
        let [newest, _] = self.len_prev;
        self.len_prev = [Some((tick, dl)), newest];
    }

    /// One new residual sample, with the length `l - l0` of its centre sample (a lost
    /// sample has no residual and is left out, not taken as zero).
    pub(crate) fn add(&mut self, res: &ResidualSample<T>) {
        let dl = res.dl;
        if self.n == 0 {
            self.ref_dl = dl;
            self.ref_r = res.r;
        }
        let x = dl - self.ref_dl;
        self.sum_f2 += res.f * res.f;
        self.sum_x += x;
        self.sum_x2 += x * x;
        let a = res.r - res.u;
        if self.n == 0 {
            self.ref_a = a;
        }
        self.sum_a2 += a * a * res.we;
        let r = res.r - self.ref_r;
        if res.w > T::zero() {
            self.sum_w += res.w;
            self.sum_wr += r * res.w;
            self.sum_wr2 += r * r * res.w;
            self.sum_var += T::one() / res.w;
            let da = a - self.ref_a;
            self.sum_wa += da * res.w;
            self.sum_wa2 += da * da * res.w;
        }
        self.sum_r += r;
        self.sum_r2 += r * r;
        self.max_q = self.max_q.max(res.q);
        self.sum_q += res.q;
        self.n = self.n.saturating_add(1);
    }

    /// `sum (l - l_mean)^2`.
    pub(crate) fn length_scatter(&self) -> T {
        let n = from_usize::<T>(self.n.max(1));
        (self.sum_x2 - self.sum_x * self.sum_x / n).max(T::zero())
    }

    /// `sum (a - a_w)^2 / v_j` about the weighted mean `a_w` of `a = r - u`.
    fn passive_scatter(&self) -> T {
        if self.sum_w <= T::zero() {
            return T::zero();
        }
        (self.sum_wa2 - self.sum_wa * self.sum_wa / self.sum_w).max(T::zero())
    }

    /// `sum (r - r_w)^2 / v_j` about the weighted mean `r_w`.
    fn residual_scatter(&self) -> T {
        if self.sum_w <= T::zero() {
            return T::zero();
        }
        (self.sum_wr2 - self.sum_wr * self.sum_wr / self.sum_w).max(T::zero())
    }
}

/// Residuals the held-strut signature fits: the isolation window and the six before it
/// (eight residual degrees of freedom: with four, the tails at 1e-4 sit above what a
/// held strut's imperfect rotor line gives in closed loop).
pub(crate) fn held_window(isolation_window_ticks: usize) -> usize {
    isolation_window_ticks.saturating_add(6).min(FDI_MAX_WINDOW)
}

/// The held-strut signature over the newest [`held_window`] residuals (module docs):
/// the least-squares fit `r = a + b u + c cos(w t) + s sin(w t)` (`w` the rotor line,
/// left out at 0 Hz) gives `F` of the pair `(c, s)` and `t^2` of `b`; the strut looks held
/// if either passes its threshold.
fn held_signature<T: RealField + Copy>(res: &Ring<ResidualSample<T>, FDI_MAX_WINDOW>, p: &FdiParams<T>) -> Held {
    let n = held_window(p.isolation_window_ticks);
    if res.buf.len() < n || n < 6 {
        return Held::default();
    }
    let ip = &p.isolation;
    let line = ip.rotor_line_hz > T::zero();
    let w = T::two_pi() * ip.rotor_line_hz / p.sample_rate_hz;
    // Normal equations of [1, u, cos, sin] (the reduced fit is the top-left 2x2 block),
    // residuals relative to the first one's (keeps f32 digits), each at its centre tick
    // (a lost sample is left out; the line's phase keeps time).
    let (mut xtx, mut xtr, mut rtr) = (Matrix4::<T>::zeros(), Vector4::<T>::zeros(), T::zero());
    let (r0, t0) = res.newest(n).next().map_or((T::zero(), 0), |s| (s.r, s.tick));
    // The line's phasor, turned by `w` per tick (two sines per call, not two per sample:
    // the firmware's f32 sine costs a few hundred instructions).
    let (cw, sw) = (w.cos(), w.sin());
    let (mut pc, mut ps, mut at) = (T::one(), T::zero(), t0);
    for s in res.newest(n) {
        let step = s.tick.saturating_sub(at);
        if step > MAX_PHASOR_STEPS {
            // A long gap: anew from the phase (the span is a few windows, exact in f32).
            let phase = w * c::<T>(s.tick.saturating_sub(t0) as f64);
            (pc, ps) = (phase.cos(), phase.sin());
        } else {
            for _ in 0..step {
                (pc, ps) = (pc * cw - ps * sw, ps * cw + pc * sw);
            }
        }
        at = s.tick;
        let x = if line { Vector4::new(T::one(), s.u, pc, ps) } else { Vector4::new(T::one(), s.u, T::zero(), T::zero()) };
        let r = s.r - r0;
        xtx += x * x.transpose();
        xtr += x * r;
        rtr += r * r;
    }
    if !line {
        // Keeps the matrix invertible: the line's unknowns drop out.
        xtx.m33 = T::one();
        xtx.m44 = T::one();
    }
    let Some(inv) = xtx.try_inverse() else { return Held::default() };
    let beta = inv * xtr;
    let d = from_usize::<T>(n.saturating_sub(if line { 4 } else { 2 }));
    let rss = (rtr - beta.dot(&xtr)).max(T::zero());
    let s2 = rss / d;
    if s2 <= T::zero() {
        // An exact fit: noise-free readings, the signature is whatever moves.
        return Held { line: beta.z != T::zero() || beta.w != T::zero(), dither: beta.y != T::zero() };
    }
    let t2 = beta.y * beta.y / (inv.m22 * s2);
    let dither = t2 > ip.held_dither_threshold;
    if !line {
        return Held { line: false, dither };
    }
    // F of the line: (RSS without it - RSS with it) / 2 / s2, from the reduced 2x2 fit.
    let (a11, a12, a22) = (xtx.m11, xtx.m12, xtx.m22);
    let det = a11 * a22 - a12 * a12;
    if det <= T::zero() {
        return Held { line: false, dither };
    }
    let (b0, b1) = (xtr.x, xtr.y);
    let explained = (a22 * b0 * b0 - c::<T>(2.0) * a12 * b0 * b1 + a11 * b1 * b1) / det;
    let rss_reduced = (rtr - explained).max(rss);
    let f = (rss_reduced - rss) / (c::<T>(2.0) * s2);
    Held { line: f > ip.held_line_threshold, dither }
}

/// Ticks the line's phasor is turned step by step; beyond, it is computed anew.
const MAX_PHASOR_STEPS: u64 = 16;

/// Which of the held-strut signature's two tests passed.
#[derive(Debug, Clone, Copy, Default)]
struct Held {
    /// The rotors' line is in the residual: only a rigid link carries it.
    line: bool,
    /// The residual carries the actuator force: a rigid link, or a lost actuator (the
    /// passive-law test tells them apart).
    dither: bool,
}

/// The slow regression `r = a + b t + g s` over the residuals of `N` ticks (module docs).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Slow<T> {
    n: u32,
    /// Centre tick of the first residual and of the newest (the window spans ticks: a
    /// lost sample is left out, the time regressor keeps its tick).
    first_tick: Option<u64>,
    last_tick: u64,
    /// `X^T X` (upper triangle: 11 12 13 22 23 33), `X^T r`, `r^T r`.
    xtx: [T; 6],
    xtr: [T; 3],
    rtr: T,
    sum_r: T,
    /// `sum n_i . (sum_j n_j f_j)`, N.
    balance: T,
}

impl<T: RealField + Copy> Slow<T> {
    pub(crate) fn new() -> Self {
        let z = T::zero();
        Self { n: 0, first_tick: None, last_tick: 0, xtx: [z; 6], xtr: [z; 3], rtr: z, sum_r: z, balance: z }
    }

    /// A residual of the window of `n_total` ticks, with its centre sample's projected
    /// balance; `t = (tick - first) / N - 1/2`.
    pub(crate) fn add(&mut self, res: &ResidualSample<T>, n_total: u32) {
        let first = *self.first_tick.get_or_insert(res.tick);
        self.last_tick = res.tick;
        // The span is below N (the window closes at N ticks), exact in f32.
        let j = res.tick.saturating_sub(first) as f64;
        let t = c::<T>(j) / c::<T>(f64::from(n_total.max(1))) - c(0.5);
        let x = [T::one(), t, res.pre];
        let mut k = 0;
        for i in 0..3 {
            for j in i..3 {
                if let (Some(slot), Some(a), Some(b)) = (self.xtx.get_mut(k), x.get(i), x.get(j)) {
                    *slot += *a * *b;
                }
                k += 1;
            }
        }
        for (slot, xi) in self.xtr.iter_mut().zip(x.iter()) {
            *slot += *xi * res.r;
        }
        self.rtr += res.r * res.r;
        self.sum_r += res.r;
        self.balance += res.bal;
        self.n = self.n.saturating_add(1);
    }

    pub(crate) fn count(&self) -> u32 {
        self.n
    }

    /// Ticks spanned so far, first to newest residual inclusive.
    pub(crate) fn span(&self) -> u64 {
        self.first_tick.map_or(0, |f| self.last_tick.saturating_sub(f).saturating_add(1))
    }

    /// Coefficients `[a, b, g]` and their t statistics, or `None` if the regressors do
    /// not separate (singular normal equations).
    fn solve(&self) -> Option<([T; 3], [T; 3])> {
        let [a11, a12, a13, a22, a23, a33] = self.xtx;
        let m = Matrix3::new(a11, a12, a13, a12, a22, a23, a13, a23, a33);
        let inv = m.try_inverse()?;
        let rhs = Vector3::new(self.xtr[0], self.xtr[1], self.xtr[2]);
        let beta = inv * rhs;
        let dof = c::<T>(f64::from(self.n.saturating_sub(3).max(1)));
        let rss = (self.rtr - beta.dot(&rhs)).max(T::zero());
        let s2 = rss / dof;
        let b = |i: usize| beta.get(i).copied().unwrap_or(T::zero());
        let t = |i: usize| {
            let v = inv.get((i, i)).copied().unwrap_or(T::zero()) * s2;
            if v > T::zero() { b(i) / v.sqrt() } else { T::zero() }
        };
        Some(([b(0), b(1), b(2)], [t(0), t(1), t(2)]))
    }
}

/// What the isolation step concluded for a strut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Outcome<T> {
    /// Not yet (too few samples, or waiting for a flat sensor to confirm).
    Pending,
    /// A strut failure, with the lost fraction for a degradation.
    Strut(FaultKind, T),
    /// One of the strut's sensors is faulty.
    Sensor(SensorRef, SensorFinding, T),
    /// An offset of the residual: the slow regression decides.
    StartSlow,
    /// Tests pass again, or no signature fits this round.
    Inconclusive,
}

/// The decision once `K` samples are in (module docs). `flat` tells whether the load
/// cell or the encoder repeated one value over the whole window (a flat sensor waits
/// for the flatline test); `platform_moves` whether another healthy strut's length
/// moves beyond [`IsolationParams::platform_motion_threshold`](super::IsolationParams).
pub(crate) fn decide<T: RealField + Copy>(
    m: &Monitor<T>,
    p: &FdiParams<T>,
    sigma_l: T,
    strut: u8,
    flat: bool,
    platform_moves: bool,
) -> Outcome<T> {
    let iso = &m.iso;
    if iso.n < p.isolation_window_ticks {
        return Outcome::Pending;
    }
    if flat {
        return Outcome::Pending;
    }
    let ip = &p.isolation;
    let force_stat = iso.sum_f2 / (p.force_noise_n * p.force_noise_n);
    let passive_stat = iso.sum_a2;
    if force_stat < p.zero_force_threshold {
        return Outcome::Strut(FaultKind::Fractured, T::zero());
    }
    let length_stat = iso.length_scatter() / (sigma_l * sigma_l);
    let frozen = length_stat < p.frozen_length_threshold;
    // Held: the length stays within its noise while the platform moves around it, or
    // while the load cell carries what only a rigid link carries (module docs). Before
    // the passive-law test: a held strut whose constraint force happens to equal its
    // spring's leaves `r = u`, as a lost actuator does, but carries the rotors' line.
    let held = held_signature(&m.res, p);
    if frozen && (platform_moves || held.line) {
        return Outcome::Strut(FaultKind::Stuck, T::zero());
    }
    // The encoder's second differences beyond their noise (`var d2 = 6 sigma_l^2`;
    // neighbouring ones correlate by -2/3 and 1/6, which the inflation covers as it does
    // the residual's): the length is at fault and the law's tests below would judge its
    // noise (a noisy encoder's round can fit the passive law by chance). Spikes if one
    // outlier dominates: its footprint (`d2` of `s`, `-2 s`, `s`: 1.5 times the largest
    // square) taken out, the rest is within the nominal noise.
    let (x, one, alpha) = (p.tail_exponent, T::one(), p.correlation_inflation);
    let var_d2 = c::<T>(6.0) * sigma_l * sigma_l;
    let (d2, d2_max) = (iso.sum_d2 / var_d2, iso.max_d2 / var_d2);
    if iso.n_d2 > 0 && d2 > chi_square_bound(iso.n_d2, x, alpha) {
        if m.inconclusive < ip.max_inconclusive_rounds {
            return Outcome::Inconclusive;
        }
        let rest = d2 - d2_max * c(1.5);
        let spikes = d2_max > chi_square_bound(1, x, alpha) && rest < chi_square_bound(iso.n_d2.saturating_sub(3).max(1), x, one);
        let finding = if spikes { SensorFinding::Spikes } else { SensorFinding::Noisy };
        let sigma = (iso.sum_d2 / (c::<T>(6.0) * from_usize::<T>(iso.n_d2))).sqrt();
        return Outcome::Sensor(SensorRef::Length(strut.saturating_sub(1)), finding, sigma);
    }
    // The passive law fits, within the law's tolerance and, about its mean, within the
    // sensors' noise alone: a lost actuator's residual is all of `u`, dither included. The
    // residual's size against the healthy law would not do: under the tolerance (the
    // variance of `dk k dl` at the preload's stretch) a lost actuator's `r = u` of 0.3 N
    // passes it in hold (136 against 180). Nor the tolerance alone: an offset near the
    // strut's preload (a load cell's bias of 0.5 N against a 0.5 N command) fits the
    // passive law as well, but scatters about it by the dither's +/- A / sqrt 2.
    if passive_stat < ip.passive_law_threshold && iso.passive_scatter() < ip.offset_threshold {
        return Outcome::Strut(FaultKind::ActuatorLost, T::zero());
    }
    if frozen && held.dither {
        return Outcome::Strut(FaultKind::Stuck, T::zero());
    }
    if held.line || held.dither {
        return Outcome::Inconclusive;
    }
    // The residual does not carry the actuator's force: a sensor or a passive law. A
    // round whose residual is within the noise has nothing to explain (the spikes that
    // tripped the detection have passed): not an offset for the slow regression.
    if iso.sum_q < chi_square_bound(iso.n, x, one) {
        return Outcome::Inconclusive;
    }
    let offset_stat = iso.residual_scatter();
    if offset_stat < ip.offset_threshold {
        return Outcome::StartSlow;
    }
    if m.inconclusive < ip.max_inconclusive_rounds {
        return Outcome::Inconclusive;
    }
    // Scatter without the actuator's signature, round after round, the encoder within its
    // noise: the load cell is noisy, or spikes if one term above the detection's
    // threshold carries the round (the rest within the noise).
    let i = strut.saturating_sub(1);
    let spikes = iso.max_q > p.energy_threshold && iso.sum_q - iso.max_q < chi_square_bound(iso.n.saturating_sub(1).max(1), x, one);
    let finding = if spikes { SensorFinding::Spikes } else { SensorFinding::Noisy };
    Outcome::Sensor(SensorRef::LoadCell(i), finding, (iso.sum_q / from_usize::<T>(iso.n.max(1))).sqrt())
}

/// The slow regression's decision (module docs), once its window is full.
pub(crate) fn decide_slow<T: RealField + Copy>(s: &Slow<T>, p: &FdiParams<T>, strut: u8) -> Outcome<T> {
    if s.span() < u64::from(p.isolation.slow_window_ticks) {
        return Outcome::Pending;
    }
    let thr = p.isolation.slow_threshold;
    let Some((beta, t)) = s.solve() else { return Outcome::Inconclusive };
    let [a, b, g] = beta;
    let [ta, tb, tg] = t;
    let i = strut.saturating_sub(1);
    if tg < -thr {
        return Outcome::Strut(FaultKind::StiffnessLoss, (-g / (T::one() - g)).max(T::zero()).min(T::one()));
    }
    let n = c::<T>(f64::from(s.count().max(1)));
    let (r_mean, balance) = (s.sum_r / n, s.balance / n);
    // The load cell's offset moves the balance with the residual; the encoder's does not.
    let load_cell = (balance - r_mean).abs() < balance.abs();
    let sensor = if load_cell { SensorRef::LoadCell(i) } else { SensorRef::Length(i) };
    if tb.abs() > thr {
        return Outcome::Sensor(sensor, SensorFinding::Drift, b);
    }
    if ta.abs() > thr {
        return Outcome::Sensor(sensor, SensorFinding::Bias, a);
    }
    Outcome::Inconclusive
}

/// Latches a strut failure on `m` and returns its event.
pub(crate) fn latch<T: RealField + Copy>(m: &mut Monitor<T>, kind: FaultKind, fraction: T, stat: T, tick: u64, id: u8) -> Event<T> {
    m.report.decision = StrutDecision::of(kind);
    m.report.isolated_tick = Some(tick);
    m.report.lost_fraction = fraction;
    Event::new(tick, Severity::Critical, EventCode::FaultIsolated, id, [c(f64::from(kind.code())), stat])
}
