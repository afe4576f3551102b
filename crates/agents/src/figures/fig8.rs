//! The paper's Fig. 8: how the normalised log-likelihood of a trained model falls as errors are
//! inserted into a sequence it was trained on.
//!
//! The paper trained models "with randomly generated sequences, with the same length, number
//! of states, and number of observation symbols as those used to encode the gestures"
//! (N = 7, M = 5, T = 7; each gesture was shown four times, so four training sequences), and an
//! error "consisted of changing randomly the value taken by one of the states of the
//! sequence". [`noise_curve`] repeats that over many models and trials:
//!
//! 1. draw `n_training_sequences` uniformly random sequences of length `length`;
//! 2. train a model on them with `trainer` from `init`, and build its [`PaperScale`];
//! 3. for each error count k = 0..=length, `trials_per_level` times: take one of the training
//!    sequences at random, change k distinct positions, each to one of the M − 1 *other*
//!    symbols at random (so that k errors are k real changes), and score it;
//! 4. average per k, fit a line to the means, and find where the mean curve crosses the
//!    threshold.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use imitgym_hmm::{BaumWelch, HmmError, Init, PAPER_THRESHOLD, PaperScale, Result, Topology};

/// The topology [`Fig8Config::default`] trains with: Rabiner's Bakis model, forward jumps of
/// at most 2.
///
/// Reason: the paper cuts each trajectory into N consecutive time intervals, one per state,
/// which is what a left-right model encodes; Δ = 2 is the Bakis model of Rabiner's tutorial
/// (Section IV-A), which the paper cites and does not otherwise specify. Measured (with the
/// ergodic and Δ = 1 alternatives) by `tests/fig8.rs::sensitivity_of_the_noise_level`.
pub const FIG8_TOPOLOGY: Topology = Topology::LeftRight { max_jump: 2 };

/// Settings of the Fig. 8 experiment; `Default` is the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fig8Config {
    /// N, 7 in the paper.
    pub n_states: usize,
    /// M, 5 in the paper.
    pub n_symbols: usize,
    /// T, 7 in the paper.
    pub length: usize,
    /// Training sequences per model, 4 (the paper's demonstrations per gesture).
    pub n_training_sequences: usize,
    /// Independently trained models to average over.
    pub n_models: usize,
    /// Noisy sequences scored per model and error count.
    pub trials_per_level: usize,
    /// How each model is trained ([`FIG8_TOPOLOGY`] and the crate's defaults).
    pub trainer: BaumWelch,
    /// The starting model; for [`Init::Random`] model `i` uses seed `seed + i`.
    pub init: Init,
    /// The recognition threshold on [`PaperScale`], [`PAPER_THRESHOLD`].
    pub threshold: f64,
}

impl Default for Fig8Config {
    fn default() -> Self {
        Self {
            n_states: 7,
            n_symbols: 5,
            length: 7,
            n_training_sequences: 4,
            n_models: 50,
            trials_per_level: 20,
            trainer: BaumWelch::new(FIG8_TOPOLOGY),
            init: Init::Uniform,
            threshold: PAPER_THRESHOLD,
        }
    }
}

/// One point of the curve: every noisy sequence with `errors` changed symbols.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig8Point {
    /// Number of changed symbols k.
    pub errors: usize,
    /// k / T.
    pub noise_fraction: f64,
    /// Mean of [`DiscreteHmm::normalized_log_likelihood`](imitgym_hmm::DiscreteHmm::normalized_log_likelihood)
    /// (nats per symbol).
    pub mean_normalized_log_likelihood: f64,
    /// Mean score on [`PaperScale`].
    pub mean_score: f64,
    /// Standard deviation of the score over models and trials.
    pub std_score: f64,
}

/// A least-squares line `score ≈ intercept + slope · errors` through the mean points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearFit {
    /// Score lost per inserted error.
    pub slope: f64,
    /// Fitted score at zero errors.
    pub intercept: f64,
    /// Coefficient of determination of the line on the mean points.
    pub r_squared: f64,
}

/// The Fig. 8 series, ready to plot or to write as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fig8Series {
    /// The seed of the run.
    pub seed: u64,
    /// The settings of the run.
    pub config: Fig8Config,
    /// One point per error count 0..=T.
    pub points: Vec<Fig8Point>,
    /// The line through the mean scores.
    pub fit: LinearFit,
    /// The threshold on the paper's scale.
    pub threshold: f64,
    /// Noise fraction at which the mean curve (linearly interpolated) falls to the threshold;
    /// `None` if it never does.
    pub noise_at_threshold: Option<f64>,
    /// The same from the fitted line; `None` if the line does not fall.
    pub noise_at_threshold_from_fit: Option<f64>,
    /// Mean number of Baum-Welch re-estimations per model.
    pub mean_iterations: f64,
    /// How many of the models stopped by tolerance rather than by the iteration limit.
    pub converged_models: usize,
}

/// Runs the Fig. 8 experiment with `config`; everything random comes from a `ChaCha8Rng`
/// seeded with `seed`.
///
/// # Errors
/// [`HmmError::InvalidSetting`] for a zero count in `config` (or a length below 1), and any
/// error of [`BaumWelch::fit`].
pub fn noise_curve(seed: u64, config: &Fig8Config) -> Result<Fig8Series> {
    for (name, v) in [
        ("length", config.length),
        ("n_training_sequences", config.n_training_sequences),
        ("n_models", config.n_models),
        ("trials_per_level", config.trials_per_level),
    ] {
        if v == 0 {
            return Err(HmmError::InvalidSetting {
                name,
                value: 0.0,
                reason: "must be at least 1",
            });
        }
    }
    if config.n_symbols < 2 {
        return Err(HmmError::InvalidSetting {
            name: "n_symbols",
            value: config.n_symbols as f64,
            reason: "an error changes a symbol to another one, so at least 2 symbols",
        });
    }
    let (m, t_len) = (config.n_symbols, config.length);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let levels = t_len + 1;
    let mut nll = vec![Vec::with_capacity(config.n_models * config.trials_per_level); levels];
    let mut scores = nll.clone();
    let mut iterations = 0usize;
    let mut converged_models = 0usize;
    let mut positions: Vec<usize> = (0..t_len).collect();

    for model_index in 0..config.n_models {
        let training: Vec<Vec<usize>> = (0..config.n_training_sequences)
            .map(|_| (0..t_len).map(|_| rng.random_range(0..m)).collect())
            .collect();
        let init = match config.init {
            Init::Random { seed } => Init::Random {
                seed: seed.wrapping_add(model_index as u64),
            },
            other => other,
        };
        let (model, report) = config.trainer.fit(config.n_states, m, &training, init)?;
        iterations += report.iterations;
        converged_models += usize::from(report.converged);
        let scale = PaperScale::from_training(&model, &training)?;

        for k in 0..levels {
            for _ in 0..config.trials_per_level {
                let mut seq = training[rng.random_range(0..training.len())].clone();
                // k distinct positions: a partial Fisher-Yates shuffle.
                for i in 0..k {
                    let j = rng.random_range(i..t_len);
                    positions.swap(i, j);
                }
                for &p in &positions[..k] {
                    let other = rng.random_range(0..m - 1);
                    seq[p] = if other >= seq[p] { other + 1 } else { other };
                }
                let l = model.normalized_log_likelihood(&seq)?;
                nll[k].push(l);
                scores[k].push(scale.score(l));
            }
        }
    }

    let points: Vec<Fig8Point> = (0..levels)
        .map(|k| {
            let (mean, std) = mean_std(&scores[k]);
            Fig8Point {
                errors: k,
                noise_fraction: k as f64 / t_len as f64,
                mean_normalized_log_likelihood: mean_std(&nll[k]).0,
                mean_score: mean,
                std_score: std,
            }
        })
        .collect();
    let xs: Vec<f64> = points.iter().map(|p| p.errors as f64).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.mean_score).collect();
    let fit = linear_fit(&xs, &ys);
    let threshold = config.threshold;
    let noise_at_threshold = crossing(&ys, threshold).map(|e| e / t_len as f64);
    let noise_at_threshold_from_fit =
        (fit.slope < 0.0).then(|| (threshold - fit.intercept) / fit.slope / t_len as f64);
    Ok(Fig8Series {
        seed,
        config: *config,
        points,
        fit,
        threshold,
        noise_at_threshold,
        noise_at_threshold_from_fit,
        mean_iterations: iterations as f64 / config.n_models as f64,
        converged_models,
    })
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Ordinary least squares of `ys` on `xs` (at least two distinct `xs`).
pub(crate) fn linear_fit(xs: &[f64], ys: &[f64]) -> LinearFit {
    let n = xs.len() as f64;
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    let syy: f64 = ys.iter().map(|y| (y - my).powi(2)).sum();
    let slope = sxy / sxx;
    let r_squared = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    LinearFit {
        slope,
        intercept: my - slope * mx,
        r_squared,
    }
}

/// The first fractional index at which `ys` (indexed 0, 1, …) falls to `threshold` or below,
/// interpolating linearly between neighbours.
pub(crate) fn crossing(ys: &[f64], threshold: f64) -> Option<f64> {
    if ys.first()? <= &threshold {
        return Some(0.0);
    }
    ys.windows(2).enumerate().find_map(|(k, w)| {
        (w[1] <= threshold).then(|| k as f64 + (w[0] - threshold) / (w[0] - w[1]))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_of_a_line_is_exact() {
        let xs = [0.0, 1.0, 2.0, 3.0];
        let ys = [1.0, 0.5, 0.0, -0.5];
        let f = linear_fit(&xs, &ys);
        assert!((f.slope + 0.5).abs() < 1e-15 && (f.intercept - 1.0).abs() < 1e-15);
        assert!((f.r_squared - 1.0).abs() < 1e-15);
        let noisy = linear_fit(&xs, &[0.0, 1.0, 0.0, 1.0]);
        assert!(noisy.r_squared < 0.5);
    }

    #[test]
    fn crossing_interpolates() {
        assert_eq!(crossing(&[0.0, -0.2, -0.4], -0.3), Some(1.5));
        assert_eq!(crossing(&[0.0, -0.1], -0.3), None);
        assert_eq!(crossing(&[-0.5, -0.6], -0.3), Some(0.0));
    }

    #[test]
    fn bad_settings_are_errors() {
        let config = Fig8Config {
            n_models: 0,
            ..Fig8Config::default()
        };
        assert!(matches!(
            noise_curve(1, &config),
            Err(HmmError::InvalidSetting {
                name: "n_models",
                ..
            })
        ));
        let config = Fig8Config {
            n_symbols: 1,
            ..Fig8Config::default()
        };
        assert!(noise_curve(1, &config).is_err());
    }
}
