//! Damping task: a constant penalty on the step `Δq` (Tikhonov regularisation).
//!
//! The error-scaled, Levenberg–Marquardt part of the damping lives in each task's
//! `lm_damping` (mink's convention), where the task's own error is at hand.

use super::{Task, TaskTerms, validate_weight_gain};
use crate::error::IkError;
use crate::state::State;

/// Weight of 1 rad of step: 1e-2, so `H += 1e-4 · I`. It keeps `H` positive definite without a
/// posture task (which the active-set polish needs) and bounds the step at singular
/// configurations (arm stretched), while slowing convergence by under 0.4 % at the DB arm's
/// rest (σ²_min = 0.026 m²). Being a penalty on `Δq`, not on `q`, it does not bias the
/// converged solution. Measured by `tests/reach.rs::out_of_reach_target_ends_without_nan`
/// (stretched arm) and `tests/qp_properties.rs::unconstrained_problem_solves`.
pub const DAMPING_WEIGHT: f64 = 1e-2;

/// Penalise the step: error `0`, Jacobian `I`, so `H += weight² · I`, `c += 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct DampingTask {
    /// Weight of 1 rad of step, the same on every joint.
    pub weight: f64,
}

impl Default for DampingTask {
    fn default() -> Self {
        Self {
            weight: DAMPING_WEIGHT,
        }
    }
}

impl Task for DampingTask {
    fn dim(&self, dof: usize) -> usize {
        dof
    }

    fn gain(&self) -> f64 {
        0.0
    }

    fn validate(&self, _dof: usize) -> Result<(), IkError> {
        validate_weight_gain(
            [
                "DampingTask::weight",
                "DampingTask::gain",
                "DampingTask::lm_damping",
            ],
            self.weight,
            0.0,
            0.0,
        )
    }

    fn evaluate(&self, _state: &State<'_>, terms: &mut TaskTerms) {
        terms.jacobian.fill_with_identity();
        terms.error.fill(0.0);
        terms.weight.fill(self.weight);
    }
}
