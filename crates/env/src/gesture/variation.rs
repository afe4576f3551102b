//! What varies between two performances of the same letter: amplitude, speed, timing and the
//! sensor noise. The letter's shape is the invariant; everything here is free.

use rand::Rng;

use crate::EnvError;

/// Amplitude spread of a repetition: the letter is drawn at ×(1 ± 0.15) of
/// [`LETTER_HEIGHT`](super::LETTER_HEIGHT). A person drawing the same letter in the air five
/// times varies its size by about this much; the score must not care
/// (`tests/gesture.rs::varied_performances_agree`).
pub const AMPLITUDE_SPREAD: f64 = 0.15;

/// Speed spread of a repetition: ×(1 ± 0.20) of the nominal pace (the letter takes
/// [`BASE_DURATION`](super::BASE_DURATION) / speed). Chosen like [`AMPLITUDE_SPREAD`]; the
/// paper's HMMs normalise time, so speed is free (`tests/gesture.rs::varied_performances_agree`).
pub const SPEED_SPREAD: f64 = 0.20;

/// Largest time-warp parameter of a repetition, drawn uniformly in ±0.2: with
/// [`warp_time`] the pen runs ahead of or behind the nominal schedule by up to
/// 0.2/π ≈ 6 % of the letter's duration at mid-letter, and 20 % faster or slower than
/// nominal at its start and end, the kind of uneven pacing a person has. The score's time
/// alignment absorbs it (`tests/gesture.rs::varied_performances_agree`); the paper's fixed
/// segmentation in time (`imitgym_agents::paper::discretise::segment_points`) does not, which
/// is what an HMM imitator has to cope with.
pub const WARP_SPREAD: f64 = 0.2;

/// Standard deviation of the joint sensor noise added to every recorded angle (rad), 3 mrad
/// (0.17°) white noise per 100 Hz sample. The paper's Xsens MT9 sensors resolve 0.05° and
/// are accurate to about 1° statically; most of that error is slow (drift, strap mounting),
/// which every joint's mean removal in the score and the HMMs' normalisation absorb, so only
/// a few mrad of sample-to-sample jitter is modelled. It stays far below the score's motion
/// threshold ([`ACTIVE_SPEED`](super::ACTIVE_SPEED)) after smoothing
/// (`tests/gesture.rs::rest_posture_scores_high` and `varied_performances_agree`).
pub const JOINT_NOISE_STD: f64 = 0.003;

/// Largest amplitude [`GestureVariation::validate`] accepts: the letter, 20 cm × 1.3 = 26 cm
/// tall, still lies well inside the 4-joint arm's reach with the wrist at rest
/// (`tests/gesture.rs::extreme_variation_is_drawable`).
pub const MAX_AMPLITUDE: f64 = 1.3;

/// Largest speed [`GestureVariation::validate`] accepts: the letter in
/// [`BASE_DURATION`](super::BASE_DURATION) / 2 = 1.5 s, hand speeds up to about 1 m/s, which
/// the tracking controller still follows (`tests/gesture.rs::extreme_variation_is_drawable`).
pub const MAX_SPEED: f64 = 2.0;

/// Largest |warp| [`GestureVariation::validate`] accepts: [`warp_time`] stays strictly
/// increasing for |warp| < 1; 0.5 leaves its slope within [0.5, 1.5].
pub const MAX_WARP: f64 = 0.5;

/// How one performance of a letter differs from the nominal one.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GestureVariation {
    /// Size factor of the letter about the drawing plane's centre (1 = nominal).
    pub amplitude: f64,
    /// Pace factor (1 = the letter in [`BASE_DURATION`](super::BASE_DURATION); 2 = twice as
    /// fast).
    pub speed: f64,
    /// Time-warp parameter of [`warp_time`] (0 = the nominal schedule).
    pub warp: f64,
    /// Standard deviation of the white noise on every recorded joint angle (rad).
    pub noise_std: f64,
}

impl GestureVariation {
    /// The nominal performance: amplitude 1, speed 1, no warp, no noise.
    pub const NOMINAL: GestureVariation = GestureVariation {
        amplitude: 1.0,
        speed: 1.0,
        warp: 0.0,
        noise_std: 0.0,
    };

    /// A random repetition: amplitude ×(1 ± [`AMPLITUDE_SPREAD`]), speed ×(1 ±
    /// [`SPEED_SPREAD`]), warp in ±[`WARP_SPREAD`] (each uniform), noise
    /// [`JOINT_NOISE_STD`]. Draws three numbers from `rng`.
    pub fn sample(rng: &mut impl Rng) -> Self {
        let amplitude = 1.0 + rng.random_range(-AMPLITUDE_SPREAD..=AMPLITUDE_SPREAD);
        let speed = 1.0 + rng.random_range(-SPEED_SPREAD..=SPEED_SPREAD);
        let warp = rng.random_range(-WARP_SPREAD..=WARP_SPREAD);
        GestureVariation {
            amplitude,
            speed,
            warp,
            noise_std: JOINT_NOISE_STD,
        }
    }

    /// Checks the ranges: amplitude in (0, [`MAX_AMPLITUDE`]], speed in (0, [`MAX_SPEED`]],
    /// |warp| ≤ [`MAX_WARP`], noise ≥ 0, all finite.
    pub fn validate(&self) -> Result<(), EnvError> {
        let check = |name: &'static str, value: f64, ok: bool, allowed: &str| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(EnvError::Option {
                    name,
                    value: value.to_string(),
                    allowed: allowed.to_string(),
                })
            }
        };
        let (a, s, w, n) = (self.amplitude, self.speed, self.warp, self.noise_std);
        check(
            "amplitude",
            a,
            a > 0.0 && a <= MAX_AMPLITUDE,
            &format!("in (0, {MAX_AMPLITUDE}]"),
        )?;
        check(
            "speed",
            s,
            s > 0.0 && s <= MAX_SPEED,
            &format!("in (0, {MAX_SPEED}]"),
        )?;
        check(
            "warp",
            w,
            w.abs() <= MAX_WARP,
            &format!("|warp| <= {MAX_WARP}"),
        )?;
        check("noise_std", n, n >= 0.0, ">= 0 rad")
    }
}

impl Default for GestureVariation {
    fn default() -> Self {
        Self::NOMINAL
    }
}

/// The monotone time warp of a performance: the fraction `tau` ∈ [0, 1] of the nominal
/// schedule is reached at fraction `w(tau) = tau + warp · sin(π tau) / π` of the duration.
/// `w(0) = 0`, `w(1) = 1`, slope `1 + warp · cos(π tau)` > 0 for |warp| < 1: a positive warp
/// starts slowly and finishes fast, a negative one the reverse.
pub fn warp_time(tau: f64, warp: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t + warp * (std::f64::consts::PI * t).sin() / std::f64::consts::PI
}

/// One standard normal number (Box–Muller, cosine branch), from two uniform draws.
pub(crate) fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]: the logarithm stays finite
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn warp_is_monotone_with_fixed_ends() {
        for warp in [-MAX_WARP, -0.1, 0.0, 0.2, MAX_WARP] {
            assert_eq!(warp_time(0.0, warp), 0.0);
            assert!((warp_time(1.0, warp) - 1.0).abs() < 1e-15);
            let mut prev = 0.0;
            for k in 1..=100 {
                let w = warp_time(k as f64 / 100.0, warp);
                assert!(w > prev);
                prev = w;
            }
        }
    }

    #[test]
    fn samples_stay_in_their_ranges() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..1000 {
            let v = GestureVariation::sample(&mut rng);
            assert!((v.amplitude - 1.0).abs() <= AMPLITUDE_SPREAD);
            assert!((v.speed - 1.0).abs() <= SPEED_SPREAD);
            assert!(v.warp.abs() <= WARP_SPREAD);
            v.validate().unwrap();
        }
    }

    #[test]
    fn validate_rejects_out_of_range() {
        let bad = [
            GestureVariation {
                amplitude: 0.0,
                ..GestureVariation::NOMINAL
            },
            GestureVariation {
                amplitude: f64::NAN,
                ..GestureVariation::NOMINAL
            },
            GestureVariation {
                speed: -1.0,
                ..GestureVariation::NOMINAL
            },
            GestureVariation {
                speed: MAX_SPEED * 2.0,
                ..GestureVariation::NOMINAL
            },
            GestureVariation {
                warp: 0.9,
                ..GestureVariation::NOMINAL
            },
            GestureVariation {
                noise_std: -0.1,
                ..GestureVariation::NOMINAL
            },
            GestureVariation {
                noise_std: f64::INFINITY,
                ..GestureVariation::NOMINAL
            },
        ];
        for v in bad {
            assert!(v.validate().is_err(), "{v:?}");
        }
    }

    #[test]
    fn normal_numbers_have_unit_variance() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let n = 20_000;
        let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }
}
