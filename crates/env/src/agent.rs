//! The imitator's side of the benchmark: the [`Agent`] trait (what an imitator under evaluation
//! gets and returns), [`PrivilegedAgent`] (reference agents that take the ground truth), and
//! [`Discovery`], what an agent reports it found.
//!
//! An [`Agent`] never receives the [`Env`](crate::Env): it gets the [`Observed`] view once per
//! episode and an [`Observation`] per step, as the paper's robot did. The episode runner and
//! the benchmark harness live in the `imitgym-agents` crate.

use std::collections::BTreeMap;

use imitgym_sim::Simulation;
use serde::{Deserialize, Serialize};

use crate::env::Reproduction;
use crate::gesture::Letter;
use crate::invariant::Invariant;
use crate::observed::{GroundTruth, Observed};
use crate::spaces::{Action, Observation};
use crate::task::StrategyKind;

/// The error an agent may return: any error type (the harness records its message with the
/// agent's name and the step).
pub type AgentError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// An imitator under evaluation.
///
/// Once per episode, after the reset, [`observe`](Agent::observe) gets the demonstrations as
/// perceived ([`Observed`]) and the first observation; then [`act`](Agent::act) is called at
/// every control step until the episode ends; then [`report`](Agent::report) says what the
/// agent discovered. An agent that reports nothing counts as wrong in the retrieval error.
pub trait Agent: Send {
    /// Watches the demonstrations of a new episode.
    fn observe(&mut self, observed: &Observed, first: &Observation) -> Result<(), AgentError>;
    /// The action for this observation.
    fn act(&mut self, observation: &Observation) -> Result<Action, AgentError>;
    /// What the agent discovered in this episode's demonstrations.
    fn report(&self) -> Option<Discovery>;
    /// Sees the reproduction's own recording D′ at the end of the episode (before
    /// [`report`](Agent::report)), e.g. to compute the paper's metric J between D and D′.
    /// The default does nothing.
    fn finish(&mut self, reproduction: &Reproduction) -> Result<(), AgentError> {
        let _ = reproduction;
        Ok(())
    }
}

/// A reference agent that is given the ground truth and the simulator (to rehearse on a copy
/// of the world): an oracle, a ceiling. Every report labels its results privileged.
pub trait PrivilegedAgent: Send {
    /// Watches a new episode, knowing its truth; `world` is the reproduction scene as it is now.
    fn observe(
        &mut self,
        observed: &Observed,
        truth: &GroundTruth,
        world: &Simulation,
        first: &Observation,
    ) -> Result<(), AgentError>;
    /// The action for this observation.
    fn act(&mut self, observation: &Observation) -> Result<Action, AgentError>;
    /// What the agent reports (an oracle reports the truth).
    fn report(&self) -> Option<Discovery>;
}

/// A recognised gesture: one of the known letters, or a new one (no model passed the
/// recognition threshold).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Recognition {
    /// A known letter.
    Letter(Letter),
    /// None of the known gestures: a new model was made.
    New,
}

/// The probability of each of the paper's strategies in one episode (eq. 5–8 for s11, s21,
/// s31, s32, and the agent's own definitions for s12 and s4).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StrategyProbabilities {
    /// P(s11): move one specific box.
    pub s11: f64,
    /// P(s12): move the boxes in a specific sequence.
    pub s12: f64,
    /// P(s21): move the boxes in a specific direction.
    pub s21: f64,
    /// P(s31): use one specific hand.
    pub s31: f64,
    /// P(s32): use the hand closest to the box.
    pub s32: f64,
    /// P(s4): reproduce a gesture.
    pub s4: f64,
}

impl StrategyProbabilities {
    /// The probability of `strategy` (0 for `discover`, which is not a strategy).
    pub fn get(&self, strategy: StrategyKind) -> f64 {
        match strategy {
            StrategyKind::S11 => self.s11,
            StrategyKind::S12 => self.s12,
            StrategyKind::S21 => self.s21,
            StrategyKind::S31 => self.s31,
            StrategyKind::S32 => self.s32,
            StrategyKind::S4 => self.s4,
            StrategyKind::Discover => 0.0,
        }
    }

    /// Sets the probability of `strategy` (ignored for `discover`).
    pub fn set(&mut self, strategy: StrategyKind, p: f64) {
        match strategy {
            StrategyKind::S11 => self.s11 = p,
            StrategyKind::S12 => self.s12 = p,
            StrategyKind::S21 => self.s21 = p,
            StrategyKind::S31 => self.s31 = p,
            StrategyKind::S32 => self.s32 = p,
            StrategyKind::S4 => self.s4 = p,
            StrategyKind::Discover => {}
        }
    }
}

/// What an agent reports it discovered in an episode's demonstrations.
///
/// The harness compares `strategy` and `invariant` with the ground truth: the retrieval error
/// (Table 1's "simulation retrieval") is the share of episodes in which either differs, or
/// in which the agent reported nothing.
///
/// It reads back from its JSON (every field optional, unknown fields an error), which is how an
/// agent written in another language reports: `{"strategy": "s21", "invariant": {"strategy":
/// "s21", "direction": 3}}`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Discovery {
    /// The strategy the agent found (s11 ... s4).
    pub strategy: Option<StrategyKind>,
    /// The invariant it found (for gestures, the letter it recognised).
    pub invariant: Option<Invariant>,
    /// For gestures: the recognised letter, or a new gesture.
    pub recognised: Option<Recognition>,
    /// The probability of each strategy.
    pub probabilities: Option<StrategyProbabilities>,
    /// Named weights of the metric (the paper's w_{1&2}, w_3 of eq. 2–3, ...).
    pub weights: BTreeMap<String, f64>,
    /// Named values of the metric J (eq. 1) the agent computed, if any.
    pub metric: BTreeMap<String, f64>,
    /// Strategies whose probability equalled the reported one's: the agent's tie rule chose.
    pub tied: Vec<StrategyKind>,
}

impl Discovery {
    /// A report of exactly this invariant (and its strategy), nothing else.
    pub fn of(invariant: Invariant) -> Self {
        let recognised = match invariant {
            Invariant::Letter(l) => Some(Recognition::Letter(l)),
            _ => None,
        };
        Discovery {
            strategy: Some(invariant.strategy()),
            invariant: Some(invariant),
            recognised,
            ..Discovery::default()
        }
    }

    /// Whether this report retrieves `truth`: the right strategy and the right invariant.
    pub fn retrieves(&self, truth: &Invariant) -> bool {
        self.strategy == Some(truth.strategy()) && self.invariant.as_ref() == Some(truth)
    }
}
