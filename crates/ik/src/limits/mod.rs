//! Limits: each gives linear inequalities on the step `Δq`, as general rows `G Δq ≤ h` and/or
//! per-joint bounds `lo ≤ Δq ≤ hi` (the two forms qpsolvers' problems take). Which rows and
//! which bounds exist is fixed for the problem shape, so the QP can be updated in place. The
//! solver only intersects the bounds and stacks the rows.

mod half_space;
mod position;
mod velocity;

pub use half_space::{HALF_SPACE_GAIN, SiteHalfSpace, TABLE_MARGIN};
pub use position::{JOINT_LIMIT_GAIN, JOINT_LIMIT_MARGIN, JointPositionLimit};
pub use velocity::{DEFAULT_MAX_JOINT_VELOCITY, VelocityLimit};

use nalgebra::{DMatrixViewMut, DVectorViewMut};

use crate::error::IkError;
use crate::state::State;

/// The fixed part of a problem: number of joints and joint limits.
#[derive(Debug, Clone, Copy)]
pub struct Shape<'a> {
    /// Number of joints.
    pub dof: usize,
    /// Lower joint limits (rad).
    pub lower: &'a [f64],
    /// Upper joint limits (rad).
    pub upper: &'a [f64],
}

/// Which joints a limit bounds, fixed for the shape.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BoundedJoints {
    /// `below[j]`: the limit gives a finite lower bound on `Δq_j`.
    pub below: Vec<bool>,
    /// `above[j]`: the limit gives a finite upper bound on `Δq_j`.
    pub above: Vec<bool>,
}

impl BoundedJoints {
    /// No bound on any of `dof` joints.
    pub fn none(dof: usize) -> Self {
        Self {
            below: vec![false; dof],
            above: vec![false; dof],
        }
    }
}

/// Linear inequalities on the step: rows `G Δq ≤ h` and bounds `lo ≤ Δq ≤ hi`.
pub trait Limit {
    /// Checks the limit's parameters against the problem shape.
    ///
    /// # Errors
    /// [`IkError::DimensionMismatch`], [`IkError::NonFinite`] or [`IkError::InvalidParameter`].
    fn validate(&self, shape: &Shape<'_>) -> Result<(), IkError>;

    /// The site whose frame the limit reads, if any.
    fn site(&self) -> Option<usize> {
        None
    }

    /// Number of general rows of `G`.
    fn rows(&self, shape: &Shape<'_>) -> usize {
        let _ = shape;
        0
    }

    /// Structural non-zeros `(row, column)` of `G`, in any order.
    fn pattern(&self, shape: &Shape<'_>) -> Vec<(usize, usize)> {
        let _ = shape;
        Vec::new()
    }

    /// Fills `g` (`rows × dof`; only pattern entries are read) and `h` (`rows`).
    fn evaluate(&self, state: &State<'_>, g: DMatrixViewMut<'_, f64>, h: DVectorViewMut<'_, f64>) {
        let _ = (state, g, h);
    }

    /// The joints this limit bounds.
    fn bounded_joints(&self, shape: &Shape<'_>) -> BoundedJoints {
        BoundedJoints::none(shape.dof)
    }

    /// Tightens the bounds on `Δq` for the joints in [`bounded_joints`](Self::bounded_joints):
    /// `lo[j] = max(lo[j], ·)`, `hi[j] = min(hi[j], ·)`.
    fn tighten_bounds(&self, state: &State<'_>, lo: &mut [f64], hi: &mut [f64]) {
        let _ = (state, lo, hi);
    }
}
