//! Posture task: pull the joints toward a rest configuration (the paper's "distance to a set of
//! rest positions", here as a weighted QP term).

use super::{Task, TaskTerms, validate_weight_gain};
use crate::error::{IkError, check_finite, check_len};
use crate::state::State;

/// Weight of 1 rad of posture error: 1e-3 (H gets 1e-6 per joint, four orders below the DB
/// arm's smallest squared position singular value at rest, 0.026 m²), so the pull acts almost
/// only in the null space of the hand task. Its steady-state bias on the hand,
/// ≈ w²·|q − q_rest| / σ_min, is 0.023 mm at worst on 20 random reaches, far below the 1 mm
/// tolerance: `tests/reach.rs::posture_pull_does_not_bias_the_reach` (asserts < 0.1 mm).
pub const POSTURE_WEIGHT: f64 = 1e-3;

/// Posture gain 1: the whole posture error is offered every tick; the small weight decides how
/// much of it is taken.
pub const POSTURE_GAIN: f64 = 1.0;

/// Pull `q` toward `rest` with per-joint weights. Error `q − rest`, Jacobian `I`.
#[derive(Debug, Clone, PartialEq)]
pub struct PostureTask {
    /// Rest configuration (rad), one entry per joint.
    pub rest: Vec<f64>,
    /// Per-joint weights, one entry per joint.
    pub weights: Vec<f64>,
    /// Fraction of the error to remove in one step, in `[0, 1]`.
    pub gain: f64,
}

impl PostureTask {
    /// Pull toward `rest` with [`POSTURE_WEIGHT`] on every joint.
    pub fn new(rest: Vec<f64>) -> Self {
        let weights = vec![POSTURE_WEIGHT; rest.len()];
        Self {
            rest,
            weights,
            gain: POSTURE_GAIN,
        }
    }
}

impl Task for PostureTask {
    fn dim(&self, dof: usize) -> usize {
        dof
    }

    fn gain(&self) -> f64 {
        self.gain
    }

    fn validate(&self, dof: usize) -> Result<(), IkError> {
        check_len("PostureTask::rest", dof, self.rest.len())?;
        check_len("PostureTask::weights", dof, self.weights.len())?;
        check_finite("PostureTask::rest", &self.rest)?;
        for &w in &self.weights {
            crate::error::check_param(
                "PostureTask::weights",
                w,
                w.is_finite() && w >= 0.0,
                "weight >= 0",
            )?;
        }
        validate_weight_gain(
            [
                "PostureTask::weights",
                "PostureTask::gain",
                "PostureTask::lm_damping",
            ],
            0.0,
            self.gain,
            0.0,
        )
    }

    fn evaluate(&self, state: &State<'_>, terms: &mut TaskTerms) {
        terms.jacobian.fill_with_identity();
        for (i, (&q, &rest)) in state.q.iter().zip(&self.rest).enumerate() {
            terms.error[i] = q - rest;
            terms.weight[i] = self.weights[i];
        }
    }
}
