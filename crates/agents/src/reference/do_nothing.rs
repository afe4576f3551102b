//! The floor: hold the rest posture.

use imitgym_env::{Action, Agent, AgentError, Discovery, Observation, Observed};
use imitgym_sim::REST_POSTURE;

/// Holds the rest posture and reports nothing: 100 % on every task.
#[derive(Debug, Default)]
pub struct DoNothingAgent {
    hold: Vec<f64>,
}

impl Agent for DoNothingAgent {
    fn observe(&mut self, observed: &Observed, _: &Observation) -> Result<(), AgentError> {
        self.hold = observed.normalize_joint_position(&REST_POSTURE);
        Ok(())
    }

    fn act(&mut self, _: &Observation) -> Result<Action, AgentError> {
        Ok(Action::JointPosition(self.hold.clone()))
    }

    fn report(&self) -> Option<Discovery> {
        None
    }
}
