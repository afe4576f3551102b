//! Joint position limits with a safety margin and a gain (mink's `ConfigurationLimit`).

use super::{BoundedJoints, Limit, Shape};
use crate::error::{IkError, check_param};
use crate::state::State;

/// Keep joints 0.01 rad (0.57°) inside their range, so that tracking error in the simulated
/// controller does not push them onto MuJoCo's limit constraint. The joint limits hold with
/// this slack after every solve: `tests/qp_properties.rs::limits_hold_after_every_solve`.
pub const JOINT_LIMIT_MARGIN: f64 = 0.01;

/// Allow a joint to cover 95 % of its remaining distance to the (margined) limit in one step,
/// mink's default: approaching a limit slows down geometrically instead of stopping dead.
/// Measured with the margin by `tests/qp_properties.rs::limits_hold_after_every_solve`.
pub const JOINT_LIMIT_GAIN: f64 = 0.95;

/// Bounds `gain·(lower + margin − q) ≤ Δq ≤ gain·(upper − margin − q)` on every joint with a
/// finite limit; an infinite (unlimited) side gives no bound.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPositionLimit {
    /// Distance kept from each limit (rad), `>= 0`.
    pub margin: f64,
    /// Fraction of the remaining distance allowed per step, in `(0, 1]`.
    pub gain: f64,
}

impl Default for JointPositionLimit {
    fn default() -> Self {
        Self {
            margin: JOINT_LIMIT_MARGIN,
            gain: JOINT_LIMIT_GAIN,
        }
    }
}

impl Limit for JointPositionLimit {
    fn validate(&self, shape: &Shape<'_>) -> Result<(), IkError> {
        check_param(
            "JointPositionLimit::margin",
            self.margin,
            self.margin.is_finite() && self.margin >= 0.0,
            "margin >= 0",
        )?;
        check_param(
            "JointPositionLimit::gain",
            self.gain,
            self.gain > 0.0 && self.gain <= 1.0,
            "gain in (0, 1]",
        )?;
        for j in 0..shape.dof {
            let range = shape.upper[j] - shape.lower[j];
            check_param(
                "joint range (upper - lower) against 2 * JointPositionLimit::margin",
                range,
                range >= 2.0 * self.margin,
                "range >= 2 * margin",
            )?;
        }
        Ok(())
    }

    fn bounded_joints(&self, shape: &Shape<'_>) -> BoundedJoints {
        BoundedJoints {
            below: shape.lower.iter().map(|l| l.is_finite()).collect(),
            above: shape.upper.iter().map(|u| u.is_finite()).collect(),
        }
    }

    fn tighten_bounds(&self, state: &State<'_>, lo: &mut [f64], hi: &mut [f64]) {
        for (j, &q) in state.q.iter().enumerate() {
            if state.lower[j].is_finite() {
                lo[j] = lo[j].max(self.gain * (state.lower[j] + self.margin - q));
            }
            if state.upper[j].is_finite() {
                hi[j] = hi[j].min(self.gain * (state.upper[j] - self.margin - q));
            }
        }
    }
}
