//! A link's timing figures: the round trips (publish of a frame to its command in),
//! ticks per second and, in real time, deadline misses and release jitter. Typed, with
//! serde on both sides: [`TimingFigures`] is `sil.json`'s `timing` and `summary.json`'s
//! `realtime`.
//!
//! Percentiles are nearest-rank on the sorted sample: the value at index
//! `round(q (n - 1))`, so the median of an even count is the upper middle one and the
//! maximum is exact. One function, [`percentiles_us`], for the SIL run and the benchmark.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// Upper edges of the release-jitter histogram's bins, us (the last bin is open).
pub const JITTER_BINS_US: [u64; 10] = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000];

/// Median, 99th percentile and maximum of a sample, us.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Percentiles {
    /// Median, us.
    pub median: f64,
    /// 99th percentile, us.
    pub p99: f64,
    /// Maximum, us.
    pub max: f64,
}

/// The percentiles of the durations `ns` (ns, sorted in place), in us; `None` if empty.
pub fn percentiles_us(ns: &mut [u64]) -> Option<Percentiles> {
    if ns.is_empty() {
        return None;
    }
    ns.sort_unstable();
    let last = ns.len() - 1;
    let at = |q: f64| ns.get((last as f64 * q).round() as usize).map_or(f64::NAN, |&x| x as f64 / 1e3);
    Some(Percentiles { median: at(0.5), p99: at(0.99), max: at(1.0) })
}

// The serialized types list their fields alphabetically: the order the JSON had when it
// was built as a (sorted) `serde_json` map, kept so that the files read the same.

/// Round trips as the JSON reports them, us to the ns (`null`: none measured).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RoundTripUs {
    /// Maximum, us.
    pub max: Option<f64>,
    /// Median, us.
    pub median: Option<f64>,
    /// 99th percentile, us.
    pub p99: Option<f64>,
}

impl From<Option<Percentiles>> for RoundTripUs {
    fn from(p: Option<Percentiles>) -> Self {
        let ns = |x: f64| Some((x * 1000.0).round() / 1000.0).filter(|x| x.is_finite());
        match p {
            Some(p) => Self { max: ns(p.max), median: ns(p.median), p99: ns(p.p99) },
            None => Self::default(),
        }
    }
}

/// One bin of the release-jitter histogram.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JitterBin {
    /// Upper edge, us (`None`: the open last bin).
    pub below_us: Option<u64>,
    /// Ticks released with a jitter in this bin.
    pub count: u64,
}

/// What only a real-time run has: the pacing, its misses and the release jitter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PacedFigures {
    /// Ticks whose reply missed its deadline (the last command was held).
    pub deadline_misses: u64,
    /// Deadline after each release, us.
    pub deadline_us: f64,
    /// Replies that came after their deadline.
    pub late_replies: u64,
    /// Release period (one base tick), us.
    pub period_us: f64,
    /// Release jitter (publish time minus release time) per bin of [`JITTER_BINS_US`].
    pub release_jitter_histogram: Vec<JitterBin>,
    /// Largest release jitter, us.
    pub release_jitter_max_us: f64,
}

/// A run's timing over the link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimingFigures {
    /// Real time only (flattened: its keys come first, as alphabetically).
    #[serde(flatten)]
    pub paced: Option<PacedFigures>,
    /// Round trips answered in time.
    pub round_trip_us: RoundTripUs,
    /// Ticks exchanged (answered in time, plus deadline misses).
    pub ticks: u64,
    /// Ticks per wall second (0 if no time passed).
    pub ticks_per_s: f64,
    /// Wall time from the first frame out to the last reply in, s.
    pub wall_time_s: f64,
}

/// What the plant's side of a link measures while it runs.
#[derive(Debug, Default)]
pub struct TimingLog {
    /// Round trips answered in time, ns (publish to reply).
    pub rtt_ns: Vec<u64>,
    /// Real time: ticks whose reply missed the deadline.
    pub deadline_misses: u64,
    /// Real time: replies that came after their deadline.
    pub late_replies: u64,
    /// Real time: release jitter per bin of [`JITTER_BINS_US`].
    pub jitter_hist: [u64; JITTER_BINS_US.len() + 1],
    /// Largest release jitter, ns.
    pub jitter_max_ns: u64,
    /// First frame published.
    pub first: Option<Instant>,
    /// Last reply in.
    pub last: Option<Instant>,
}

impl TimingLog {
    /// Room for `n` round trips.
    pub fn with_capacity(n: usize) -> Self {
        Self { rtt_ns: Vec::with_capacity(n), ..Self::default() }
    }

    /// A frame released `jitter` after its release time.
    pub fn released(&mut self, jitter: Duration) {
        let ns = jitter.as_nanos() as u64;
        let bin = JITTER_BINS_US.iter().position(|&e| ns < e * 1000).unwrap_or(JITTER_BINS_US.len());
        self.jitter_hist[bin] += 1;
        self.jitter_max_ns = self.jitter_max_ns.max(ns);
    }

    /// Wall time from the first frame to the last reply, s.
    pub fn wall_s(&self) -> f64 {
        match (self.first, self.last) {
            (Some(a), Some(b)) => (b - a).as_secs_f64(),
            _ => 0.0,
        }
    }

    /// The figures; `paced`: the release period and deadline of a real-time run.
    pub fn figures(&self, paced: Option<(Duration, Duration)>) -> TimingFigures {
        let mut rtt = self.rtt_ns.clone();
        let ticks = rtt.len() as u64 + self.deadline_misses;
        let wall = self.wall_s();
        let paced = paced.map(|(period, deadline)| PacedFigures {
            deadline_misses: self.deadline_misses,
            deadline_us: deadline.as_secs_f64() * 1e6,
            late_replies: self.late_replies,
            period_us: period.as_secs_f64() * 1e6,
            release_jitter_histogram: self
                .jitter_hist
                .iter()
                .enumerate()
                .map(|(i, &count)| JitterBin { below_us: JITTER_BINS_US.get(i).copied(), count })
                .collect(),
            release_jitter_max_us: self.jitter_max_ns as f64 / 1e3,
        });
        TimingFigures {
            paced,
            round_trip_us: percentiles_us(&mut rtt).into(),
            ticks,
            ticks_per_s: if wall > 0.0 { ticks as f64 / wall } else { 0.0 },
            wall_time_s: wall,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_are_nearest_rank() {
        let mut v: Vec<u64> = (1..=100).rev().map(|x| x * 1000).collect();
        let p = percentiles_us(&mut v).unwrap();
        assert_eq!((p.median, p.p99, p.max), (51.0, 99.0, 100.0));
        assert_eq!(percentiles_us(&mut []), None);
    }

    #[test]
    fn figures_serialize_in_the_order_of_the_sorted_map() {
        let mut log = TimingLog::with_capacity(2);
        log.rtt_ns.extend([1500, 2500]);
        log.released(Duration::from_micros(3));
        let lockstep = serde_json::to_string(&log.figures(None)).unwrap();
        assert_eq!(lockstep, r#"{"round_trip_us":{"max":2.5,"median":2.5,"p99":2.5},"ticks":2,"ticks_per_s":0.0,"wall_time_s":0.0}"#);
        let f = log.figures(Some((Duration::from_millis(1), Duration::from_micros(500))));
        let text = serde_json::to_string(&f).unwrap();
        // `serde_json::Value` keeps its maps sorted at every level.
        assert_eq!(text, serde_json::to_value(&f).unwrap().to_string());
        assert!(text.starts_with(r#"{"deadline_misses":0,"deadline_us":500.0,"late_replies":0,"period_us":1000.0,"#), "{text}");
        assert_eq!(serde_json::from_str::<TimingFigures>(&text).unwrap(), f);
        assert_eq!(f.paced.unwrap().release_jitter_histogram[2], JitterBin { below_us: Some(5), count: 1 });
    }
}
