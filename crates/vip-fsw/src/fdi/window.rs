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

    /// Values held.
    pub(crate) fn len(&self) -> usize {
        self.buf.len()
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

#[derive(Debug, Clone, Copy)]
pub(crate) struct RawSample<T> {
    /// `l - l0`, m.
    pub(crate) dl: T,
    pub(crate) f: T,
    pub(crate) u: T,
    /// The preload part of `u`, N (exact: the command, no sensor in it).
    pub(crate) pre: T,
}

#[derive(Debug, Clone, Copy)]
pub(crate) struct ResidualSample<T> {
    pub(crate) r: T,
    pub(crate) u: T,
    /// The sample's energy term `r^2 / sigma_j^2`, `sigma_j^2 = sigma_r^2 + (eps f_c)^2`
    /// with `f_c` the load cell at the centre sample (computed once, when the sample
    /// enters the window).
    pub(crate) q: T,
    /// The load cell at the centre sample, N.
    pub(crate) f: T,
    /// The preload acting at the centre sample, N: the slow regression's regressor (a
    /// command, so free of the sensors' errors, unlike the measured spring force).
    pub(crate) pre: T,
}

impl<T: RealField + Copy> ResidualSample<T> {
    /// All zero.
    pub(crate) fn zero() -> Self {
        let z = T::zero();
        Self { r: z, u: z, q: z, f: z, pre: z }
    }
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

/// The residual at the centre of the fit window (module docs), not yet normalised, and
/// the load cell's reading at that centre sample, N.
pub(crate) fn residual<T: RealField + Copy>(
    raw: &Ring<RawSample<T>, FDI_RATE_FIT_LEN>,
    sp: &StrutFdiParams<T>,
    rate_hz: T,
) -> (ResidualSample<T>, T) {
    let m = from_usize::<T>(FDI_RATE_FIT_LEN);
    let half = from_usize::<T>(FDI_RATE_FIT_LEN.saturating_sub(1)) / c(2.0);
    let stt = m * (m * m - T::one()) / c(12.0);
    let (mut sum, mut sum_t) = (T::zero(), T::zero());
    let mut centre = None;
    for (j, s) in raw.newest(FDI_RATE_FIT_LEN).enumerate() {
        let tj = from_usize::<T>(j) - half;
        sum += s.dl;
        sum_t += tj * s.dl;
        if j == FDI_RATE_FIT_LEN / 2 {
            centre = Some(*s);
        }
    }
    let Some(centre) = centre else { return (ResidualSample::zero(), T::zero()) };
    let dl_bar = sum / m;
    let rate = sum_t * rate_hz / stt;
    let predicted = sp.stiffness_n_m * dl_bar + sp.damping_n_s_m * rate - centre.u;
    (ResidualSample { r: centre.f - predicted, u: centre.u, q: T::zero(), f: centre.f, pre: centre.pre }, centre.f)
}
