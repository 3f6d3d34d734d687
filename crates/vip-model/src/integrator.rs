//! Fixed-step explicit integrators.
//!
//! Classical fourth-order Runge-Kutta:
//! `x+ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)`, with stage times `t, t + h/2, t + h/2, t + h`.
//! Generic over the state, so the closed-loop simulation can integrate extra states
//! (gimbals) together with the bodies. Allocation-free: stages live on the stack.

use crate::state::{PlantRate, PlantState};

/// A state an explicit integrator can advance.
pub trait OdeState: Copy {
    /// Its time derivative.
    type Rate: Copy;
    /// `x + h r`.
    fn advanced(&self, r: &Self::Rate, h: f64) -> Self;
    /// `a + w b`.
    fn rate_plus_scaled(a: &Self::Rate, b: &Self::Rate, w: f64) -> Self::Rate;
}

impl OdeState for PlantState {
    type Rate = PlantRate;
    fn advanced(&self, r: &PlantRate, h: f64) -> Self {
        PlantState::advanced(self, r, h)
    }
    fn rate_plus_scaled(a: &PlantRate, b: &PlantRate, w: f64) -> PlantRate {
        a.plus_scaled(b, w)
    }
}

/// No extra state (a plant integrated alone).
impl OdeState for () {
    type Rate = ();
    #[inline]
    fn advanced(&self, _: &(), _: f64) -> Self {}
    #[inline]
    fn rate_plus_scaled(_: &(), _: &(), _: f64) {}
}

/// One RK4 step of `x' = f(t, x)` from `(t, x)` over `h`. `f` may fail; the first
/// failure is returned.
pub fn rk4<S: OdeState, E>(x: &S, t: f64, h: f64, mut f: impl FnMut(f64, &S) -> Result<S::Rate, E>) -> Result<S, E> {
    let k1 = f(t, x)?;
    let k2 = f(t + 0.5 * h, &x.advanced(&k1, 0.5 * h))?;
    let k3 = f(t + 0.5 * h, &x.advanced(&k2, 0.5 * h))?;
    let k4 = f(t + h, &x.advanced(&k3, h))?;
    let sum = S::rate_plus_scaled(&S::rate_plus_scaled(&S::rate_plus_scaled(&k1, &k2, 2.0), &k3, 2.0), &k4, 1.0);
    Ok(x.advanced(&sum, h / 6.0))
}

/// [`rk4`] for a derivative that writes into its last argument: the same stages and
/// the same sums, without moving each stage's rate out of a `Result` (a copy of the
/// whole rate per stage). `k` is the storage of the four stages; its initial values
/// are never read.
#[inline]
pub fn rk4_into<S: OdeState, E>(
    x: &S,
    t: f64,
    h: f64,
    k: &mut [S::Rate; 4],
    mut f: impl FnMut(f64, &S, &mut S::Rate) -> Result<(), E>,
) -> Result<S, E> {
    let [k1, k2, k3, k4] = k;
    f(t, x, k1)?;
    f(t + 0.5 * h, &x.advanced(k1, 0.5 * h), k2)?;
    f(t + 0.5 * h, &x.advanced(k2, 0.5 * h), k3)?;
    f(t + h, &x.advanced(k3, h), k4)?;
    let sum = S::rate_plus_scaled(&S::rate_plus_scaled(&S::rate_plus_scaled(k1, k2, 2.0), k3, 2.0), k4, 1.0);
    Ok(x.advanced(&sum, h / 6.0))
}
