//! A small deterministic pseudo-random number generator for the sensor noise.
//!
//! xoshiro256** (Blackman and Vigna, 2018; period `2^256 - 1`) whose 256-bit state is
//! filled by splitmix64 from a 64-bit key. No heap, no clock, no global state: the same
//! key gives the same sequence on every platform (integer arithmetic only, then
//! `libm` for the Gaussian).
//!
//! ```text
//!   key(seed, stream) = splitmix64(splitmix64(seed) ^ splitmix64(stream ^ C))
//!   state             = four successive splitmix64 outputs seeded with key
//!   uniform()         = ((next_u64() >> 11) + 1/2) 2^-53            in (0, 1), never 0 or 1
//!   gaussian()        = Box-Muller: r = sqrt(-2 ln u1), z0 = r cos(2 pi u2), z1 = r sin(2 pi u2)
//! ```
//! (`C` a fixed odd constant, so stream 0 differs from the bare seed.) `gaussian()`
//! returns `z0` and caches `z1` for the next call: standard normal, mean 0, variance 1.
//!
//! Each noise channel draws from its own stream [`Rng::for_stream`]`(seed, channel)`,
//! so adding, removing or silencing one channel never changes another's sequence.

/// Golden-ratio increment of splitmix64.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;
/// Mixed into the stream id, so that `(seed, 0)` is not the bare `seed`.
const STREAM_SALT: u64 = 0xD1B5_4A32_D192_ED03;
/// `2^-53`.
const TWO_POW_M53: f64 = 1.0 / 9_007_199_254_740_992.0;

/// One splitmix64 step: advances `state` and returns the next output.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(GOLDEN);
    mix64(*state)
}

/// The splitmix64 output finaliser (a bijection of `u64`).
fn mix64(x: u64) -> u64 {
    let mut z = x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A xoshiro256** generator with a cached second Box-Muller value.
///
/// Deliberately not `Copy`: copying a generator duplicates its stream.
#[derive(Debug, Clone, PartialEq)]
pub struct Rng {
    s: [u64; 4],
    spare: Option<f64>,
}

impl Rng {
    /// A generator whose state is filled by splitmix64 from `key`.
    pub fn new(key: u64) -> Self {
        let mut sm = key;
        let mut s = [splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm)];
        // The all-zero state is the one fixed point of xoshiro; splitmix64 cannot
        // produce four zeros in a row, but the guard costs nothing.
        if s.iter().all(|&w| w == 0) {
            s[0] = GOLDEN;
        }
        Self { s, spare: None }
    }

    /// The generator of channel `stream` under the run's `seed`: independent of every
    /// other `(seed, stream)` pair for all practical purposes.
    pub fn for_stream(seed: u64, stream: u64) -> Self {
        let mut a = seed;
        let mut b = stream ^ STREAM_SALT;
        let key = mix64(splitmix64(&mut a) ^ splitmix64(&mut b));
        Self::new(key)
    }

    /// The next 64 random bits (xoshiro256**).
    pub fn next_u64(&mut self) -> u64 {
        let [s0, s1, s2, s3] = self.s;
        let result = s1.wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s1 << 17;
        let s2 = s2 ^ s0;
        let s3 = s3 ^ s1;
        let s1 = s1 ^ s2;
        let s0 = s0 ^ s3;
        let s2 = s2 ^ t;
        let s3 = s3.rotate_left(45);
        self.s = [s0, s1, s2, s3];
        result
    }

    /// Uniform on the open interval (0, 1): the top 53 bits, centred in their cell, so
    /// neither 0 nor 1 is ever returned (safe for `ln`).
    pub fn uniform(&mut self) -> f64 {
        // (x >> 11) < 2^53 is exact in f64.
        let k = (self.next_u64() >> 11) as f64;
        (k + 0.5) * TWO_POW_M53
    }

    /// A standard normal variate (mean 0, variance 1) by Box-Muller; every second call
    /// returns the cached partner of the previous pair.
    pub fn gaussian(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = self.uniform();
        let u2 = self.uniform();
        let r = libm::sqrt(-2.0 * libm::log(u1));
        let (s, c) = libm::sincos(core::f64::consts::TAU * u2);
        self.spare = Some(r * s);
        r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xoshiro_reference_vector() {
        // Reference output of xoshiro256** for the state [1, 2, 3, 4] (the authors' C code).
        let mut r = Rng { s: [1, 2, 3, 4], spare: None };
        let want = [11520u64, 0, 1509978240, 1215971899390074240];
        for w in want {
            assert_eq!(r.next_u64(), w);
        }
    }

    #[test]
    fn splitmix_reference_vector() {
        // splitmix64 seeded with 0 (Vigna's reference): first output 0xE220A8397B1DCDAF.
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn uniform_in_open_interval() {
        let mut r = Rng::new(7);
        for _ in 0..10_000 {
            let u = r.uniform();
            assert!(u > 0.0 && u < 1.0);
        }
    }

    #[test]
    fn streams_differ() {
        let mut a = Rng::for_stream(1, 0);
        let mut b = Rng::for_stream(1, 1);
        let mut c = Rng::for_stream(2, 0);
        let (x, y, z) = (a.next_u64(), b.next_u64(), c.next_u64());
        assert!(x != y && x != z && y != z);
    }
}
