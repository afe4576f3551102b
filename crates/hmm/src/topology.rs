//! Which transitions a model may have: ergodic (all) or left-right (Bakis).
//!
//! Baum-Welch keeps a zero transition at zero (its expected count is zero), and
//! [`BaumWelch`](crate::BaumWelch) adds its pseudo-counts only to the entries the topology
//! allows, so the zeros of the topology survive training.

use serde::{Deserialize, Serialize};

use crate::error::{HmmError, Parameter, Result};
use crate::model::DiscreteHmm;

/// The transition structure of a model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum Topology {
    /// Every state may follow every state, and every state may start.
    Ergodic,
    /// Left-right (Bakis) model (Rabiner 1989, Section IV-A): a_ij = 0 for j < i and for
    /// j > i + `max_jump`, and the model starts in state 0 (π = (1, 0, …, 0)). The last state
    /// is absorbing. Suits trajectories cut into consecutive time intervals, as the paper's
    /// gestures are.
    LeftRight {
        /// The largest forward jump j − i allowed; at least 1.
        max_jump: usize,
    },
}

impl Topology {
    /// Checks the topology's own setting (`max_jump ≥ 1`).
    ///
    /// # Errors
    /// [`HmmError::InvalidSetting`].
    pub fn validate(&self) -> Result<()> {
        match *self {
            Topology::LeftRight { max_jump: 0 } => Err(HmmError::InvalidSetting {
                name: "max_jump",
                value: 0.0,
                reason: "a left-right model needs a maximum jump of at least 1",
            }),
            _ => Ok(()),
        }
    }

    /// Whether the topology allows the transition `i → j`.
    pub fn allows_transition(&self, i: usize, j: usize) -> bool {
        match *self {
            Topology::Ergodic => true,
            Topology::LeftRight { max_jump } => j >= i && j - i <= max_jump,
        }
    }

    /// Whether the topology allows the model to start in state `i`.
    pub fn allows_start(&self, i: usize) -> bool {
        match self {
            Topology::Ergodic => true,
            Topology::LeftRight { .. } => i == 0,
        }
    }

    /// Row-major `n_states²` mask of the allowed transitions.
    pub fn transition_mask(&self, n_states: usize) -> Vec<bool> {
        (0..n_states * n_states)
            .map(|ij| self.allows_transition(ij / n_states, ij % n_states))
            .collect()
    }

    /// Mask of the allowed starting states.
    pub fn initial_mask(&self, n_states: usize) -> Vec<bool> {
        (0..n_states).map(|i| self.allows_start(i)).collect()
    }

    /// Checks that `model` puts no probability where the topology forbids it.
    ///
    /// # Errors
    /// [`HmmError::InvalidSetting`] for a bad topology, [`HmmError::TopologyViolation`] for the
    /// first forbidden non-zero entry.
    pub fn check(&self, model: &DiscreteHmm) -> Result<()> {
        self.validate()?;
        let n = model.n_states();
        if let Some(i) = (0..n).find(|&i| !self.allows_start(i) && model.initial()[i] != 0.0) {
            return Err(HmmError::TopologyViolation {
                parameter: Parameter::Initial,
                row: 0,
                col: i,
                value: model.initial()[i],
            });
        }
        let a = model.transition();
        if let Some(ij) =
            (0..n * n).find(|&ij| !self.allows_transition(ij / n, ij % n) && a[ij] != 0.0)
        {
            return Err(HmmError::TopologyViolation {
                parameter: Parameter::Transition,
                row: ij / n,
                col: ij % n,
                value: a[ij],
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn left_right_band() {
        let t = Topology::LeftRight { max_jump: 2 };
        let mask = t.transition_mask(4);
        #[rustfmt::skip]
        let expected = [
            true, true, true, false,
            false, true, true, true,
            false, false, true, true,
            false, false, false, true,
        ];
        assert_eq!(mask, expected);
        assert_eq!(t.initial_mask(3), [true, false, false]);
        assert!(Topology::Ergodic.transition_mask(3).iter().all(|&b| b));
    }

    #[test]
    fn zero_jump_is_an_error() {
        assert!(matches!(
            Topology::LeftRight { max_jump: 0 }.validate(),
            Err(HmmError::InvalidSetting {
                name: "max_jump",
                ..
            })
        ));
    }

    #[test]
    fn check_finds_forbidden_mass() {
        let m = DiscreteHmm::new(
            vec![1.0, 0.0],
            vec![vec![0.5, 0.5], vec![0.1, 0.9]],
            vec![vec![1.0], vec![1.0]],
        )
        .unwrap();
        assert!(Topology::Ergodic.check(&m).is_ok());
        assert_eq!(
            Topology::LeftRight { max_jump: 1 }.check(&m),
            Err(HmmError::TopologyViolation {
                parameter: Parameter::Transition,
                row: 1,
                col: 0,
                value: 0.1
            })
        );
        let m2 = DiscreteHmm::new(
            vec![0.5, 0.5],
            vec![vec![0.5, 0.5], vec![0.0, 1.0]],
            vec![vec![1.0], vec![1.0]],
        )
        .unwrap();
        assert!(matches!(
            Topology::LeftRight { max_jump: 1 }.check(&m2),
            Err(HmmError::TopologyViolation {
                parameter: Parameter::Initial,
                col: 1,
                ..
            })
        ));
    }
}
