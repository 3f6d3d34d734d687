//! Strut fault detection and isolation (FDI) at the strut-monitor (base) rate, from the
//! strut length encoders and load cells of the [`SensorFrame`] and the strut actuator
//! forces acting at the sample instant.
//!
//! ```text
//!   frame ──> sensor checks ──> line fit (5 samples) ──> residual r ──> energy + matched tests
//!             (NaN, range,       l_bar, l' at the         per strut       over W ticks, debounce D
//!              stale: SENSOR     centre sample                              │
//!              faults)                                                      v
//!                                         Healthy ──detect──> Suspect ──K samples──> Fractured | Stuck
//! ```
//!
//! **Residual.** Strut `i` (axial force, tension positive, N; lengths m; SI throughout)
//! obeys `f = k (l - l0) + c l' - u` inside its stroke, `u` the actuator force
//! (saturated as the actuator saturates it). Each encoder sample `l_j` is kept with its
//! tick. The residual of centre tick `n` uses the samples present among ticks
//! `n - 2 ..= n + 2` (`M = FDI_RATE_FIT_LEN = 5`, spacing `dt = 1 / sample_rate_hz`),
//! at `t_j = tick_j - n`, at least three of them and the centre's own among them (else
//! that tick has no residual); their least-squares line gives the smoothed length and
//! rate at the centre:
//!
//! ```text
//!   S0 = sum 1,  S1 = sum t_j,  S2 = sum t_j^2,  det = S0 S2 - S1^2
//!   l_bar  = (S2 sum l_j - S1 sum t_j l_j) / det
//!   l'_hat = (S0 sum t_j l_j - S1 sum l_j) / (det dt)
//!   r      = f_n - (k (l_bar - l0) + c l'_hat - u_n)          (f_n, u_n: load cell and actuator at the centre)
//! ```
//!
//! With every sample present `S1 = 0`, `S2 = S_tt = M (M^2 - 1) / 12 = 10`: `l_bar` is the
//! mean, `l'_hat = sum t_j l_j / (S_tt dt)`. The residual lags the newest sample by
//! `(M - 1)/2 = 2` ticks; a sample completes the centre two ticks back and, when the frame
//! before it was lost, the one three back (at most two fits per sample), so one lost
//! frame costs one residual, its own. (Why a fit: the plain difference
//! `(l_n - l_n-1)/dt` has a noise of `sqrt(2) sigma_l / dt = 1.4e-4 m/s`, i.e.
//! `c x = 0.028 N`, three load-cell sigmas; the fit's `sigma_l / (dt sqrt(S_tt)) = 3.2e-5 m/s`
//! is `0.0063 N`.) With white encoder noise `sigma_l` and load-cell noise `sigma_f`
//! (`var l_bar = sigma_l^2 S2 / det`, `var l'_hat dt^2 = sigma_l^2 S0 / det`, covariance
//! `-sigma_l^2 S1 / det`), each residual sample has its own variance
//!
//! ```text
//!   s_j^2     = sigma_f^2 + sigma_l^2 (k^2 S2 + (c/dt)^2 S0 - 2 k (c/dt) S1) / det
//!               + (dk k (l_bar - l0))^2 + (dc c l'_hat)^2
//!   sigma_j^2 = s_j^2 + (eps f_n)^2
//!   sigma_r^2 = sigma_f^2 + k^2 sigma_l^2 / M + c^2 sigma_l^2 / (S_tt dt^2)     (all present, exact law)
//! ```
//!
//! Reference (k = 1e5 N/m, c = 200 N s/m, 1e-7 m, 0.01 N, 1 kHz):
//! `sigma_r^2 = 1e-4 + 2e-5 + 4e-5`, `sigma_r = 0.0126 N`; with the sample after the
//! centre lost (`t = -2, -1, 0, 2`) the fit's share grows from 6e-5 to 8.3e-5 N^2. `dk`, `dc`
//! ([`FdiParams::stiffness_tolerance`], [`FdiParams::damping_tolerance`]) are the relative
//! tolerances of the strut's law: a strut whose `k` or `c` is off by them leaves
//! `dk k (l - l0) + dc c l'` in the residual, and counting it as variance keeps a
//! sample's energy term near 1 (at most 2) whatever the motion. A scale-factor error of
//! the load cell (or of the encoder's stroke) leaves `eps f` in the residual, proportional
//! to the strut's force (`eps` = [`FdiParams::scale_error`], a bound on the error), so
//! that a slew's tens of newtons do not read as a fault. `sigma_l` includes the rounding
//! of the float type, `sigma_l^2 + (eps_T l0)^2 / 3` (f32: 6e-8 m at `l0 = 0.92 m`).
//!
//! **Signatures.** Healthy: `r` is noise. Fractured: the load cell reads 0, so
//! `r = u - k (l - l0) - c l'`: as large as the strut's stretch and its actuator force.
//! Stuck: the length is frozen and the load cell reads the constraint force `f*`, so
//! `r = f* - k (l* - l0) + u`. On a quiet platform all of `u`, `l - l0`, `l'` and `f*`
//! are near zero and neither failure is observable; a known dither through the
//! actuators (below) makes `u` nonzero, and then both failures give `r ~ u`.
//!
//! **Detection tests** over the last `W` residuals (whose centres lie within the last
//! `2 W` ticks: older ones no longer count, so after a long gap the tests wait for `W`
//! new residuals), evaluated when a new residual came in, each bounded in false-alarm
//! probability by `exp(-x)` (`x = tail_exponent`):
//!
//! - energy: `E = sum r_j^2 / sigma_j^2`, which for white Gaussian residuals is
//!   chi-square with `W` degrees of freedom, whose tail obeys (Laurent and Massart 2000)
//!   `P(E > W + 2 sqrt(W x) + 2 x) <= exp(-x)`. The overlapping fits correlate
//!   neighbouring residuals (37 % of `sigma_r^2` comes from the fit, shared over 5
//!   samples), raising the variance of `E` by about 1.6; the threshold inflates the
//!   deviation terms by `alpha = correlation_inflation`:
//!   `E_thr = W + alpha (2 sqrt(W x) + 2 x)` (W = 12, x = 30, alpha = 2: 208).
//! - matched filter against the known actuator force centred over the window, weighted
//!   by the sensors' and the fit's variance `v_j` alone (`w_j = 1 / v_j`, `u_w` the
//!   weighted mean of `u`): `z = sum w_j r_j (u_j - u_w) / sqrt(sum w_j (u_j - u_w)^2)`,
//!   standard normal for any known `u`; `P(|z| > sqrt(2 x)) <= exp(-x)`, inflated:
//!   `z_thr = sqrt(2 x alpha)` (11.0). The law's tolerance and the scale error are
//!   biases that follow the strut's slow stretch and force (the preload, a slew), nearly
//!   constant over 12 ms: centring drops them with the preload, the 250 Hz dither stays.
//!   Skipped while `sqrt(sum w_j (u_j - u_w)^2) < 0.1` (nothing known to correlate).
//!
//! A strut whose energy or matched statistic exceeds its threshold on `D`
//! (`debounce_ticks`) consecutive ticks is **detected** (`Suspect`, event
//! `FaultDetected`). The next `K` (`isolation_window_ticks`) fresh samples then decide
//! the kind, **isolated** (event `FaultIsolated`, latched):
//!
//! - `F = sum f^2 / sigma_f^2 < K + 2 sqrt(K x) + 2 x`: the load cell reads zero: **Fractured**;
//! - else `Lv = sum (l - l_mean)^2 / sigma_l^2 < (K-1) + 2 sqrt((K-1) x) + 2 x`: the
//!   length does not move beyond the encoder noise while the strut carries force: **Stuck**;
//! - else inconclusive: if the detection test passes again the strut is cleared
//!   (`FaultCleared`, back to `Healthy`), otherwise another `K` samples are taken.
//!
//! **Dither.** [`FdiParams::dither_command`]: strut `i` of `n` gets
//! `u_i = A sin(2 pi (tick mod P) / P + 2 pi i / n + pi / 4)`, period `P` ticks
//! (`P = 4` at 1 kHz: 250 Hz, above the platform modes (at most 14.4 Hz), away from the
//! attitude loop (0.08 Hz) and the rotor band (99.8 to 100.2 Hz and its harmonics).
//! The `pi / 4` keeps every sample of a `P = 4` dither at `|u| = A / sqrt(2)`. Phases
//! spread over the struts so their wrench on the platform turns rather than adds. The
//! controller adds it to its strut commands; this module is told the applied force.
//!
//! **Sensor faults** are never strut faults: a non-finite reading, `|l - l0|` beyond the
//! stroke plus `length_range_margin_m`, `|f|` beyond `force_range_max_n`, or strut
//! samples not fresh for more than `stale_limit_ticks` put the strut in
//! [`StrutDecision::SensorFault`] (event `SensorFault`); its windows restart, its
//! tests are suspended until a valid sample (event `SensorRecovered`). A frame whose
//! tick is not after the last one is ignored and counted. Nothing here panics.
//!
//! **Gaps.** A tick without a frame costs its sample and the residual centred on it,
//! not the windows (counted in [`FdiTelemetry::gaps`]). The debounce counts consecutive
//! evaluations, so a gap delays a detection by the ticks it has no new residual. The
//! **blind time** is the longest any strut not isolated has gone without a new residual,
//! `(tick - 2) - (centre of its newest residual)` ticks ([`FdiTelemetry::blind_ticks`],
//! its maximum [`FdiTelemetry::max_blind_ticks`]): 0 while every frame arrives, 1 for a
//! tick after one lost frame, at most `G + 2` after `G` frames lost in a row (which
//! cost `G + 1` residuals for `G >= 2`: a sample completes at most two centres), and as
//! long as a strut's sensor fault lasts. Latency bound: without loss, a failure is isolated
//! at most `1 + 1 + 2 + (D - 1) + K = 12` ticks after its onset (first sample, a weak
//! first residual, the lag, the debounce, the isolation samples); each lost frame in
//! that chain adds at most 2 ticks (no evaluation at its own tick nor at the one its
//! residual would have been made) or, in the isolation, 1.
//!
//! **Timing contract.** `applied_force_n` passed with a frame is the actuator force
//! acting when its sensors sampled: with a zero-order hold, the command sent at the
//! previous tick (in a loop that applies the command from the frame's own instant, that
//! command).

#[cfg(test)]
mod footprint;
mod isolation;
mod kinds;
mod params;
mod window;

use nalgebra::RealField;

pub use kinds::{FaultKind, FdiTelemetry, SensorFaultKind, StrutDecision, StrutReport};
pub use params::{DitherParams, FdiParamError, FdiParams, IsolationParams, PreloadParams, StrutFdiParams, chi_square_bound};

use crate::consts::{DITHER_TABLE_TICKS, FDI_MAX_WINDOW, FDI_RATE_FIT_LEN, MAX_STRUTS};
use crate::events::{Event, EventCode, EventLog, NO_STRUT, Severity};
use crate::frame::SensorFrame;
use crate::sensor_ref::{SensorFinding, SensorRef};
use isolation::{Isolation, Outcome, Slow, decide, decide_slow, latch};
use window::{HALF_FIT, RAW_LEN, RawSample, ResidualNoise, ResidualSample, Ring, residual, saturate};

/// Residuals from the one judged as a load cell's spike to the newest: it and the
/// `HALF_FIT` after it, the last fits that hold its sample.
const SPIKE_LAG: usize = FDI_RATE_FIT_LEN / 2 + 1;

pub(crate) fn c<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

pub(crate) fn from_usize<T: RealField + Copy>(n: usize) -> T {
    // Window lengths are at most FDI_MAX_WINDOW, exact in f32.
    nalgebra::convert(n as f64)
}

#[derive(Debug, Clone)]
pub(crate) struct Monitor<T> {
    pub(crate) raw: Ring<RawSample<T>, RAW_LEN>,
    pub(crate) res: Ring<ResidualSample<T>, FDI_MAX_WINDOW>,
    /// The oldest fit centre not yet considered (`None` after a restart).
    pub(crate) next_centre: Option<u64>,
    /// Centre tick of the newest residual (kept across restarts: the blind time).
    pub(crate) last_residual: Option<u64>,
    pub(crate) exceed: u32,
    pub(crate) iso: Isolation<T>,
    pub(crate) report: StrutReport<T>,
    /// The slow regression, while a residual offset is being explained.
    pub(crate) slow: Option<Slow<T>>,
    /// Isolation rounds without a conclusion, kept across clears until `quiet` reaches
    /// the slow window (a noisy sensor trips, clears and trips again).
    pub(crate) inconclusive: u32,
    /// Samples since the last detection or clear without the detection test tripping.
    quiet: u32,
    /// Single-term spikes (one residual term above the energy threshold) and the tick
    /// of the first of them in the current slow window.
    spikes: u32,
    spike_first_tick: u64,
    /// Last load-cell and encoder readings and how many times each repeated exactly.
    last_f: Option<T>,
    last_l: Option<T>,
    flat_f: u32,
    flat_l: u32,
}

impl<T: RealField + Copy> Monitor<T> {
    #[inline(always)]
    fn new() -> Self {
        Self {
            raw: Ring::new(RawSample::zero()),
            res: Ring::new(ResidualSample::zero()),
            next_centre: None,
            last_residual: None,
            exceed: 0,
            iso: Isolation::new(),
            report: StrutReport::default(),
            slow: None,
            inconclusive: 0,
            quiet: 0,
            spikes: 0,
            spike_first_tick: 0,
            last_f: None,
            last_l: None,
            flat_f: 0,
            flat_l: 0,
        }
    }

    /// One monitor per strut slot, written element by element as an array expression
    /// (not `core::array::from_fn`, which assembles the 12 KB array on its own stack
    /// frame and copies it: a stack peak the firmware's construction cannot afford).
    #[inline(always)]
    fn array() -> [Self; MAX_STRUTS] {
        const _: () = assert!(MAX_STRUTS == 8, "Monitor::array lists MAX_STRUTS monitors");
        [Self::new(), Self::new(), Self::new(), Self::new(), Self::new(), Self::new(), Self::new(), Self::new()]
    }

    fn restart_windows(&mut self) {
        self.raw.clear();
        self.res.clear();
        self.next_centre = None;
        self.exceed = 0;
        self.iso = Isolation::new();
        self.slow = None;
    }

    /// Counts exact repeats of the readings (the flatline test).
    fn track_flat(&mut self, l: T, f: T) {
        self.flat_l = if self.last_l == Some(l) { self.flat_l.saturating_add(1) } else { 0 };
        self.flat_f = if self.last_f == Some(f) { self.flat_f.saturating_add(1) } else { 0 };
        self.last_l = Some(l);
        self.last_f = Some(f);
    }

    /// `sum (l - l_mean)^2 / sigma_l^2` over the rate-fit window: how much the strut's
    /// length moves (0 while the window is short or the strut is out of judgement).
    fn motion(&self, sigma_l: T) -> T {
        let n = self.raw.buf.len();
        if n < 3 || self.report.decision != StrutDecision::Healthy || self.sensor_out() {
            return T::zero();
        }
        let first = self.raw.newest(n).next().map_or(T::zero(), |s| s.dl);
        let (mut s1, mut s2) = (T::zero(), T::zero());
        for s in self.raw.newest(n) {
            let x = s.dl - first;
            s1 += x;
            s2 += x * x;
        }
        let scatter = (s2 - s1 * s1 / from_usize::<T>(n)).max(T::zero());
        scatter / (sigma_l * sigma_l)
    }

    /// Whether the strut is out of judgement for a latched sensor finding.
    fn sensor_out(&self) -> bool {
        self.report.sensor_finding.is_some()
    }

    fn latched(&self) -> bool {
        self.report.decision.fault().is_some()
    }
}

/// The strut FDI. See the [module docs](self).
#[derive(Debug, Clone)]
pub struct StrutFdi<T> {
    params: FdiParams<T>,
    noise: [ResidualNoise<T>; MAX_STRUTS],
    sigma_l: [T; MAX_STRUTS],
    monitors: [Monitor<T>; MAX_STRUTS],
    /// The dither commands of one period, `tick mod P` by row, when `P` is at most
    /// [`DITHER_TABLE_TICKS`] (else `None`: computed every tick).
    dither_table: Option<[[T; MAX_STRUTS]; DITHER_TABLE_TICKS]>,
    last_tick: Option<u64>,
    /// Tick of the last fresh strut sample (or of the first frame).
    last_fresh_tick: Option<u64>,
    /// Tick of the first frame (the blind time's origin).
    first_tick: Option<u64>,
    /// Struts whose monitor is off by command (no tests, no decision but `Healthy`).
    inhibited: [bool; MAX_STRUTS],
    telemetry: FdiTelemetry,
}

impl<T: RealField + Copy> StrutFdi<T> {
    /// An FDI for validated `params`, every strut healthy.
    pub fn new(params: &FdiParams<T>) -> Result<Self, FdiParamError> {
        params.validate()?;
        Ok(Self::new_validated(params))
    }

    /// [`StrutFdi::new`] for parameters already validated. Always inlined, so that
    /// the monitors are written straight into the caller's result (out of line, its
    /// frame held a whole copy of them: 12 KB of the firmware's stack).
    #[inline(always)]
    pub(crate) fn new_validated(params: &FdiParams<T>) -> Self {
        Self {
            params: *params,
            noise: core::array::from_fn(|i| {
                let sp = params.struts.get(i).copied().unwrap_or_default();
                let (dk, dc) = (params.stiffness_tolerance, params.damping_tolerance);
                let sigma_l = params.effective_length_sigma_m(i);
                ResidualNoise::new(&sp, sigma_l, params.force_noise_n, params.sample_rate_hz, dk, dc, params.scale_error)
            }),
            sigma_l: core::array::from_fn(|i| params.effective_length_sigma_m(i)),
            monitors: Monitor::array(),
            dither_table: usize::try_from(params.dither.period_ticks)
                .is_ok_and(|p| p <= DITHER_TABLE_TICKS)
                .then(|| core::array::from_fn(|k| params.dither_command(u64::try_from(k).unwrap_or(0)))),
            last_tick: None,
            last_fresh_tick: None,
            first_tick: None,
            inhibited: [false; MAX_STRUTS],
            telemetry: FdiTelemetry::default(),
        }
    }

    /// Clears strut index `i`'s monitor by command: its decision back to `Healthy` (a
    /// latched failure or sensor finding forgotten), its windows and counts restarted.
    /// What the controller built on the latch is its own to undo.
    pub fn reset_strut(&mut self, i: usize) {
        if let Some(m) = self.monitors.get_mut(i) {
            let last = m.last_residual;
            *m = Monitor::new();
            m.last_residual = last;
        }
    }

    /// Turns strut index `i`'s monitor off (`true`: no tests, decision `Healthy`, not in
    /// the blind time) or on again (from a clean start).
    pub fn inhibit_strut(&mut self, i: usize, inhibit: bool) {
        if let Some(x) = self.inhibited.get_mut(i) {
            *x = inhibit;
        }
        self.reset_strut(i);
    }

    /// Clears a sensor finding or sensor fault of strut index `i` by command (its load
    /// cell's or encoder's): back in judgement from a clean start of its windows. A
    /// latched strut failure stays (that is [`Self::reset_strut`]).
    pub fn reset_strut_sensor(&mut self, i: usize) {
        if let Some(m) = self.monitors.get_mut(i) {
            m.report.sensor_finding = None;
            m.report.sensor_fault = None;
            if m.report.decision == StrutDecision::SensorFault {
                m.report.decision = StrutDecision::Healthy;
            }
            m.restart_windows();
            (m.last_f, m.last_l, m.flat_f, m.flat_l) = (None, None, 0, 0);
        }
    }

    /// Whether strut index `i`'s monitor is off by command.
    pub fn is_inhibited(&self, i: usize) -> bool {
        self.inhibited.get(i).copied().unwrap_or(false)
    }

    /// New detection thresholds (a parameter table): the energy and matched-filter
    /// thresholds and the debounce, checked with the rest of the parameters; on a
    /// refusal nothing changes.
    pub fn set_thresholds(&mut self, energy: T, matched: T, debounce_ticks: u32) -> Result<(), FdiParamError> {
        let p = FdiParams { energy_threshold: energy, matched_threshold: matched, debounce_ticks, ..self.params };
        p.validate()?;
        self.params = p;
        Ok(())
    }

    /// The validated parameters this FDI was built with (windows, thresholds, dither).
    pub fn params(&self) -> &FdiParams<T> {
        &self.params
    }

    /// The dither command of `tick` (see [`FdiParams::dither_command`]).
    pub fn dither_command(&self, tick: u64) -> [T; MAX_STRUTS] {
        // The same values as `FdiParams::dither_command` (which depends on `tick mod P`
        // only), looked up: its sines are a few thousand instructions per strut on an
        // FPU without double precision.
        let row = self.dither_table.as_ref().and_then(|t| {
            let k = tick.checked_rem(u64::from(self.params.dither.period_ticks))?;
            t.get(usize::try_from(k).ok()?)
        });
        match row {
            Some(r) => *r,
            None => self.params.dither_command(tick),
        }
    }

    /// The whole excitation of `tick` the controller adds to the strut commands: the
    /// dither ([`Self::dither_command`]) and the preload ([`FdiParams::preload_command`]).
    pub fn excitation_command(&self, tick: u64) -> [T; MAX_STRUTS] {
        let mut u = self.dither_command(tick);
        for (x, p) in u.iter_mut().zip(self.params.preload_command(tick).iter()) {
            *x += *p;
        }
        u
    }

    /// Frame-level counters.
    pub fn telemetry(&self) -> &FdiTelemetry {
        &self.telemetry
    }

    /// The report of strut index `i` (0-based).
    pub fn report(&self, i: usize) -> Option<&StrutReport<T>> {
        self.monitors.get(i).filter(|_| i < usize::from(self.params.n_struts)).map(|m| &m.report)
    }

    /// The decisions, by strut index (`Healthy` beyond `n_struts`).
    pub fn decisions(&self) -> [StrutDecision; MAX_STRUTS] {
        let n = usize::from(self.params.n_struts);
        core::array::from_fn(|i| self.monitors.get(i).filter(|_| i < n).map_or(StrutDecision::Healthy, |m| m.report.decision))
    }

    fn emit<const N: usize>(&mut self, log: &mut EventLog<T, N>, event: Event<T>) {
        if log.push(event).is_some() {
            self.telemetry.events_overwritten = self.telemetry.events_overwritten.saturating_add(1);
        }
    }

    /// One base tick: `frame` and the actuator force acting at its sample instant,
    /// N by strut index (see the module docs' timing contract). Events go to `log`.
    pub fn step<const N: usize>(&mut self, frame: &SensorFrame<T>, applied_force_n: &[T; MAX_STRUTS], log: &mut EventLog<T, N>) {
        let t = &mut self.telemetry;
        t.frames = t.frames.saturating_add(1);
        match self.last_tick {
            Some(last) if frame.tick <= last => {
                t.ticks_out_of_order = t.ticks_out_of_order.saturating_add(1);
                return;
            }
            Some(last) if frame.tick > last.saturating_add(1) => {
                t.gaps = t.gaps.saturating_add(1);
            }
            _ => {}
        }
        self.last_tick = Some(frame.tick);
        let first = *self.first_tick.get_or_insert(frame.tick);
        self.take_frame(frame, applied_force_n, log);
        self.update_blind_time(frame.tick, first);
    }

    /// The longest any strut still judged (not isolated) has gone without a new
    /// residual, ticks, into the telemetry (module docs: blind time).
    fn update_blind_time(&mut self, tick: u64, first: u64) {
        let expected = tick.saturating_sub(HALF_FIT);
        let n = usize::from(self.params.n_struts);
        let mut blind = 0u64;
        let off = self.inhibited;
        for (m, _) in self.monitors.iter().zip(off.iter()).take(n).filter(|(m, off)| !m.latched() && !**off) {
            let last = m.last_residual.unwrap_or(first);
            blind = blind.max(expected.saturating_sub(last));
        }
        let t = &mut self.telemetry;
        t.blind_ticks = blind;
        t.max_blind_ticks = t.max_blind_ticks.max(blind);
    }

    fn take_frame<const N: usize>(&mut self, frame: &SensorFrame<T>, applied_force_n: &[T; MAX_STRUTS], log: &mut EventLog<T, N>) {
        let since = *self.last_fresh_tick.get_or_insert(frame.tick);
        let n = usize::from(self.params.n_struts);
        let counted = frame.n_struts == self.params.n_struts;
        let t = &mut self.telemetry;
        if !counted {
            t.frames_rejected = t.frames_rejected.saturating_add(1);
        }
        if !(frame.struts_fresh && counted) {
            t.stale_ticks = t.stale_ticks.saturating_add(1);
            let stale_for = frame.tick.saturating_sub(since);
            if stale_for > u64::from(self.params.stale_limit_ticks) {
                let v: T = c(stale_for as f64);
                let off = self.inhibited;
                for (i, _) in off.iter().enumerate().take(n).filter(|(_, x)| !**x) {
                    self.sensor_fault(i, frame.tick, SensorFaultKind::Stale, v, log);
                }
            }
            return;
        }
        self.last_fresh_tick = Some(frame.tick);
        self.telemetry.samples = self.telemetry.samples.saturating_add(1);
        // The up platform's force balance: `sum_j n_j f_j` over the load cells (zero for
        // true forces, up to the platform's inertia), for the slow regression.
        let mut balance = [T::zero(); 3];
        for (a, f) in self.params.isolation.axes_up.iter().zip(frame.strut_force_n.iter()).take(n) {
            if f.is_finite() {
                for (b, x) in balance.iter_mut().zip(a.iter()) {
                    *b += *x * *f;
                }
            }
        }
        // The preload part of the applied force: last tick's command (timing contract).
        let preload = self.params.preload_command(frame.tick.saturating_sub(1));
        // How much each healthy strut's length moves (the held-strut test's platform motion).
        let mut motion = [T::zero(); MAX_STRUTS];
        for ((slot, m), s) in motion.iter_mut().zip(self.monitors.iter()).zip(self.sigma_l.iter()).take(n) {
            *slot = m.motion(*s);
        }
        let thr = self.params.isolation.platform_motion_threshold;
        let readings = frame.strut_length_m.iter().zip(frame.strut_force_n.iter()).zip(applied_force_n.iter());
        for (i, ((&l, &f), &u)) in readings.enumerate().take(n) {
            if self.is_inhibited(i) {
                continue;
            }
            let axis = self.params.isolation.axes_up.get(i).copied().unwrap_or([T::zero(); 3]);
            let projected = axis.iter().zip(balance.iter()).fold(T::zero(), |acc, (a, b)| acc + *a * *b);
            let pre = preload.get(i).copied().unwrap_or(T::zero());
            let moving = motion.iter().take(n).enumerate().any(|(j, x)| j != i && *x > thr);
            self.sample(i, frame.tick, [l, f, u, pre], [projected, if moving { T::one() } else { T::zero() }], log);
        }
    }

    fn sensor_fault<const N: usize>(&mut self, i: usize, tick: u64, kind: SensorFaultKind, value: T, log: &mut EventLog<T, N>) {
        let Some(m) = self.monitors.get_mut(i) else { return };
        m.restart_windows();
        if m.report.sensor_fault == Some(kind) {
            return;
        }
        m.report.sensor_fault = Some(kind);
        if !m.latched() {
            m.report.decision = StrutDecision::SensorFault;
        }
        let id = u8::try_from(i.saturating_add(1)).unwrap_or(NO_STRUT);
        let code: T = c(f64::from(kind.code()));
        self.emit(log, Event::new(tick, Severity::Warning, EventCode::SensorFault, id, [code, value]));
    }

    /// A sensor finding on strut index `i`: latched, the strut out of judgement.
    fn sensor_finding(m: &mut Monitor<T>, sensor: SensorRef, finding: SensorFinding, value: T, tick: u64) -> Event<T> {
        m.report.sensor_finding = Some((sensor, finding));
        if !m.latched() {
            m.report.decision = StrutDecision::SensorFault;
        }
        m.restart_windows();
        Event::new(tick, Severity::Warning, EventCode::SensorIsolated, sensor.code(), [c(f64::from(finding.code())), value])
    }

    /// One fresh sample of strut index `i`: `[l, f, u, pre]` (length m, load cell N,
    /// applied actuator force N, its preload part N) and the projected force balance.
    fn sample<const N: usize>(&mut self, i: usize, tick: u64, reading: [T; 4], context: [T; 2], log: &mut EventLog<T, N>) {
        let [l, f, u, pre] = reading;
        // The projected force balance, N, and whether the platform moves (1) or not (0).
        let [balance_n, moving] = context;
        let platform_moves = moving > T::zero();
        let Some(sp) = self.params.struts.get(i).copied() else { return };
        let dl = l - sp.natural_length_m;
        let idx = u8::try_from(i).unwrap_or(u8::MAX);
        let fault = if !l.is_finite() {
            Some((SensorFaultKind::NonFinite, l, SensorRef::Length(idx)))
        } else if !f.is_finite() {
            Some((SensorFaultKind::NonFinite, f, SensorRef::LoadCell(idx)))
        } else if dl.abs() > sp.stroke_limit_m + self.params.length_range_margin_m {
            Some((SensorFaultKind::LengthOutOfRange, dl, SensorRef::Length(idx)))
        } else if f.abs() > self.params.force_range_max_n {
            Some((SensorFaultKind::ForceOutOfRange, f, SensorRef::LoadCell(idx)))
        } else {
            None
        };
        if let Some((kind, v, sensor)) = fault {
            let first = self.monitors.get(i).is_some_and(|m| m.report.sensor_fault != Some(kind));
            self.sensor_fault(i, tick, kind, v, log);
            // A reading of exactly zero out of range is a dead sensor (latched); any other
            // invalid reading is reported once per episode and recovers when valid again.
            // A failed strut's readings are not judged (a fractured one roams its stroke).
            let dead = kind == SensorFaultKind::LengthOutOfRange && l == T::zero();
            if let Some(m) = self.monitors.get_mut(i).filter(|m| first && !m.sensor_out() && !m.latched()) {
                let e = if dead {
                    Self::sensor_finding(m, sensor, SensorFinding::Dead, v, tick)
                } else {
                    Event::new(
                        tick,
                        Severity::Warning,
                        EventCode::SensorIsolated,
                        sensor.code(),
                        [c(f64::from(SensorFinding::Invalid.code())), v],
                    )
                };
                self.emit(log, e);
            }
            return;
        }
        let id = u8::try_from(i.saturating_add(1)).unwrap_or(NO_STRUT);
        let p = &self.params;
        let Some(noise) = self.noise.get(i).copied() else { return };
        let sigma_l = self.sigma_l.get(i).copied().unwrap_or(T::one());
        let Some(m) = self.monitors.get_mut(i) else { return };
        let mut events: [Option<Event<T>>; 3] = [None, None, None];
        if m.report.sensor_fault.take().is_some() {
            if !m.latched() && !m.sensor_out() {
                m.report.decision = StrutDecision::Healthy;
            }
            events[0] = Some(Event::new(tick, Severity::Info, EventCode::SensorRecovered, id, [T::zero(); 2]));
        }
        m.track_flat(l, f);
        let ip = &p.isolation;
        let flat_f = ip.flatline_force_ticks > 0 && m.flat_f >= ip.flatline_force_ticks;
        let flat_l = ip.flatline_length_ticks > 0 && m.flat_l >= ip.flatline_length_ticks;
        if !m.latched() && !m.sensor_out() && (flat_f || flat_l) {
            let (sensor, value) = if flat_f { (SensorRef::LoadCell(idx), f) } else { (SensorRef::Length(idx), l) };
            let finding = if value == T::zero() { SensorFinding::Dead } else { SensorFinding::Frozen };
            events[1] = Some(Self::sensor_finding(m, sensor, finding, value, tick));
        } else if !m.latched() && !m.sensor_out() {
            let u = saturate(u, sp.actuator_force_limit_n);
            m.raw.push(RawSample { tick, dl, f, u, pre, bal: balance_n });
            // The centres this sample completes: `tick - 2`, and `tick - 3` when the
            // frame before was lost (at most two fits per sample).
            let mut newest: [Option<ResidualSample<T>>; 2] = [None, None];
            if let Some(hi) = tick.checked_sub(HALF_FIT) {
                let lo = m.next_centre.unwrap_or(hi).max(hi.saturating_sub(1));
                for (slot, centre) in newest.iter_mut().zip(lo..=hi) {
                    if let Some(r) = residual(&m.raw, centre, &sp, p.sample_rate_hz, &noise) {
                        m.report.residual_n = r.r;
                        m.res.push(r);
                        m.last_residual = Some(centre);
                        *slot = Some(r);
                    }
                }
                m.next_centre = Some(hi.saturating_add(1));
            }
            // The last W residuals, if all lie within the last 2 W ticks; tested only
            // when a new residual came in (the debounce counts fresh tests).
            let w = p.residual_window_ticks;
            let oldest = m.last_residual.unwrap_or(0).saturating_sub(u64::try_from(w.saturating_mul(2)).unwrap_or(u64::MAX));
            let exceed = if newest.iter().any(Option::is_some) {
                // The matched filter correlates the residual with the actuator force
                // centred over the window (weights `w_j`): a residual's slow bias (the
                // law's tolerance times a stretch that follows the slow preload and the
                // controller's commands) does not correlate with the dither. Sums are
                // taken about the newest sample's values (keeps f32 digits).
                let (r0, u0) = m.res.newest(1).next().map_or((T::zero(), T::zero()), |s| (s.r, s.u));
                let (mut e, mut top, mut held) = (T::zero(), T::zero(), 0usize);
                let (mut sw, mut swr, mut swu, mut swru, mut swuu) = (T::zero(), T::zero(), T::zero(), T::zero(), T::zero());
                for s in m.res.newest(w).filter(|s| s.tick >= oldest) {
                    held = held.saturating_add(1);
                    e += s.q;
                    top = top.max(s.q);
                    let (x, v) = (s.r - r0, s.u - u0);
                    sw += s.w;
                    swr += s.w * x;
                    swu += s.w * v;
                    swru += s.w * x * v;
                    swuu += s.w * v * v;
                }
                let (ru, uu) = if sw > T::zero() { (swru - swr * swu / sw, swuu - swu * swu / sw) } else { (T::zero(), T::zero()) };
                let norm = uu.max(T::zero()).sqrt();
                let z = if norm > c::<T>(0.1) { ru / norm } else { T::zero() };
                if held >= w {
                    m.report.energy = e;
                    m.report.matched = z;
                    // Without its largest term: one outlier (a spike) does not make a
                    // fault, and a failure's residual, large on every sample, barely notices.
                    Some(e - top > p.energy_threshold || z.abs() > p.matched_threshold)
                } else {
                    Some(false)
                }
            } else {
                None
            };
            match exceed {
                Some(true) => m.exceed = m.exceed.saturating_add(1),
                Some(false) => m.exceed = 0,
                None => {}
            }
            let tripped = exceed == Some(true);
            // A load cell's spike: one residual term beyond the whole window's threshold,
            // judged once the two residuals after it are in, against a full window that is
            // otherwise quiet (a failure present from the first samples, or since a restart,
            // is large on every sample). An encoder's spike moves every fit that holds the
            // sample (`-(k/M + (c/dt) t/S_tt) s` at offsets `t = -2..2`: four of five terms
            // large), so its window is never otherwise quiet. Counted while the strut is
            // judged, suspect too (a pair of spikes in one window trips the detection).
            let full = m.res.buf.len() >= p.residual_window_ticks;
            let judged = matches!(m.report.decision, StrutDecision::Healthy | StrutDecision::Suspect);
            let back = m.next_centre.and_then(|n| n.checked_sub(HALF_FIT.saturating_add(1)));
            let spike = if full && judged && exceed == Some(false) && ip.spike_count > 0 {
                m.res.newest(SPIKE_LAG).next().filter(|r| Some(r.tick) == back && r.q > p.energy_threshold).copied()
            } else {
                None
            };
            if let Some(s) = spike {
                if m.spikes == 0 || tick.saturating_sub(m.spike_first_tick) > u64::from(ip.slow_window_ticks) {
                    m.spikes = 0;
                    m.spike_first_tick = tick;
                }
                m.spikes = m.spikes.saturating_add(1);
                if m.spikes >= ip.spike_count {
                    events[2] = Some(Self::sensor_finding(m, SensorRef::LoadCell(idx), SensorFinding::Spikes, s.r, tick));
                }
            }
            if exceed.is_some() {
                m.quiet = if tripped { 0 } else { m.quiet.saturating_add(1) };
                if m.quiet >= ip.slow_window_ticks {
                    m.inconclusive = 0;
                }
            }
            events[1] = match m.report.decision {
                StrutDecision::Healthy if m.exceed >= p.debounce_ticks => {
                    m.report.decision = StrutDecision::Suspect;
                    m.report.detected_tick = Some(tick);
                    m.iso = Isolation::seeded(&m.raw);
                    m.slow = None;
                    Some(Event::new(tick, Severity::Warning, EventCode::FaultDetected, id, [m.report.energy, m.report.matched]))
                }
                StrutDecision::Suspect => {
                    let k = p.isolation_window_ticks;
                    let flat =
                        (ip.flatline_force_ticks > 0 && m.flat_f as usize >= k) || (ip.flatline_length_ticks > 0 && m.flat_l as usize >= k);
                    // Every new residual counts, one or two (after a lost frame); a lost
                    // one is left out, not taken as zero.
                    let outcome = match m.slow.as_mut() {
                        Some(slow) => {
                            for res in newest.iter().flatten() {
                                slow.add(res, ip.slow_window_ticks);
                            }
                            decide_slow(slow, p, id)
                        }
                        None => {
                            for res in newest.iter().flatten() {
                                m.iso.add(res);
                            }
                            m.iso.add_length(tick, dl);
                            decide(m, p, sigma_l, id, flat, platform_moves)
                        }
                    };
                    let stat = m.iso.sum_f2 / (p.force_noise_n * p.force_noise_n);
                    match outcome {
                        Outcome::Pending => None,
                        Outcome::Strut(kind, fraction) => Some(latch(m, kind, fraction, stat, tick, id)),
                        Outcome::Sensor(sensor, finding, value) => Some(Self::sensor_finding(m, sensor, finding, value, tick)),
                        Outcome::StartSlow => {
                            m.slow = Some(Slow::new());
                            m.iso = Isolation::new();
                            None
                        }
                        Outcome::Inconclusive => {
                            m.iso = Isolation::seeded(&m.raw);
                            m.slow = None;
                            m.inconclusive = m.inconclusive.saturating_add(1);
                            if m.exceed == 0 {
                                m.report.decision = StrutDecision::Healthy;
                                Some(Event::new(tick, Severity::Info, EventCode::FaultCleared, id, [m.report.energy, T::zero()]))
                            } else {
                                None
                            }
                        }
                    }
                }
                _ => None,
            };
        }
        for e in events.into_iter().flatten() {
            self.emit(log, e);
        }
    }
}

#[cfg(test)]
mod tests {
    /// The FDI across lost frames.
    mod gaps;

    use super::*;
    use crate::consts::EVENT_LOG_CAPACITY;

    fn strut() -> StrutFdiParams<f64> {
        StrutFdiParams {
            stiffness_n_m: 1.0e5,
            damping_n_s_m: 200.0,
            natural_length_m: 0.92,
            stroke_limit_m: 0.01,
            actuator_force_limit_n: 1000.0,
        }
    }

    fn params() -> FdiParams<f64> {
        FdiParams::suggested(6, [strut(); MAX_STRUTS], 1000.0, 1.0e-7, 0.01)
    }

    /// Deterministic standard normals (xorshift + Box-Muller), for the noise.
    pub(super) struct Noise(pub(super) u64);
    impl Noise {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn gauss(&mut self) -> f64 {
            let (a, b) = (self.uniform(), self.uniform());
            (-2.0 * a.ln()).sqrt() * (core::f64::consts::TAU * b).cos()
        }
    }

    /// A frame of struts obeying the law with `dl_i(t)`, plus noise.
    fn frame(tick: u64, dl: impl Fn(usize, f64) -> f64, u: &[f64; MAX_STRUTS], noise: &mut Noise) -> SensorFrame<f64> {
        let t = tick as f64 * 1e-3;
        let mut fr = SensorFrame::<f64> { tick, time_s: t, n_struts: 6, struts_fresh: true, ..SensorFrame::default() };
        for (i, ui) in u.iter().enumerate().take(6) {
            let x = dl(i, t);
            let rate = (dl(i, t + 1e-6) - dl(i, t - 1e-6)) / 2e-6;
            fr.strut_length_m[i] = 0.92 + x + 1e-7 * noise.gauss();
            fr.strut_force_n[i] = 1e5 * x + 200.0 * rate - ui + 0.01 * noise.gauss();
        }
        fr
    }

    #[test]
    fn thresholds_follow_the_noise() {
        let p = params();
        assert_eq!(p.validate(), Ok(()));
        // sigma_r^2 = 1e-4 + 1e10 * 1e-14 / 5 + 4e4 * 1e-14 / (10 * 1e-6) = 1.6e-4 (f64 rounding negligible).
        assert!((p.residual_sigma_n(0) - 1.6e-4f64.sqrt()).abs() < 1e-6, "{}", p.residual_sigma_n(0));
        let w = 12.0f64;
        assert!((p.energy_threshold - (w + 2.0 * (2.0 * (w * 30.0).sqrt() + 60.0))).abs() < 1e-9);
        assert!((p.matched_threshold - 120.0f64.sqrt()).abs() < 1e-12);
        // f32 rounding of a 0.92 m length raises the effective encoder noise.
        let p32 =
            FdiParams::<f32>::suggested(6, [StrutFdiParams { natural_length_m: 0.92, ..Default::default() }; MAX_STRUTS], 1e3, 1e-7, 0.01);
        assert!(p32.effective_length_sigma_m(0) > 1.1e-7);
    }

    #[test]
    fn nominal_noise_gives_no_detection_and_fracture_is_found() {
        let p = FdiParams { dither: DitherParams { amplitude_n: 0.5, period_ticks: 4 }, ..params() };
        let mut fdi = StrutFdi::new(&p).unwrap();
        let mut log = EventLog::<f64, EVENT_LOG_CAPACITY>::new();
        let mut noise = Noise(0x1234_5678);
        let motion = |i: usize, t: f64| 2e-6 * (6.0 * t + i as f64).sin();
        for tick in 0..20_000u64 {
            let u = p.dither_command(tick);
            fdi.step(&frame(tick, motion, &u, &mut noise), &u, &mut log);
        }
        assert!(log.is_empty(), "{:?}", log.iter().next());
        assert_eq!(fdi.decisions(), [StrutDecision::Healthy; MAX_STRUTS]);
        // Strut index 2 fractures at tick 20 000: its load cell reads noise only.
        for tick in 20_000..20_020u64 {
            let u = p.dither_command(tick);
            let mut fr = frame(tick, motion, &u, &mut noise);
            fr.strut_force_n[2] = 0.01 * noise.gauss();
            fdi.step(&fr, &u, &mut log);
        }
        let r = fdi.report(2).unwrap();
        assert_eq!(r.decision, StrutDecision::Fractured);
        assert!(r.isolated_tick.unwrap() < 20_020);
        let codes: [EventCode; 2] = core::array::from_fn(|k| log.iter().nth(k).unwrap().code);
        assert_eq!(codes, [EventCode::FaultDetected, EventCode::FaultIsolated]);
        assert_eq!(log.iter().nth(1).unwrap().values[0], 1.0);
        assert!(log.iter().all(|e| e.strut == 3));
    }

    #[test]
    fn debounce_needs_consecutive_failures() {
        let p = FdiParams { debounce_ticks: 3, ..params() };
        let mut fdi = StrutFdi::new(&p).unwrap();
        let mut log = EventLog::<f64, EVENT_LOG_CAPACITY>::new();
        let mut noise = Noise(7);
        let u = [0.0; MAX_STRUTS];
        for tick in 0..100 {
            fdi.step(&frame(tick, |_, _| 0.0, &u, &mut noise), &u, &mut log);
        }
        // Force the exceed counter to D-1, then a passing test: back to 0, no detection.
        fdi.monitors[0].exceed = 2;
        fdi.step(&frame(100, |_, _| 0.0, &u, &mut noise), &u, &mut log);
        assert_eq!(fdi.monitors[0].exceed, 0);
        assert_eq!(fdi.decisions()[0], StrutDecision::Healthy);
        // A 1 N load-cell offset fails every test: detection exactly D ticks after the
        // energy first exceeds.
        let mut first = None;
        for tick in 101..140 {
            let mut fr = frame(tick, |_, _| 0.0, &u, &mut noise);
            fr.strut_force_n[0] += 1.0;
            fdi.step(&fr, &u, &mut log);
            if first.is_none() && fdi.monitors[0].exceed == 1 {
                first = Some(tick);
            }
        }
        assert_eq!(fdi.report(0).unwrap().detected_tick, Some(first.unwrap() + 2));
    }

    #[test]
    fn sensor_faults_are_not_strut_faults() {
        let p = params();
        let mut fdi = StrutFdi::new(&p).unwrap();
        let mut log = EventLog::<f64, EVENT_LOG_CAPACITY>::new();
        let mut noise = Noise(99);
        let u = [0.0; MAX_STRUTS];
        let mut tick = 0;
        let mut run = |fdi: &mut StrutFdi<f64>, log: &mut EventLog<f64, EVENT_LOG_CAPACITY>, edit: &dyn Fn(&mut SensorFrame<f64>)| {
            let mut fr = frame(tick, |_, _| 0.0, &u, &mut noise);
            edit(&mut fr);
            fdi.step(&fr, &u, log);
            tick += 1;
        };
        for _ in 0..20 {
            run(&mut fdi, &mut log, &|_| {});
        }
        // One frame, four kinds of bad reading (a sensor fault lasts as long as its reading).
        run(&mut fdi, &mut log, &|fr| {
            fr.strut_length_m[0] = f64::NAN;
            fr.strut_force_n[1] = f64::INFINITY;
            fr.strut_length_m[2] = 0.92 + 0.05;
            fr.strut_force_n[3] = 1e9;
        });
        let d = fdi.decisions();
        assert_eq!(&d[..4], &[StrutDecision::SensorFault; 4]);
        assert_eq!(&d[4..6], &[StrutDecision::Healthy; 2]);
        let faults = || log.iter().filter(|e| e.code == EventCode::SensorFault);
        let kinds: [f64; 4] = core::array::from_fn(|k| faults().nth(k).unwrap().values[0]);
        assert_eq!(kinds, [1.0, 1.0, 2.0, 3.0]);
        // Each invalid reading is also reported once as that sensor's finding (Invalid).
        let invalid = f64::from(SensorFinding::Invalid.code());
        let isolated: [(u8, f64); 4] = core::array::from_fn(|k| {
            let e = log.iter().filter(|e| e.code == EventCode::SensorIsolated).nth(k).unwrap();
            (e.strut, e.values[0])
        });
        let sensors = [SensorRef::Length(0), SensorRef::LoadCell(1), SensorRef::Length(2), SensorRef::LoadCell(3)];
        assert_eq!(isolated, core::array::from_fn(|k| (sensors[k].code(), invalid)));
        assert_eq!(log.iter().count(), 8);
        // Good readings again: recovered, monitoring restarts.
        run(&mut fdi, &mut log, &|_| {});
        assert_eq!(fdi.decisions(), [StrutDecision::Healthy; MAX_STRUTS]);
        assert_eq!(log.iter().filter(|e| e.code == EventCode::SensorRecovered).count(), 4);
        // Stale: no fresh sample for more than 5 ticks.
        for _ in 0..7 {
            run(&mut fdi, &mut log, &|fr| fr.struts_fresh = false);
        }
        assert_eq!(&fdi.decisions()[..6], &[StrutDecision::SensorFault; 6]);
        assert_eq!(fdi.report(5).unwrap().sensor_fault, Some(SensorFaultKind::Stale));
        assert_eq!(log.iter().filter(|e| e.values[0] == 4.0).count(), 6);
        // Out-of-order and repeated ticks are ignored and counted.
        let before = fdi.telemetry().ticks_out_of_order;
        let fr = frame(3, |_, _| 0.0, &u, &mut noise);
        fdi.step(&fr, &u, &mut log);
        assert_eq!(fdi.telemetry().ticks_out_of_order, before + 1);
    }

    #[test]
    fn stuck_is_told_from_fractured() {
        let mut p = FdiParams { dither: DitherParams { amplitude_n: 0.5, period_ticks: 4 }, ..params() };
        // The rotors' line: 0.7 rad per tick at 1 kHz.
        p.isolation.rotor_line_hz = 1000.0 * 0.7 / core::f64::consts::TAU;
        let mut fdi = StrutFdi::new(&p).unwrap();
        let mut log = EventLog::<f64, EVENT_LOG_CAPACITY>::new();
        let mut noise = Noise(5);
        for tick in 0..100u64 {
            let u = p.dither_command(tick);
            fdi.step(&frame(tick, |_, _| 0.0, &u, &mut noise), &u, &mut log);
        }
        // Strut index 4 stuck: length frozen, load cell carries a 0.3 N constraint force
        // at the rotors' line that does not follow its own actuator.
        for tick in 100..120u64 {
            let u = p.dither_command(tick);
            let mut fr = frame(tick, |_, _| 0.0, &u, &mut noise);
            fr.strut_force_n[4] = 0.3 * (tick as f64 * 0.7).sin() + 0.01 * noise.gauss();
            fdi.step(&fr, &u, &mut log);
        }
        assert_eq!(fdi.report(4).unwrap().decision, StrutDecision::Stuck);
        assert_eq!(fdi.decisions().iter().filter(|d| **d != StrutDecision::Healthy).count(), 1);
    }

    #[test]
    fn dither_is_exact_and_bounded() {
        let p = FdiParams::<f32> {
            dither: DitherParams { amplitude_n: 0.5, period_ticks: 4 },
            ..FdiParams::suggested(6, [StrutFdiParams::default(); MAX_STRUTS], 1e3, 1e-7, 0.01)
        };
        let a = p.dither_command(1);
        let b = p.dither_command(1 + 4 * 1_000_000_000);
        assert_eq!(a, b);
        assert!(a.iter().all(|x| x.abs() <= 0.5));
        assert!(a[0].abs() > 0.3 && a[6] == 0.0 && a[7] == 0.0);
        assert_eq!(params().dither_command(3), [0.0; MAX_STRUTS]);
    }

    #[test]
    fn refusals() {
        let good = params();
        let mut p = good;
        p.n_struts = 5;
        assert_eq!(p.validate(), Err(FdiParamError::StrutCount));
        let mut p = good;
        p.struts[3].stiffness_n_m = f64::NAN;
        assert_eq!(p.validate(), Err(FdiParamError::BadStrut { strut: 3, name: "stiffness_n_m" }));
        let mut p = good;
        p.residual_window_ticks = FDI_MAX_WINDOW + 1;
        assert_eq!(p.validate(), Err(FdiParamError::OutOfRange { name: "residual_window_ticks" }));
        let mut p = good;
        p.dither.amplitude_n = 2000.0;
        assert_eq!(p.validate(), Err(FdiParamError::DitherAboveActuatorLimit));
        let mut p = good;
        p.force_noise_n = 0.0;
        assert_eq!(p.validate(), Err(FdiParamError::NotPositive { name: "force_noise_n" }));
        let mut p = good;
        p.stiffness_tolerance = 1.0;
        assert_eq!(p.validate(), Err(FdiParamError::OutOfRange { name: "stiffness_tolerance" }));
        let mut p = good;
        p.damping_tolerance = -0.1;
        assert_eq!(p.validate(), Err(FdiParamError::Negative { name: "damping_tolerance" }));
        let mut p = good;
        p.dither.period_ticks = 2;
        assert_eq!(p.validate(), Err(FdiParamError::OutOfRange { name: "dither.period_ticks" }));
    }
}
