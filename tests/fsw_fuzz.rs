//! Arbitrary sensor frames into the fault-aware controller (NaN, infinities, huge
//! values, stale and out-of-order ticks, wrong strut counts): it never panics and every
//! command is finite, its gimbal rates within the rate limit and its strut forces within
//! the dither amplitude. A seeded generator, so a failure reproduces.

use nalgebra::RealField;
use vip_fsw::{FaultAwareController, SensorFrame};

/// xorshift64*: deterministic, no dependencies.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A value from a palette of the troublesome and the ordinary around `typical`.
    fn value(&mut self, typical: f64) -> f64 {
        match self.next() % 10 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => 1e300 * (self.unit() - 0.5),
            4 => 0.0,
            5 => f64::MIN_POSITIVE,
            _ => typical * (1.0 + 1e-3 * (self.unit() - 0.5)),
        }
    }
}

fn fuzz<T: RealField + Copy>(seed: u64, steps: u64) {
    let cfg = vip_tests::reference();
    let dither = 0.5;
    let p = fsw_sim::fsw::fault_params::fault_aware_params::<T>(&cfg, dither).expect("parameters");
    let l0: Vec<f64> = cfg.struts.iter().map(|s| cfg.natural_length_m(s)).collect();
    let mut ctl = FaultAwareController::<T, 16>::new(&p).expect("valid");
    let mut rng = Rng(seed);
    let mut tick = 0u64;
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    let limit = cfg.cmg.gimbal_rate_limit_rad_s * (1.0 + 1e-6);
    // The strut commands are the monitor's excitation only: the dither plus the heave
    // preload at its deepest, `|p_i| (1 + depth)` (fsw-sim's fdi_params).
    let pre64 = fsw_sim::fsw::fdi_params::fdi_params::<f64>(&cfg, dither).preload;
    let preload_max = pre64.pattern_n.iter().fold(0.0f64, |m, x| m.max(x.abs())) * (1.0 + pre64.depth);
    let strut_limit = (dither + preload_max) * (1.0 + 1e-6);
    for _ in 0..steps {
        tick = match rng.next() % 20 {
            0 => tick,                         // repeated
            1 => tick.saturating_sub(5),       // back in time
            2 => tick + 1 + rng.next() % 1000, // a gap
            3 => rng.next(),                   // anything
            _ => tick + 1,
        };
        let mut f = SensorFrame::<T> {
            tick,
            time_s: c(rng.value(tick as f64 * 1e-3)),
            star_fresh: rng.next().is_multiple_of(50),
            bus_gyro_fresh: !rng.next().is_multiple_of(4),
            up_gyro_fresh: !rng.next().is_multiple_of(4),
            struts_fresh: !rng.next().is_multiple_of(4),
            n_struts: if rng.next().is_multiple_of(30) { (rng.next() % 12) as u8 } else { 6 },
            ..SensorFrame::default()
        };
        let q = [rng.value(1.0), rng.value(0.01), rng.value(0.01), rng.value(0.01)];
        f.star_q_inertial_from_bus = q.map(c);
        f.omega_bus_rad_s = [rng.value(1e-3), rng.value(1e-3), rng.value(1e-3)].map(c);
        f.omega_up_rad_s = [rng.value(1e-3), rng.value(1e-3), rng.value(1e-3)].map(c);
        for j in 0..8 {
            f.strut_length_m[j] = c(rng.value(*l0.get(j).unwrap_or(&0.3)));
            f.strut_force_n[j] = c(rng.value(0.5));
        }
        f.gimbal_angle_rad = [rng.value(0.1), rng.value(0.1), rng.value(0.1), rng.value(0.1)].map(c);
        let cmd = ctl.step(&f);
        assert!(cmd.is_finite(), "seed {seed}: non-finite command for {f:?}");
        for r in cmd.gimbal_rate_cmd_rad_s {
            let r: f64 = nalgebra::try_convert(r).unwrap_or(f64::NAN);
            assert!(r.abs() <= limit, "seed {seed}: gimbal rate {r}");
        }
        for u in cmd.strut_force_cmd_n {
            let u: f64 = nalgebra::try_convert(u).unwrap_or(f64::NAN);
            assert!(u.abs() <= strut_limit, "seed {seed}: strut force {u} (limit {strut_limit})");
        }
    }
}

#[test]
fn arbitrary_frames_give_bounded_commands_f64() {
    for seed in 1..=8 {
        fuzz::<f64>(seed, 20_000);
    }
}

#[test]
fn arbitrary_frames_give_bounded_commands_f32() {
    for seed in 101..=108 {
        fuzz::<f32>(seed, 20_000);
    }
}
