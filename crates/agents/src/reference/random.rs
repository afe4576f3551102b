//! Random joint targets.

use imitgym_env::{Action, Agent, AgentError, Discovery, Observation, Observed};
use imitgym_sim::N_JOINTS;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How long each random joint target is aimed at (s): the reference moves linearly from one
/// target to the next over this time, so that the arm sweeps the workspace instead of
/// trembling in place (a new target every 10 ms step would average out to a standstill).
pub const RANDOM_HOLD_S: f64 = 0.5;

/// Seeded random joint targets, uniform over each joint's range, a new one every
/// [`RANDOM_HOLD_S`]; reports nothing.
#[derive(Debug)]
pub struct RandomAgent {
    rng: ChaCha8Rng,
    from: Vec<f64>,
    to: Vec<f64>,
    per_target: usize,
    k: usize,
}

impl RandomAgent {
    /// An agent drawing from `seed` (its own: it is not the episode's).
    pub fn new(seed: u64) -> Self {
        RandomAgent {
            rng: ChaCha8Rng::seed_from_u64(seed),
            from: Vec::new(),
            to: Vec::new(),
            per_target: 1,
            k: 0,
        }
    }

    fn draw(&mut self) -> Vec<f64> {
        (0..N_JOINTS)
            .map(|_| self.rng.random_range(-1.0..=1.0))
            .collect()
    }
}

impl Agent for RandomAgent {
    fn observe(&mut self, observed: &Observed, first: &Observation) -> Result<(), AgentError> {
        self.per_target = ((RANDOM_HOLD_S / observed.dt).round() as usize).max(1);
        self.from = observed.normalize_joint_position(&first.joint_pos);
        self.to = self.draw();
        self.k = 0;
        Ok(())
    }

    fn act(&mut self, _: &Observation) -> Result<Action, AgentError> {
        self.k += 1;
        if self.k > self.per_target {
            self.k = 1;
            self.from = std::mem::take(&mut self.to);
            self.to = self.draw();
        }
        let f = self.k as f64 / self.per_target as f64;
        let a = self
            .from
            .iter()
            .zip(&self.to)
            .map(|(x, y)| x + f * (y - x))
            .collect();
        Ok(Action::JointPosition(a))
    }

    fn report(&self) -> Option<Discovery> {
        None
    }
}
