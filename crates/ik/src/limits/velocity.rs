//! Joint velocity limits over the step: `|Δq_i| ≤ v_max,i · dt`.

use super::{BoundedJoints, Limit, Shape};
use crate::error::{IkError, check_len, check_param};
use crate::state::State;

/// Default joint speed limit, 4 rad/s. DB's joint speed limits are not published; human
/// shoulder and elbow speeds in fast reaching peak around 3–5 rad/s, so 4 rad/s keeps the
/// imitator's moves human-like without making ordinary reaches velocity-bound for long.
/// At the 10 ms control step it is 0.04 rad per tick; `tests/reach.rs` measures the iterations
/// to 1 mm under it (median 17, max 42 ticks from rest on the 7-DOF arm).
pub const DEFAULT_MAX_JOINT_VELOCITY: f64 = 4.0;

/// Bounds `−v_max,i · dt ≤ Δq_i ≤ v_max,i · dt` on every joint.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityLimit {
    /// Maximum speed of each joint (rad/s), finite and `> 0`.
    pub max_velocity: Vec<f64>,
}

impl VelocityLimit {
    /// The same speed limit on all `dof` joints.
    pub fn uniform(dof: usize, max_velocity: f64) -> Self {
        Self {
            max_velocity: vec![max_velocity; dof],
        }
    }
}

impl Limit for VelocityLimit {
    fn validate(&self, shape: &Shape<'_>) -> Result<(), IkError> {
        check_len(
            "VelocityLimit::max_velocity",
            shape.dof,
            self.max_velocity.len(),
        )?;
        for &v in &self.max_velocity {
            check_param(
                "VelocityLimit::max_velocity",
                v,
                v.is_finite() && v > 0.0,
                "finite and > 0",
            )?;
        }
        Ok(())
    }

    fn bounded_joints(&self, shape: &Shape<'_>) -> BoundedJoints {
        BoundedJoints {
            below: vec![true; shape.dof],
            above: vec![true; shape.dof],
        }
    }

    fn tighten_bounds(&self, state: &State<'_>, lo: &mut [f64], hi: &mut [f64]) {
        for (j, &v) in self.max_velocity.iter().enumerate() {
            lo[j] = lo[j].max(-v * state.dt);
            hi[j] = hi[j].min(v * state.dt);
        }
    }
}
