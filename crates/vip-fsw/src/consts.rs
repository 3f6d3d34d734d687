//! Capacities, rates and fixed tolerances of the flight software, in one place.
//!
//! Every fixed-size array of the crate is sized by these constants, so the onboard
//! build knows its memory at compile time. Tunable design values (bandwidth, damping,
//! steering parameters, filter time constant) are not here: they are [`FswParams`]
//! fields, set by the host from the configuration.
//!
//! [`FswParams`]: crate::params::FswParams

/// Most struts a platform may have (the redundant eight-strut platform). Frames and
/// commands carry this many slots; `n_struts` says how many are in use.
pub const MAX_STRUTS: usize = 8;
/// Fewest struts a platform may have (six hold the up platform's six degrees of freedom).
pub const MIN_STRUTS: usize = 6;
/// Number of control moment gyros in the cluster.
pub const NUM_CMGS: usize = 4;
/// Capacity of the event log, events: the default `LOG` of
/// [`FaultAwareController`](crate::fault_aware::FaultAwareController) and `N` of
/// [`EventLog`](crate::events::EventLog), the one value the firmware and the host use
/// (a full log overwrites its oldest event and counts it, never a panic).
///
/// Why 16, two telemetry messages' worth: the caller drains the log every base tick,
/// the host into one telemetry message of at most `vip_msgs::EVENT_CAPACITY` = 8
/// entries. A tick logs at most `2 n + 4` events on `n` struts: one FDI event per strut
/// (a strut's sample yields at most one), one `AxisLost` per strut whose fracture is
/// confirmed that tick and leaves a mechanism, one `ModeChange`, and up to three of the
/// estimator (a gyro and a star refusal, a status change). That is 16 on the six-strut
/// reference platform: its worst tick fits, and what one message cannot carry waits for
/// the next. Only most of eight struts confirmed fractured in one tick (up to 20) would
/// overwrite events, counted. RAM decides against more: an entry is 24 bytes in
/// `f32`, and each one costs three times that in the firmware's stack high-water (the
/// controller and two temporaries while it is built). With 32 entries `firmware/run`
/// measured 13 888 bytes of stack, beyond the 10 % margin of `firmware/budget.toml`;
/// with 16, 12 736 bytes, and static RAM plus stack stay under the 16 KiB aim.
pub const EVENT_LOG_CAPACITY: usize = 16;

/// Events of one code (not critical) the fault-aware controller's log takes per
/// [`EVENT_THROTTLE_WINDOW_TICKS`]; the rest are suppressed and counted
/// ([`EventLog::with_throttle`](crate::events::EventLog::with_throttle)). Eight: one for
/// each strut of the largest platform (a stale strut bus raises one `SensorFault` per
/// strut in the same tick), so no single real event is suppressed, while an event
/// flapping every tick takes 8 of the 1 000 entries a second it would otherwise take.
pub const EVENT_THROTTLE_LIMIT: u16 = 8;
/// The throttle's window, base ticks (1 s at 1 kHz).
pub const EVENT_THROTTLE_WINDOW_TICKS: u32 = 1000;

/// Commands the fault-aware controller queues (time-tagged or due at the next step);
/// a command submitted to a full queue is refused (`Reject::QueueFull`). Eight hold a
/// parameter-table load (begin, the writes, commit) with room to spare.
pub const COMMAND_QUEUE_CAPACITY: usize = 8;

/// Tolerance on the norm of a star-tracker quaternion: a sample with `|‖q‖ - 1|`
/// above this is rejected as corrupt (a healthy sample is unit to rounding; f32
/// rounding is about 1e-7).
pub const QUATERNION_NORM_TOLERANCE: f64 = 1.0e-3;
/// Tolerance on unit vectors and orthogonality in [`FswParams::validate`]
/// (gimbal and spin axes as written in a configuration with six decimals).
///
/// [`FswParams::validate`]: crate::params::FswParams::validate
pub const AXIS_TOLERANCE: f64 = 1.0e-3;
/// Relative tolerance for "the attitude rate divides the base rate": `|r - round(r)|`
/// must be below this times `r`, with `r = base_rate_hz / rate_hz`.
pub const RATE_DIVISION_TOLERANCE: f64 = 1.0e-6;
/// Largest gap in the tick sequence the estimator propagates across, in base ticks.
/// A longer gap (a lost link) is not bridged by integrating a stale rate: there is no
/// estimate until the next star-tracker sample re-anchors it.
pub const MAX_PROPAGATION_GAP_TICKS: u64 = 100;
/// Half angle (the norm of the vector part) past which the estimator's increment
/// quaternion is folded into its anchor between star-tracker samples, rad. Small enough
/// that the increment keeps f32 digits, large enough that folds (one rounding each) are
/// rare: 0.005 is 0.57 deg of rotation.
pub const ANCHOR_FOLD_HALF_ANGLE: f64 = 0.005;
/// Relative pivot threshold of the 3x3 solve in the steering law: the system
/// `(A A^T + lambda I) y = b` is refused when its determinant is below this times the
/// cube of its largest diagonal entry (not invertible to working precision). 1e-6 is
/// about ten times the f32 rounding of that ratio and far below its value whenever the
/// singularity-robust term is on (`lambda0 / |A A^T|`, about 1e-2 for `lambda0 = 0.01`).
pub const SOLVE_RELATIVE_DET_MIN: f64 = 1.0e-6;
/// Suggested complementary-filter time constant, s, for the reference sensors (star
/// tracker 5 arcsec at 10 Hz, gyro 1e-6 rad/s/sqrt(Hz)): where the two error sources
/// balance, see [`estimator`](crate::estimator). The host may choose otherwise.
pub const SUGGESTED_ESTIMATOR_TIME_CONSTANT_S: f64 = 5.0;

/// The gyro-bias loop of the estimator is this many times slower than its attitude
/// correction: `tau_b = ESTIMATOR_BIAS_TIME_FACTOR tau` (so the star tracker's noise
/// reaches the bias estimate only through a narrow band; see `estimator.rs`).
pub const ESTIMATOR_BIAS_TIME_FACTOR: f64 = 20.0;
/// Suggested star-tracker innovation gate, innovation sigmas: a Gaussian innovation
/// passes it but for the chi-square (3 degrees of freedom) tail `P(chi2_3 > 36)` =
/// 7.6e-8 per sample, while a misidentified star (60 arcsec, twelve cross-boresight
/// sigmas of a 5 arcsec tracker) is refused.
pub const SUGGESTED_STAR_GATE_SIGMAS: f64 = 6.0;
/// Star-tracker samples refused in a row, each consistent with the last, after which
/// the estimator re-anchors to the tracker (see [`estimator`](crate::estimator)): 1 s at
/// 10 Hz. Independent outliers (1e-4 per sample in the tracker model, 2e-2 in a `spikes`
/// fault) make such a run with probability below `(2e-2)^10 = 1e-17`, and their random
/// directions would not be mutually consistent anyway.
pub const STAR_GATE_RELEASE_SAMPLES: u32 = 10;
/// Suggested singularity-robust weight at a singularity, `lambda0`.
pub const SUGGESTED_SR_LAMBDA0: f64 = 0.01;
/// Suggested decay of the singularity-robust weight with `det(A A^T)`, `mu`.
pub const SUGGESTED_SR_MU: f64 = 10.0;

/// Longest window of the strut FDI's tests, base ticks (the residual window, the
/// isolation window, the held-strut fit and the debounce count must fit it). Sizes the
/// per-strut history, which the firmware keeps on its stack.
pub const FDI_MAX_WINDOW: usize = 16;
/// Samples of the strut FDI's local line fit to the length encoder (the smoothed
/// length and its rate at the centre sample; odd, so there is a centre sample). Five
/// cut the rate noise of a plain difference by `sqrt(2) / sqrt(1 / 10) = 4.5` at a
/// delay of two ticks (see [`fdi`](crate::fdi)).
pub const FDI_RATE_FIT_LEN: usize = 5;

/// Dither periods up to this many ticks are tabulated by the strut monitor (one row of
/// strut commands per tick of the period) instead of evaluating sines every tick.
pub const DITHER_TABLE_TICKS: usize = 4;
/// Suggested tail exponent `x` of the FDI thresholds: each test's false-alarm
/// probability under Gaussian noise is bounded by `exp(-x)` (`exp(-30) = 9.4e-14`, so
/// 8 struts tested at 1 kHz for an hour expect 3e-6 false alarms).
pub const FDI_SUGGESTED_TAIL_EXPONENT: f64 = 30.0;

/// Probability, under white residual noise, that one isolation round's held-strut
/// signature passes either of its two tests (each at this level): what a noisy load
/// cell on a quiet platform risks of being taken for a stuck strut per round.
pub const FDI_HELD_TAIL_PROBABILITY: f64 = 1.0e-4;
/// Suggested inflation of the residual thresholds' deviation terms for the correlation
/// the overlapping line fits put between successive residuals (computed 1.6, see
/// [`fdi`](crate::fdi)).
pub const FDI_SUGGESTED_CORRELATION_INFLATION: f64 = 2.0;
