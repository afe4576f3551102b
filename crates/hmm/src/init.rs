//! Starting points for Baum-Welch.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{HmmError, Result};
use crate::model::DiscreteHmm;
use crate::topology::Topology;

/// How [`BaumWelch::fit`](crate::BaumWelch::fit) builds its starting model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Init {
    /// Every allowed entry of a row equal. With an ergodic topology all states are then the
    /// same and Baum-Welch cannot tell them apart (a fixed point where every state emits the
    /// overall symbol frequencies); with a left-right topology the states differ by their
    /// position in time and training separates them.
    Uniform,
    /// Each row of π, A and B drawn uniformly from the simplex of its allowed entries
    /// (Dirichlet(1, …, 1)), from a `ChaCha8Rng` seeded with `seed`: the same seed gives the
    /// same model on every platform.
    Random {
        /// The seed.
        seed: u64,
    },
}

impl Init {
    /// The starting model for `topology` with `n_states` states and `n_symbols` symbols.
    ///
    /// # Errors
    /// [`HmmError::ZeroStates`], [`HmmError::ZeroSymbols`], or [`HmmError::InvalidSetting`] for
    /// a bad topology.
    pub fn model(
        &self,
        topology: Topology,
        n_states: usize,
        n_symbols: usize,
    ) -> Result<DiscreteHmm> {
        topology.validate()?;
        if n_states == 0 {
            return Err(HmmError::ZeroStates);
        }
        if n_symbols == 0 {
            return Err(HmmError::ZeroSymbols);
        }
        let mut draw: Box<dyn FnMut() -> f64> = match *self {
            Init::Uniform => Box::new(|| 1.0),
            Init::Random { seed } => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                // An Exp(1) draw per entry, normalised per row, is a Dirichlet(1) row; the
                // smallest positive f64 keeps a draw of exactly 0 from emptying a row.
                Box::new(move || f64::MIN_POSITIVE - (1.0 - rng.random::<f64>()).ln())
            }
        };
        let mut row = |mask: &mut dyn Iterator<Item = bool>| -> Vec<f64> {
            let mut r: Vec<f64> = mask.map(|ok| if ok { draw() } else { 0.0 }).collect();
            let s: f64 = r.iter().sum();
            r.iter_mut().for_each(|x| *x /= s);
            r
        };
        let initial = row(&mut topology.initial_mask(n_states).into_iter());
        let mask = topology.transition_mask(n_states);
        let transition: Vec<f64> = mask
            .chunks(n_states)
            .flat_map(|r| row(&mut r.iter().copied()))
            .collect();
        let emission: Vec<f64> = (0..n_states)
            .flat_map(|_| row(&mut std::iter::repeat_n(true, n_symbols)))
            .collect();
        DiscreteHmm::from_flat(n_states, n_symbols, initial, transition, emission)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_left_right_respects_the_band() {
        let m = Init::Uniform
            .model(Topology::LeftRight { max_jump: 1 }, 3, 4)
            .unwrap();
        assert_eq!(m.initial(), [1.0, 0.0, 0.0]);
        assert_eq!(
            m.transition(),
            [0.5, 0.5, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0, 1.0]
        );
        assert!(m.emission().iter().all(|&b| b == 0.25));
    }

    #[test]
    fn random_is_seeded_and_respects_the_topology() {
        let t = Topology::LeftRight { max_jump: 2 };
        let a = Init::Random { seed: 3 }.model(t, 5, 3).unwrap();
        let b = Init::Random { seed: 3 }.model(t, 5, 3).unwrap();
        let c = Init::Random { seed: 4 }.model(t, 5, 3).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(t.check(&a).is_ok());
        assert!(a.transition()[1] > 0.0 && a.emission().iter().all(|&x| x > 0.0));
    }

    #[test]
    fn zero_sizes_are_errors() {
        assert_eq!(
            Init::Uniform.model(Topology::Ergodic, 0, 3),
            Err(HmmError::ZeroStates)
        );
        assert_eq!(
            Init::Uniform.model(Topology::Ergodic, 3, 0),
            Err(HmmError::ZeroSymbols)
        );
    }
}
