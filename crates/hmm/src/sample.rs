//! Drawing state and symbol sequences from a model.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::{HmmError, Result};
use crate::model::DiscreteHmm;

/// A state path with the symbols emitted along it, from [`DiscreteHmm::sample`] or
/// [`DiscreteHmm::most_likely_sequence`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Generated {
    /// The hidden states q_1..q_T.
    pub states: Vec<usize>,
    /// The symbols o_1..o_T.
    pub symbols: Vec<usize>,
    /// ln P(q, O | λ), the joint log-probability of both.
    pub log_probability: f64,
}

impl DiscreteHmm {
    /// Draws a state path and its symbols of length `len`.
    ///
    /// # Errors
    /// [`HmmError::ZeroLength`] if `len` is 0.
    pub fn sample<R: Rng + ?Sized>(&self, len: usize, rng: &mut R) -> Result<Generated> {
        if len == 0 {
            return Err(HmmError::ZeroLength);
        }
        let (n, m) = (self.n_states(), self.n_symbols());
        let mut states = Vec::with_capacity(len);
        let mut symbols = Vec::with_capacity(len);
        let mut q = draw(self.initial(), rng);
        for t in 0..len {
            if t > 0 {
                q = draw(&self.transition()[q * n..(q + 1) * n], rng);
            }
            states.push(q);
            symbols.push(draw(&self.emission()[q * m..(q + 1) * m], rng));
        }
        let log_probability = self.joint_log_probability(&states, &symbols)?;
        Ok(Generated {
            states,
            symbols,
            log_probability,
        })
    }
}

/// An index drawn from the distribution `p` (a validated row), never one of probability 0.
fn draw<R: Rng + ?Sized>(p: &[f64], rng: &mut R) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    let mut last_positive = 0;
    for (i, &x) in p.iter().enumerate() {
        if x > 0.0 {
            acc += x;
            last_positive = i;
            if u < acc {
                return i;
            }
        }
    }
    // The row sums to 1 within rounding; u fell into that rounding gap.
    last_positive
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn sampled_frequencies_follow_the_model() {
        let m = DiscreteHmm::new(
            vec![1.0, 0.0],
            vec![vec![0.8, 0.2], vec![0.0, 1.0]],
            vec![vec![0.9, 0.1, 0.0], vec![0.0, 0.25, 0.75]],
        )
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut first_symbol_zero = 0;
        let runs = 4000;
        for _ in 0..runs {
            let g = m.sample(6, &mut rng).unwrap();
            assert_eq!(g.states[0], 0);
            // State 1 is absorbing and state 0 never emits symbol 2.
            for t in 1..6 {
                assert!(g.states[t] >= g.states[t - 1]);
                assert!(g.states[t] == 1 || g.symbols[t] != 2);
            }
            assert!(g.log_probability.is_finite());
            first_symbol_zero += usize::from(g.symbols[0] == 0);
        }
        let f = first_symbol_zero as f64 / runs as f64;
        assert!((f - 0.9).abs() < 0.03, "{f}");
    }

    #[test]
    fn sampling_is_seeded() {
        let m = crate::Init::Random { seed: 5 }
            .model(crate::Topology::Ergodic, 3, 4)
            .unwrap();
        let a = m.sample(20, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
        let b = m.sample(20, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
        assert_eq!(a, b);
        assert_eq!(
            m.sample(0, &mut ChaCha8Rng::seed_from_u64(9)),
            Err(HmmError::ZeroLength)
        );
    }
}
