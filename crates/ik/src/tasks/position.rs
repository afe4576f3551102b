//! Site position task: bring a site to a 3-D target.

use nalgebra::Vector3;

use super::{Task, TaskTerms, validate_weight_gain};
use crate::error::{IkError, check_finite};
use crate::state::State;

/// Weight of 1 m of position error: the unit of the objective, every other weight is relative
/// to it. Convergence with it is measured by `tests/reach.rs::qp_reaches_200_random_targets`.
pub const POSITION_WEIGHT: f64 = 1.0;

/// Position gain 1: a full Gauss–Newton step per tick, as in mink's default. The velocity and
/// joint limits bound the step instead; `tests/reach.rs` measures convergence with it.
pub const POSITION_GAIN: f64 = 1.0;

/// Levenberg–Marquardt factor of the position task: `μ = 0.1 · ‖e‖²` (e in m) is 0.025 for a
/// 0.5 m error, about the smallest squared singular value of the DB arm's position Jacobian
/// at rest (0.026 m²), so far targets take shorter, better-conditioned steps; it vanishes at
/// the target, so it does not bias the solution. With the default velocity limit bounding the
/// step it changes nothing measurable (the same iteration counts for 0, 0.1 and 1); without
/// one it is what keeps every reach converging:
/// `tests/reach.rs::lm_damping_reaches_all_targets_without_velocity_limits`.
pub const POSITION_LM_DAMPING: f64 = 0.1;

/// Bring `site` to `target` (world frame, m). The error is `p − target`, the Jacobian the
/// site's translational Jacobian.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionTask {
    /// Site index in the [`Kinematics`](crate::Kinematics).
    pub site: usize,
    /// Target position (m); [`QpIk::step`](crate::QpIk::step) overwrites it every tick.
    pub target: Vector3<f64>,
    /// Weight of 1 m of error, the same on x, y, z.
    pub weight: f64,
    /// Fraction of the error to remove in one step, in `[0, 1]`.
    pub gain: f64,
    /// Levenberg–Marquardt factor (see [`POSITION_LM_DAMPING`]).
    pub lm_damping: f64,
}

impl PositionTask {
    /// A task on `site` with the default weight, gain and damping; the target is set per tick.
    pub fn new(site: usize) -> Self {
        Self {
            site,
            target: Vector3::zeros(),
            weight: POSITION_WEIGHT,
            gain: POSITION_GAIN,
            lm_damping: POSITION_LM_DAMPING,
        }
    }
}

impl Task for PositionTask {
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
        check_finite("PositionTask::target", self.target.as_slice())?;
        validate_weight_gain(
            [
                "PositionTask::weight",
                "PositionTask::gain",
                "PositionTask::lm_damping",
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
                terms.error.copy_from(&(frame.position - self.target));
                terms.jacobian.copy_from(&frame.jac_pos);
            }
            // The solver computes the frame of every task's site; this arm is unreachable
            // and leaves the task inert rather than panicking.
            None => {
                terms.error.fill(0.0);
                terms.jacobian.fill(0.0);
            }
        }
    }
}
