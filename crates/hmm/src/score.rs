//! Recognition scores: the normalised log-likelihood, and the scale on which the paper's
//! threshold of −0.3 lives.
//!
//! The paper (Section 5, footnote 3) only says that likelihoods were normalised "in time and
//! angular amplitude" so that models can be compared, and that a threshold of −0.3 in
//! log-likelihood corresponds to about 30 % noise (Fig. 8). Two choices fill that in:
//!
//! 1. **In time**: [`DiscreteHmm::normalized_log_likelihood`] is ln P(O | λ) / T, natural
//!    log per symbol. It removes the length dependence (a log-likelihood is a sum over the T
//!    symbols) and is the per-frame score of Rabiner's tutorial.
//! 2. **Between models**: [`PaperScale`] measures that per-symbol score against the model's
//!    own training sequences, in units of ln M:
//!    `score = (ℓ̄(O) − ℓ̄_train) / ln M`. So 0 is "as likely as the sequences the model was
//!    trained on" for every model whatever its size or how peaked it is, and −1 means each
//!    symbol is on average M times less likely than in training: one symbol's worth of
//!    information, the cost of a symbol drawn at random among M. With the paper's
//!    N = 7, M = 5, T = 7 (four training sequences, a Bakis model, the default pseudo-count),
//!    the first changed symbol costs about 0.17 on this scale and the line through all eight
//!    points falls 0.12 per error; `imitgym-agents`' `tests/fig8.rs` measures that the threshold −0.3 is crossed
//!    at about 2 errors out of 7 (27–30 % noise, over seeds and between the curve and its
//!    line), the paper's "approximately 30 %".
//!
//! That noise level is a property of the trained models, not of the scale alone: a smaller
//! emission pseudo-count makes an error dearer and moves it down (about 22 % at 0.05), a
//! larger one up (about 38 % at 0.2), and ergodic models give lower values than left-right
//! ones; `imitgym-agents`' `tests/fig8.rs::sensitivity_of_the_noise_level` prints the table.

use serde::{Deserialize, Serialize};

use crate::error::{HmmError, Result};
use crate::model::DiscreteHmm;

/// The paper's recognition threshold on [`PaperScale`]: a sequence is recognised by a model
/// when its score is above it (Section 5: "a threshold of −0.3 in log-likelihood,
/// corresponding to approximately 30 % of noise").
///
/// Reason: the paper's number. Where it falls in noise with this crate's normalisation is
/// measured by `imitgym-agents`' `tests/fig8.rs::threshold_falls_at_about_thirty_percent_noise`.
pub const PAPER_THRESHOLD: f64 = -0.3;

impl DiscreteHmm {
    /// ln P(O | λ) / T: natural log-likelihood per symbol (see the [module docs](self)).
    /// `-inf` for an impossible sequence.
    ///
    /// # Errors
    /// As [`DiscreteHmm::log_likelihood`].
    pub fn normalized_log_likelihood(&self, seq: &[usize]) -> Result<f64> {
        Ok(self.log_likelihood(seq)? / seq.len() as f64)
    }
}

/// Maps [`DiscreteHmm::normalized_log_likelihood`] to the paper's scale, for one model:
/// `(ℓ̄ − reference) / ln M`, with `reference` the mean normalised log-likelihood of the
/// model's training sequences (see the [module docs](self) for why).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperScale {
    /// ℓ̄_train: the mean normalised log-likelihood of the training sequences.
    pub reference: f64,
    /// ln M: the unit.
    pub unit: f64,
}

impl PaperScale {
    /// The scale of `model`, referenced to the sequences it was trained on.
    ///
    /// # Errors
    /// [`HmmError::NoSequences`], [`HmmError::EmptySequence`], [`HmmError::SymbolOutOfRange`],
    /// and [`HmmError::ZeroLikelihood`] if a training sequence is impossible under the model
    /// (its reference would be −∞).
    pub fn from_training<S: AsRef<[usize]>>(model: &DiscreteHmm, training: &[S]) -> Result<Self> {
        if training.is_empty() {
            return Err(HmmError::NoSequences);
        }
        let mut sum = 0.0;
        for (k, s) in training.iter().enumerate() {
            model.check_sequence(s.as_ref(), k)?;
            let l = model.normalized_log_likelihood(s.as_ref())?;
            if l == f64::NEG_INFINITY {
                return Err(HmmError::ZeroLikelihood { sequence: k });
            }
            sum += l;
        }
        Ok(Self {
            reference: sum / training.len() as f64,
            unit: (model.n_symbols() as f64).ln(),
        })
    }

    /// A normalised log-likelihood on the paper's scale. With a single symbol (M = 1) every
    /// sequence is certain and scores 0.
    pub fn score(&self, normalized_log_likelihood: f64) -> f64 {
        if self.unit > 0.0 {
            (normalized_log_likelihood - self.reference) / self.unit
        } else {
            0.0
        }
    }

    /// [`PaperScale::score`] of `seq` under `model` (the model this scale was built for).
    ///
    /// # Errors
    /// As [`DiscreteHmm::log_likelihood`].
    pub fn score_sequence(&self, model: &DiscreteHmm, seq: &[usize]) -> Result<f64> {
        Ok(self.score(model.normalized_log_likelihood(seq)?))
    }

    /// Whether `seq` is recognised: its score is above [`PAPER_THRESHOLD`].
    ///
    /// # Errors
    /// As [`DiscreteHmm::log_likelihood`].
    pub fn recognises(&self, model: &DiscreteHmm, seq: &[usize]) -> Result<bool> {
        Ok(self.score_sequence(model, seq)? > PAPER_THRESHOLD)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalisation_divides_by_length() {
        let m = DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![vec![0.25, 0.75]]).unwrap();
        let l = m.normalized_log_likelihood(&[0, 1, 1, 1]).unwrap();
        assert!((l - (0.25f64.ln() + 3.0 * 0.75f64.ln()) / 4.0).abs() < 1e-15);
    }

    #[test]
    fn the_training_data_scores_zero_and_a_random_symbol_minus_one() {
        // One state, uniform over M = 4 symbols except symbol 0.
        let m = DiscreteHmm::new(
            vec![1.0],
            vec![vec![1.0]],
            vec![vec![0.625, 0.125, 0.125, 0.125]],
        )
        .unwrap();
        let scale = PaperScale::from_training(&m, &[[0usize, 0, 0, 0]]).unwrap();
        assert!(scale.score_sequence(&m, &[0, 0]).unwrap().abs() < 1e-15);
        // 0.125 is 5 times less than 0.625: a score of −ln 5 / ln 4 per changed symbol, /T.
        let s = scale.score_sequence(&m, &[0, 1]).unwrap();
        assert!((s + 0.5 * 5f64.ln() / 4f64.ln()).abs() < 1e-12, "{s}");
        assert!(scale.recognises(&m, &[0, 0, 0, 1]).unwrap());
        assert!(!scale.recognises(&m, &[0, 1, 2, 3]).unwrap());
    }

    #[test]
    fn training_that_the_model_cannot_explain_is_an_error() {
        let m = DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![vec![1.0, 0.0]]).unwrap();
        assert_eq!(
            PaperScale::from_training(&m, &[vec![0], vec![1]]),
            Err(HmmError::ZeroLikelihood { sequence: 1 })
        );
        assert_eq!(
            PaperScale::from_training::<Vec<usize>>(&m, &[]),
            Err(HmmError::NoSequences)
        );
    }

    #[test]
    fn a_single_symbol_model_scores_zero() {
        let m = DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![vec![1.0]]).unwrap();
        let scale = PaperScale::from_training(&m, &[[0usize]]).unwrap();
        assert_eq!(scale.score_sequence(&m, &[0, 0, 0]).unwrap(), 0.0);
    }
}
