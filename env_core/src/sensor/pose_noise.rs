//! The pose the belief map is built from: the true pose with an odometry-like error
//! (`[pose_noise]`, off by default).
//!
//! The robots move and the lidar measures in the true world; only the replay of the beams
//! into the belief map uses the estimate. Per robot and step, with the true motion of the step
//! expressed in the robot's previous true frame (`δ = R(−θ⁻)(p − p⁻)`, `d = |δ|`,
//! `Δθ = θ − θ⁻`):
//!
//! ```text
//! δ̂  = δ  + σ_t·√d · (n₁, n₂)                        σ_t = pose_noise.translation   (m/√m)
//! Δθ̂ = Δθ + √(σ_r²·|Δθ| + σ_h²·d) · n₃               σ_r = pose_noise.rotation      (rad/√rad)
//!                                                     σ_h = pose_noise.heading_drift (rad/√m)
//! D  ← D ⊕ (δ̂, Δθ̂)                                  the dead-reckoned drift pose
//! E  = D + (σ_xy·n₄, σ_xy·n₅, σ_θ·n₆)                σ_xy = pose_noise.jitter_xy    (m)
//!                                                     σ_θ  = pose_noise.jitter_theta (rad)
//! ```
//!
//! with `nₖ` independent standard normals. `D` starts at the spawn pose at reset, so the error
//! of the estimate `E` is zero at the first scan and then a random walk: its variance grows
//! linearly with the distance driven and the angle turned (`σ_t` is the per-axis position
//! error after one metre, `σ_r` the heading error after one radian, `σ_h` the heading error
//! after one metre), whatever the control period, and a heading error bends every later
//! translation, so the position error also grows with the heading error times the distance
//! driven (the map bends, as with real odometry). The jitter is drawn afresh every step and not accumulated.
//!
//! The draws come from a stream of their own, seeded from the episode's seed ([`stream`]):
//! the spawn and the lidar's range noise draw exactly what they draw without pose noise, and
//! six normals are drawn per robot and step whichever parameters are zero, so changing one
//! parameter keeps the others' draws.

use rand::RngExt;
use rand_pcg::Pcg64;

use crate::config::PoseNoiseConfig;

/// The stream selector of the pose-noise stream (no other stream of an episode is built with
/// it).
const STREAM: u128 = 0x706f_7365_5f6e_6f69_7365_5f73_7472_6561;

/// `SplitMix64`'s finalizer: a well-mixed 64-bit hash.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The pose-noise stream of the episode seeded `seed`: a PCG64 stream with its own stream
/// selector, its state a `SplitMix64` hash of the seed (independent of the episode's main stream,
/// which draws the spawn and the range noise).
pub fn stream(seed: u64) -> Pcg64 {
    let a = splitmix64(seed);
    let b = splitmix64(a);
    Pcg64::new((u128::from(a) << 64) | u128::from(b), STREAM)
}

/// `angle` in `(−π, π]`.
fn wrap(angle: f64) -> f64 {
    angle.sin().atan2(angle.cos())
}

/// The estimated poses of an episode's robots: the drift each robot's dead reckoning has
/// accumulated and this step's jitter (module docs).
#[derive(Debug, Clone)]
pub struct PoseNoise {
    config: PoseNoiseConfig,
    rng: Pcg64,
    /// The true pose of each robot at the last update.
    previous: Vec<[f64; 3]>,
    /// The dead-reckoned pose `D` of each robot (no jitter).
    drift: Vec<[f64; 3]>,
    /// The estimate `E` of each robot: `drift` plus this step's jitter.
    estimated: Vec<[f64; 3]>,
}

impl PoseNoise {
    /// The model of `config`; [`PoseNoise::reset`] starts an episode.
    pub fn new(config: &PoseNoiseConfig) -> Self {
        Self {
            config: config.clone(),
            rng: stream(0),
            previous: Vec::new(),
            drift: Vec::new(),
            estimated: Vec::new(),
        }
    }

    /// Whether any parameter is non-zero (else the belief is built from the true poses).
    pub fn is_on(&self) -> bool {
        self.config.is_on()
    }

    /// A new episode seeded `seed` whose robots start at `poses`: every estimate is its true
    /// pose.
    pub fn reset(&mut self, seed: u64, poses: &[[f64; 3]]) {
        self.rng = stream(seed);
        self.previous = poses.to_vec();
        self.drift = poses.to_vec();
        self.estimated = poses.to_vec();
    }

    /// One step of the model from the robots' new true poses `poses` (nothing with the model
    /// off).
    pub fn advance(&mut self, poses: &[[f64; 3]]) {
        if !self.is_on() {
            return;
        }
        let c = &self.config;
        for (i, p) in poses.iter().enumerate() {
            let q = self.previous[i];
            let (sin, cos) = q[2].sin_cos();
            let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
            // The true motion in the previous true frame.
            let (fwd, left) = (cos * dx + sin * dy, -sin * dx + cos * dy);
            let turn = wrap(p[2] - q[2]);
            let d = dx.hypot(dy);
            let n = normals(&mut self.rng);
            let sigma_t = c.translation * d.sqrt();
            let sigma_r = (c.rotation * c.rotation * turn.abs()
                + c.heading_drift * c.heading_drift * d)
                .sqrt();
            let (fwd, left) = (fwd + sigma_t * n[0], left + sigma_t * n[1]);
            let turn = turn + sigma_r * n[2];
            // Compose onto the drift pose: the noisy motion in the estimated frame.
            let e = &mut self.drift[i];
            let (es, ec) = e[2].sin_cos();
            e[0] += ec * fwd - es * left;
            e[1] += es * fwd + ec * left;
            e[2] = wrap(e[2] + turn);
            self.estimated[i] = [
                e[0] + c.jitter_xy * n[3],
                e[1] + c.jitter_xy * n[4],
                wrap(e[2] + c.jitter_theta * n[5]),
            ];
            self.previous[i] = *p;
        }
    }

    /// The estimated pose of each robot, when the model is on (`None`: the true poses).
    pub fn estimates(&self) -> Option<&[[f64; 3]]> {
        self.is_on().then_some(self.estimated.as_slice())
    }
}

/// Six independent standard normal deviates (Box–Muller, three pairs).
fn normals(rng: &mut Pcg64) -> [f64; 6] {
    let mut out = [0.0; 6];
    for pair in out.chunks_exact_mut(2) {
        let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2: f64 = rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        pair[0] = r * c;
        pair[1] = r * s;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn model(c: &PoseNoiseConfig) -> PoseNoise {
        let mut m = PoseNoise::new(c);
        m.reset(7, &[[1.0, 2.0, 0.5]]);
        m
    }

    #[test]
    fn off_leaves_the_true_pose_and_draws_nothing() {
        let mut m = model(&PoseNoiseConfig::default());
        assert!(!m.is_on());
        let before = m.rng.clone();
        m.advance(&[[3.0, 2.0, 0.1]]);
        assert_eq!(m.estimates(), None);
        assert_eq!(m.rng, before);
    }

    #[test]
    fn standing_still_adds_no_drift_and_the_start_is_exact() {
        let c = PoseNoiseConfig { translation: 0.1, rotation: 0.1, ..PoseNoiseConfig::default() };
        let mut m = model(&c);
        assert_eq!(m.estimates().unwrap(), &[[1.0, 2.0, 0.5]]);
        for _ in 0..10 {
            m.advance(&[[1.0, 2.0, 0.5]]);
        }
        assert_eq!(m.estimates().unwrap(), &[[1.0, 2.0, 0.5]], "no motion, no drift");
    }

    #[test]
    fn streams_differ_by_seed_and_repeat_for_one() {
        let draw = |seed| stream(seed).random::<u64>();
        assert_eq!(draw(3), draw(3));
        assert_ne!(draw(3), draw(4));
        // Not the main stream of the same seed.
        assert_ne!(draw(3), Pcg64::seed_from_u64(3).random::<u64>());
    }
}
