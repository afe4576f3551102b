//! Site orientation task: turn a site (the hand's plate) toward a target orientation.

use nalgebra::Rotation3;

use super::{Task, TaskTerms, validate_weight_gain};
use crate::error::{IkError, check_finite};
use crate::so3::{left_jacobian_inverse, log};
use crate::state::State;

/// Weight of 1 rad of orientation error: 0.1, so that 1 rad costs as much as 10 cm of
/// position error (the plate is 13.6 cm long) and orientation yields to reaching when both
/// cannot hold. The posture pull leaves it ~1e-3 rad off at worst on reachable poses:
/// `tests/orientation.rs::orientation_task_converges`.
pub const ORIENTATION_WEIGHT: f64 = 0.1;

/// Orientation gain 1: a full step, like [`POSITION_GAIN`](super::POSITION_GAIN).
pub const ORIENTATION_GAIN: f64 = 1.0;

/// Turn `site` to `target`. The error is the world-frame rotation vector
/// `e = log(R · R_targetᵀ)`; its Jacobian is `J_l⁻¹(e) · jac_rot` with `J_l` the left
/// Jacobian of SO(3), so the task is exact to first order even for large errors.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationTask {
    /// Site index in the [`Kinematics`](crate::Kinematics).
    pub site: usize,
    /// Target orientation (world frame).
    pub target: Rotation3<f64>,
    /// Weight of 1 rad of error, the same about x, y, z.
    pub weight: f64,
    /// Fraction of the error to remove in one step, in `[0, 1]`.
    pub gain: f64,
    /// Levenberg–Marquardt factor, as for [`PositionTask`](super::PositionTask).
    pub lm_damping: f64,
}

impl OrientationTask {
    /// A task turning `site` toward `target` with the default weight and gain, no LM damping.
    pub fn new(site: usize, target: Rotation3<f64>) -> Self {
        Self {
            site,
            target,
            weight: ORIENTATION_WEIGHT,
            gain: ORIENTATION_GAIN,
            lm_damping: 0.0,
        }
    }
}

impl Task for OrientationTask {
    fn dim(&self, _dof: usize) -> usize {
        3
    }

    fn site(&self) -> Option<usize> {
        Some(self.site)
    }

    fn gain(&self) -> f64 {
        self.gain
    }

    fn lm_damping(&self) -> f64 {
        self.lm_damping
    }

    fn validate(&self, _dof: usize) -> Result<(), IkError> {
        check_finite("OrientationTask::target", self.target.matrix().as_slice())?;
        validate_weight_gain(
            [
                "OrientationTask::weight",
                "OrientationTask::gain",
                "OrientationTask::lm_damping",
            ],
            self.weight,
            self.gain,
            self.lm_damping,
        )
    }

    fn evaluate(&self, state: &State<'_>, terms: &mut TaskTerms) {
        terms.weight.fill(self.weight);
        match state.frames.get(self.site) {
            Some(frame) => {
                let phi = log(&(frame.rotation * self.target.matrix().transpose()));
                terms.error.copy_from(&phi);
                terms
                    .jacobian
                    .copy_from(&(left_jacobian_inverse(&phi) * &frame.jac_rot));
            }
            None => {
                terms.error.fill(0.0);
                terms.jacobian.fill(0.0);
            }
        }
    }
}
