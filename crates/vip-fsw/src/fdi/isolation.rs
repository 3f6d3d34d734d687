//! Isolation: after a detection, the next `K` fresh samples decide the failure kind
//! (tests in the [parent module](super)).

use nalgebra::RealField;

use super::kinds::{FaultKind, StrutDecision};
use super::params::FdiParams;
use super::{Monitor, c, from_usize};
use crate::events::{Event, EventCode, Severity};

/// Isolation accumulators over `K` fresh samples.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Isolation<T> {
    pub(crate) n: usize,
    pub(crate) sum_f2: T,
    /// Lengths relative to the first sample (keeps f32 digits).
    pub(crate) ref_dl: T,
    pub(crate) sum_x: T,
    pub(crate) sum_x2: T,
}

impl<T: RealField + Copy> Isolation<T> {
    pub(crate) fn new() -> Self {
        let z = T::zero();
        Self { n: 0, sum_f2: z, ref_dl: z, sum_x: z, sum_x2: z }
    }

    pub(crate) fn add(&mut self, dl: T, f: T) {
        if self.n == 0 {
            self.ref_dl = dl;
        }
        let x = dl - self.ref_dl;
        self.sum_f2 += f * f;
        self.sum_x += x;
        self.sum_x2 += x * x;
        self.n = self.n.saturating_add(1);
    }

    /// `sum (l - l_mean)^2`.
    pub(crate) fn length_scatter(&self) -> T {
        let n = from_usize::<T>(self.n.max(1));
        (self.sum_x2 - self.sum_x * self.sum_x / n).max(T::zero())
    }
}

/// The isolation decision once `K` samples are in (module docs).
pub(crate) fn isolate<T: RealField + Copy>(m: &mut Monitor<T>, p: &FdiParams<T>, sigma_l: T, tick: u64, id: u8) -> Option<Event<T>> {
    if m.iso.n < p.isolation_window_ticks {
        return None;
    }
    let force_stat = m.iso.sum_f2 / (p.force_noise_n * p.force_noise_n);
    let length_stat = m.iso.length_scatter() / (sigma_l * sigma_l);
    let kind = if force_stat < p.zero_force_threshold {
        Some(FaultKind::Fractured)
    } else if length_stat < p.frozen_length_threshold {
        Some(FaultKind::Stuck)
    } else {
        None
    };
    m.iso = Isolation::new();
    match kind {
        Some(k) => {
            m.report.decision = if k == FaultKind::Fractured { StrutDecision::Fractured } else { StrutDecision::Stuck };
            m.report.isolated_tick = Some(tick);
            Some(Event::new(tick, Severity::Critical, EventCode::FaultIsolated, id, [c(f64::from(k.code())), force_stat]))
        }
        None if m.exceed == 0 => {
            m.report.decision = StrutDecision::Healthy;
            Some(Event::new(tick, Severity::Info, EventCode::FaultCleared, id, [m.report.energy, T::zero()]))
        }
        None => None,
    }
}
