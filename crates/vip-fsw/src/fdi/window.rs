//! The FDI's sample windows and the force-law residual at the centre of the line fit
//! (equations in the [parent module](super)).

use nalgebra::RealField;

use super::params::StrutFdiParams;
use super::{c, from_usize};
use crate::consts::FDI_RATE_FIT_LEN;

/// A sample window: the newest values, at most `N`, in a [`heapless::Deque`]. A push on
/// a full window drops the oldest value first. [`Ring::newest`] yields values oldest
/// first, the order in which every window sum of this module is accumulated, so the
/// sums round exactly as they did over the hand-written ring this replaced.
#[derive(Debug, Clone)]
pub(crate) struct Ring<X, const N: usize> {
    pub(crate) buf: heapless::Deque<X, N>,
}

impl<X: Copy, const N: usize> Ring<X, N> {
    /// An empty window. `_fill` is unused (a deque holds no filler values); the
    /// hand-written ring took one.
    pub(crate) fn new(_fill: X) -> Self {
        Self { buf: heapless::Deque::new() }
    }

    /// Appends `x`, dropping the oldest value when the window is full.
    pub(crate) fn push(&mut self, x: X) {
        if self.buf.is_full() {
            let _ = self.buf.pop_front();
        }
        let _ = self.buf.push_back(x);
    }

    /// Empties the window.
    pub(crate) fn clear(&mut self) {
        self.buf.clear();
    }

    /// The newest `n` (at most `len`), oldest first: the tail of the deque's two
    /// in-order slices.
    pub(crate) fn newest(&self, n: usize) -> impl Iterator<Item = &X> + '_ {
        let (old, new) = self.buf.as_slices();
        let from_new = n.min(new.len());
        let from_old = n.saturating_sub(from_new).min(old.len());
        let old = old.get(old.len().saturating_sub(from_old)..).unwrap_or(&[]);
        let new = new.get(new.len().saturating_sub(from_new)..).unwrap_or(&[]);
        old.iter().chain(new.iter())
    }
}

/// Raw samples kept per strut: the fit window of the older of the (at most) two centres
/// a sample can complete, `FDI_RATE_FIT_LEN + 1` ticks back from the newest.
pub(crate) const RAW_LEN: usize = FDI_RATE_FIT_LEN + 1;
/// Half the fit window, ticks: the residual's lag behind the newest sample.
pub(crate) const HALF_FIT: u64 = (FDI_RATE_FIT_LEN / 2) as u64;
/// Fewest samples a line fit is made from.
pub(crate) const MIN_FIT_SAMPLES: usize = 3;

#[derive(Debug, Clone, Copy)]
pub(crate) struct RawSample<T> {
    /// Base tick of the sample.
    pub(crate) tick: u64,
    /// `l - l0`, m.
    pub(crate) dl: T,
    pub(crate) f: T,
    pub(crate) u: T,
    /// The preload part of `u`, N (exact: the command, no sensor in it).
    pub(crate) pre: T,
    /// The up platform's force balance projected on this strut's axis, N (the slow
    /// regression's load-cell test).
    pub(crate) bal: T,
}

impl<T: RealField + Copy> RawSample<T> {
    /// All zero.
    pub(crate) fn zero() -> Self {
        let z = T::zero();
        Self { tick: 0, dl: z, f: z, u: z, pre: z, bal: z }
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct ResidualSample<T> {
    /// Centre tick of its fit.
    pub(crate) tick: u64,
    pub(crate) r: T,
    pub(crate) u: T,
    /// The sample's energy term `r^2 / sigma_j^2` (module docs: the fit's variance, the
    /// model tolerance and the scale error), computed once, when the sample enters the
    /// window.
    pub(crate) q: T,
    /// `1 / v_j`, 1/N^2, `v_j` the sensors' and the fit's share of the variance (module
    /// docs): the matched filter's weight and the isolation's centred statistics. The
    /// law's tolerance and the scale error are biases that follow the strut's slow
    /// stretch and force, nearly constant over a window, so they neither correlate with
    /// the dither nor scatter a residual about its mean.
    pub(crate) w: T,
    /// `1 / sigma_j^2` (all of the variance), 1/N^2: the statistics of the residual
    /// itself (energy, passive law).
    pub(crate) we: T,
    /// `l - l0` of the centre sample, m.
    pub(crate) dl: T,
    /// The load cell at the centre sample, N.
    pub(crate) f: T,
    /// The preload acting at the centre sample, N: the slow regression's regressor (a
    /// command, so free of the sensors' errors, unlike the measured spring force).
    pub(crate) pre: T,
    /// The projected force balance at the centre sample, N.
    pub(crate) bal: T,
}

impl<T: RealField + Copy> ResidualSample<T> {
    /// All zero.
    pub(crate) fn zero() -> Self {
        let z = T::zero();
        Self { tick: 0, r: z, u: z, q: z, w: z, we: z, dl: z, f: z, pre: z, bal: z }
    }
}

/// The per-strut constants of the residual's variance (module docs), from the validated
/// parameters: `sigma_f^2`, `(k sigma_l)^2`, `(c sigma_l / dt)^2`, `k c sigma_l^2 / dt`, the
/// model tolerances `dk k`, `dc c` and the scale error `eps`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ResidualNoise<T> {
    pub(crate) var_f: T,
    pub(crate) kk: T,
    pub(crate) cc: T,
    pub(crate) kc: T,
    pub(crate) dk: T,
    pub(crate) dc: T,
    pub(crate) eps: T,
}

impl<T: RealField + Copy> ResidualNoise<T> {
    pub(crate) fn new(sp: &StrutFdiParams<T>, sigma_l: T, sigma_f: T, rate_hz: T, dk: T, dc: T, eps: T) -> Self {
        let (k, cr) = (sp.stiffness_n_m * sigma_l, sp.damping_n_s_m * sigma_l * rate_hz);
        Self { var_f: sigma_f * sigma_f, kk: k * k, cc: cr * cr, kc: k * cr, dk: dk * sp.stiffness_n_m, dc: dc * sp.damping_n_s_m, eps }
    }
}

/// `tick - centre` when within half a fit window, else `None`.
fn offset(tick: u64, centre: u64) -> Option<i8> {
    let d = if tick >= centre { i8::try_from(tick - centre).ok()? } else { -i8::try_from(centre - tick).ok()? };
    (u64::from(d.unsigned_abs()) <= HALF_FIT).then_some(d)
}

/// `sat(u, limit)` as the actuator applies it (NaN gives no force).
pub(crate) fn saturate<T: RealField + Copy>(u: T, limit: T) -> T {
    if u.is_finite() {
        u.max(-limit).min(limit)
    } else if u > T::zero() {
        limit
    } else if u < T::zero() {
        -limit
    } else {
        T::zero()
    }
}

/// The residual at centre tick `centre` (module docs): the least-squares line through
/// the samples held within half a fit window of it (at least [`MIN_FIT_SAMPLES`], the
/// centre's own among them), its energy term and matched weight; `None` without them.
pub(crate) fn residual<T: RealField + Copy>(
    raw: &Ring<RawSample<T>, RAW_LEN>,
    centre: u64,
    sp: &StrutFdiParams<T>,
    rate_hz: T,
    noise: &ResidualNoise<T>,
) -> Option<ResidualSample<T>> {
    let (mut n, mut s1, mut s2, mut sy, mut sty) = (0usize, T::zero(), T::zero(), T::zero(), T::zero());
    let mut at_centre = None;
    for s in raw.newest(RAW_LEN) {
        let Some(d) = offset(s.tick, centre) else { continue };
        let t: T = c(f64::from(d));
        n = n.saturating_add(1);
        s1 += t;
        s2 += t * t;
        sy += s.dl;
        sty += t * s.dl;
        if d == 0 {
            at_centre = Some(*s);
        }
    }
    let centre_sample = at_centre?;
    let s0 = from_usize::<T>(n);
    let det = s0 * s2 - s1 * s1;
    if n < MIN_FIT_SAMPLES || det <= T::zero() {
        return None;
    }
    // Line l(t) = a + b t (t in ticks from the centre): a = l_bar, b / dt = l'_hat.
    let dl_bar = (s2 * sy - s1 * sty) / det;
    let rate = (s0 * sty - s1 * sy) / det * rate_hz;
    let predicted = sp.stiffness_n_m * dl_bar + sp.damping_n_s_m * rate - centre_sample.u;
    let r = centre_sample.f - predicted;
    let two = c::<T>(2.0);
    let var_fit = noise.var_f + (noise.kk * s2 + noise.cc * s0 - two * noise.kc * s1) / det;
    let (mk, mc) = (noise.dk * dl_bar, noise.dc * rate);
    let sf = noise.eps * centre_sample.f;
    let var_energy = var_fit + mk * mk + mc * mc + sf * sf;
    if var_fit <= T::zero() {
        return None;
    }
    let we = T::one() / var_energy;
    let cs = centre_sample;
    Some(ResidualSample {
        tick: centre,
        r,
        u: cs.u,
        q: r * r * we,
        w: T::one() / var_fit,
        we,
        dl: cs.dl,
        f: cs.f,
        pre: cs.pre,
        bal: cs.bal,
    })
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix2, Vector2};

    use super::*;

    fn strut() -> StrutFdiParams<f64> {
        StrutFdiParams {
            stiffness_n_m: 1.0e5,
            damping_n_s_m: 200.0,
            natural_length_m: 0.92,
            stroke_limit_m: 0.01,
            actuator_force_limit_n: 1000.0,
        }
    }

    /// Ticks 0..7 of a linear stretch obeying the law exactly, less the ticks in `lost`.
    fn ring(lost: &[u64], broken: bool) -> Ring<RawSample<f64>, RAW_LEN> {
        let mut ring = Ring::new(RawSample::zero());
        for tick in (0..7u64).filter(|t| !lost.contains(t)) {
            let t = tick as f64 * 1e-3;
            let (dl, rate, u) = (1e-5 + 3e-4 * t, 3e-4, 0.2);
            let f = if broken { 0.0 } else { 1e5 * dl + 200.0 * rate - u };
            ring.push(RawSample { tick, dl, f, u, pre: 0.0, bal: 0.0 });
        }
        ring
    }

    const SIGMA_L: f64 = 1e-7;
    const SIGMA_F: f64 = 0.01;

    fn noise(dk: f64, dc: f64) -> ResidualNoise<f64> {
        ResidualNoise::new(&strut(), SIGMA_L, SIGMA_F, 1000.0, dk, dc, 0.0)
    }

    /// The residual's variance from the fit's weights: `l_bar = sum alpha_j l_j`,
    /// `l'_hat = sum beta_j l_j` by the normal equations solved as a matrix, so
    /// `var r = sigma_f^2 + sigma_l^2 sum (k alpha_j + c beta_j)^2`.
    fn variance_from_weights(offsets: &[f64]) -> f64 {
        let (k, c, dt) = (1e5, 200.0, 1e-3);
        let mut ata = Matrix2::zeros();
        for &t in offsets {
            let row = Vector2::new(1.0, t);
            ata += row * row.transpose();
        }
        let inv = ata.try_inverse().unwrap();
        let mut s = 0.0;
        for &t in offsets {
            let w = inv * Vector2::new(1.0, t);
            s += (k * w[0] + c * w[1] / dt).powi(2);
        }
        SIGMA_F * SIGMA_F + SIGMA_L * SIGMA_L * s
    }

    #[test]
    fn exact_law_gives_zero_with_and_without_gaps() {
        let sp = strut();
        for lost in [&[][..], &[5], &[3, 6], &[2]] {
            let r = residual(&ring(lost, false), 4, &sp, 1000.0, &noise(0.0, 0.0)).unwrap();
            assert!(r.r.abs() < 1e-9, "lost {lost:?}: {}", r.r);
            assert_eq!(r.tick, 4);
            // A fractured strut (load cell 0) with the same motion: r = -(k dl + c l' - u) at the centre.
            let centre_dl = 1e-5 + 3e-4 * 4e-3;
            let expect = -(1e5 * centre_dl + 200.0 * 3e-4 - 0.2);
            let b = residual(&ring(lost, true), 4, &sp, 1000.0, &noise(0.0, 0.0)).unwrap();
            assert!((b.r - expect).abs() < 1e-9, "lost {lost:?}: {} vs {expect}", b.r);
        }
    }

    #[test]
    fn no_residual_without_its_centre_or_three_samples() {
        let sp = strut();
        assert!(residual(&ring(&[4], false), 4, &sp, 1000.0, &noise(0.0, 0.0)).is_none(), "centre lost");
        assert!(residual(&ring(&[2, 3, 5], false), 4, &sp, 1000.0, &noise(0.0, 0.0)).is_none(), "two samples left");
        assert!(residual(&ring(&[3, 5], false), 4, &sp, 1000.0, &noise(0.0, 0.0)).is_some(), "three samples left");
    }

    #[test]
    fn variance_follows_the_fit() {
        let sp = strut();
        let cases: [(&[u64], &[f64]); 4] = [
            (&[], &[-2.0, -1.0, 0.0, 1.0, 2.0]),
            (&[5], &[-2.0, -1.0, 0.0, 2.0]),
            (&[2, 3], &[0.0, 1.0, 2.0]),
            (&[3, 6], &[-2.0, 0.0, 1.0]),
        ];
        for (lost, offsets) in cases {
            let r = residual(&ring(lost, false), 4, &sp, 1000.0, &noise(0.0, 0.0)).unwrap();
            let want = variance_from_weights(offsets);
            assert!((1.0 / r.w / want - 1.0).abs() < 1e-9, "lost {lost:?}: {} vs {want}", 1.0 / r.w);
        }
        // Full window: the module docs' sigma_r^2 = 1e-4 + 2e-5 + 4e-5.
        let full = residual(&ring(&[], false), 4, &sp, 1000.0, &noise(0.0, 0.0)).unwrap();
        assert!((1.0 / full.w - 1.6e-4).abs() < 1e-12);
        // Model tolerance: + (dk k l_bar)^2 + (dc c l')^2 at l_bar = 1.12e-5 m, l' = 3e-4 m/s.
        let tol = residual(&ring(&[], false), 4, &sp, 1000.0, &noise(0.1, 0.1)).unwrap();
        let extra = (0.1 * 1e5 * (1e-5 + 3e-4 * 4e-3f64)).powi(2) + (0.1 * 200.0 * 3e-4f64).powi(2);
        assert!((1.0 / tol.we - 1.6e-4 - extra).abs() < 1e-12, "{} vs {}", 1.0 / tol.we, 1.6e-4 + extra);
        assert!((1.0 / tol.w - 1.6e-4).abs() < 1e-12, "the matched weight leaves the tolerance out");
        assert!((tol.q - tol.r * tol.r * tol.we).abs() < 1e-18, "no scale error: q = r^2 we");
    }

    #[test]
    fn f32_fit_matches_f64() {
        let sp32 = StrutFdiParams::<f32> {
            stiffness_n_m: 1.0e5,
            damping_n_s_m: 200.0,
            natural_length_m: 0.92,
            stroke_limit_m: 0.01,
            actuator_force_limit_n: 1000.0,
        };
        let n32 = ResidualNoise::new(&sp32, 1e-7f32, 0.01, 1000.0, 0.0, 0.0, 0.0);
        let r64 = ring(&[5], true);
        let mut r32 = Ring::<RawSample<f32>, RAW_LEN>::new(RawSample::zero());
        for s in r64.newest(RAW_LEN) {
            r32.push(RawSample { tick: s.tick, dl: s.dl as f32, f: s.f as f32, u: s.u as f32, pre: 0.0, bal: 0.0 });
        }
        let a = residual(&r32, 4, &sp32, 1000.0, &n32).unwrap();
        let b = residual(&r64, 4, &strut(), 1000.0, &noise(0.0, 0.0)).unwrap();
        // f32 keeps 7 digits of the 1.2 N residual and of the variance.
        assert!((f64::from(a.r) - b.r).abs() < 1e-5 * b.r.abs(), "{} vs {}", a.r, b.r);
        assert!((f64::from(a.w) / b.w - 1.0).abs() < 1e-5);
    }
}
