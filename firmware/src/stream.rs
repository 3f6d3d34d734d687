//! A synthetic sensor stream at the base rate: the platform at rest (attitude on
//! target, no rates, every strut at its natural length) with white sensor noise at the
//! configuration's levels, and from `fracture_tick` on a fracture of one strut: its load
//! cell reads zero (plus noise) while its length drifts, as the mechanism the fracture
//! leaves moves.
//!
//! A healthy strut at its natural length carries the force its actuator applies: the
//! load cell reads `k (l - l0) + c l' - u = -u`, `u` the command of the previous tick
//! (a zero-order hold). Gimbal angles integrate the commanded rates.

use vip_fsw::consts::{MAX_STRUTS, NUM_CMGS};
use vip_fsw::{ActuatorCommand, FaultAwareParams, SensorFrame};

/// Length drift of the fractured strut, m/s.
pub const FRACTURE_DRIFT_M_S: f32 = 5.0e-4;

/// Deterministic uniform noise (xorshift32).
struct Noise(u32);

impl Noise {
    /// Uniform on `[-sqrt(3), sqrt(3)) * sigma`: zero mean, standard deviation `sigma`.
    fn next(&mut self, sigma: f32) -> f32 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.0 = x;
        let u = (x >> 8) as f32 / (1u32 << 24) as f32; // [0, 1)
        (2.0 * u - 1.0) * 1.732_050_8 * sigma
    }
}

/// The stream's state.
pub struct Stream {
    n_struts: u8,
    base_dt_s: f32,
    star_every: u64,
    natural_length_m: [f32; MAX_STRUTS],
    length_noise_m: f32,
    force_noise_n: f32,
    fractured: usize,
    fracture_tick: u64,
    gimbal_angle_rad: [f32; NUM_CMGS],
    noise: Noise,
    tick: u64,
}

impl Stream {
    /// A stream for `p`, strut index `fractured` (0-based) breaking at `fracture_tick`.
    pub fn new(p: &FaultAwareParams<f32>, fractured: usize, fracture_tick: u64) -> Self {
        let mut natural_length_m = [0.0; MAX_STRUTS];
        for (l, s) in natural_length_m.iter_mut().zip(p.fdi.struts.iter()) {
            *l = s.natural_length_m;
        }
        let ratio = p.base.base_rate_hz / p.base.star_tracker_rate_hz;
        Self {
            n_struts: p.fdi.n_struts,
            base_dt_s: 1.0 / p.base.base_rate_hz,
            star_every: if ratio >= 1.0 { ratio as u64 } else { 1 },
            natural_length_m,
            length_noise_m: p.fdi.length_noise_m,
            force_noise_n: p.fdi.force_noise_n,
            fractured,
            fracture_tick,
            gimbal_angle_rad: [0.0; NUM_CMGS],
            noise: Noise(0x2545_F491),
            tick: 0,
        }
    }

    /// The next frame, given the command of the previous tick (acting now).
    pub fn next(&mut self, last: &ActuatorCommand<f32>) -> SensorFrame<f32> {
        self.tick += 1;
        let dt = self.base_dt_s;
        for (a, r) in self.gimbal_angle_rad.iter_mut().zip(last.gimbal_rate_cmd_rad_s.iter()) {
            *a += r * dt;
        }
        let mut f = SensorFrame::<f32> {
            tick: self.tick,
            time_s: self.tick as f32 * dt,
            star_fresh: self.tick.is_multiple_of(self.star_every),
            bus_gyro_fresh: true,
            up_gyro_fresh: true,
            n_struts: self.n_struts,
            struts_fresh: true,
            gimbal_angle_rad: self.gimbal_angle_rad,
            gimbal_rate_rad_s: last.gimbal_rate_cmd_rad_s,
            ..SensorFrame::default()
        };
        let n = usize::from(self.n_struts);
        let broken = self.tick >= self.fracture_tick;
        let since_s = self.tick.saturating_sub(self.fracture_tick) as f32 * dt;
        let struts = f
            .strut_length_m
            .iter_mut()
            .zip(f.strut_force_n.iter_mut())
            .zip(self.natural_length_m.iter())
            .zip(last.strut_force_cmd_n.iter());
        for (i, (((l, force), l0), u)) in struts.enumerate().take(n) {
            let (length, load) = if broken && i == self.fractured { (l0 + FRACTURE_DRIFT_M_S * since_s, 0.0) } else { (*l0, -u) };
            *l = length + self.noise.next(self.length_noise_m);
            *force = load + self.noise.next(self.force_noise_n);
        }
        f
    }
}
