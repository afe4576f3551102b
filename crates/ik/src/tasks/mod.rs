//! Tasks: each gives an error `e(q)` and its Jacobian `J = ∂e/∂q`, and asks for a step with
//! `J Δq ≈ −gain · e`. Weighted by a per-row weight `w`, a task becomes the QP objective
//! `½ ‖W (J Δq + gain · e)‖² + ½ μ ‖Δq‖²` with the Levenberg–Marquardt term
//! `μ = lm_damping · ‖W · gain · e‖²` (mink's convention), that is
//! `H += (WJ)ᵀ(WJ) + μ I` and `c += gain · (WJ)ᵀ (W e)`. The solver only sums these.

mod damping;
mod orientation;
mod position;
mod posture;

pub use damping::{DAMPING_WEIGHT, DampingTask};
pub use orientation::{ORIENTATION_GAIN, ORIENTATION_WEIGHT, OrientationTask};
pub use position::{POSITION_GAIN, POSITION_LM_DAMPING, POSITION_WEIGHT, PositionTask};
pub use posture::{POSTURE_GAIN, POSTURE_WEIGHT, PostureTask};

use nalgebra::{DMatrix, DVector};

use crate::error::IkError;
use crate::state::State;

/// A term of the IK objective: an error, its Jacobian and per-row weights.
pub trait Task {
    /// Number of error rows for a chain of `dof` joints.
    fn dim(&self, dof: usize) -> usize;

    /// The site whose frame the task reads, if any.
    fn site(&self) -> Option<usize> {
        None
    }

    /// Fraction of the error the task asks to remove in one step, in `[0, 1]`.
    fn gain(&self) -> f64;

    /// Levenberg–Marquardt factor: adds `lm_damping · ‖W · gain · e‖² · I` to the Hessian.
    fn lm_damping(&self) -> f64 {
        0.0
    }

    /// Checks the task's parameters against the problem shape.
    ///
    /// # Errors
    /// [`IkError::DimensionMismatch`], [`IkError::NonFinite`] or [`IkError::InvalidParameter`].
    fn validate(&self, dof: usize) -> Result<(), IkError>;

    /// Fills `terms.error`, `terms.jacobian` and `terms.weight` for the current state.
    fn evaluate(&self, state: &State<'_>, terms: &mut TaskTerms);
}

/// Scratch for one task's error (`dim`), Jacobian (`dim × dof`) and weights (`dim`).
#[derive(Debug, Clone)]
pub struct TaskTerms {
    /// Task error `e(q)`.
    pub error: DVector<f64>,
    /// Task Jacobian `∂e/∂q`.
    pub jacobian: DMatrix<f64>,
    /// Per-row weights (the diagonal of `W`).
    pub weight: DVector<f64>,
}

impl TaskTerms {
    /// Zeroed terms of the given size.
    pub fn new(dim: usize, dof: usize) -> Self {
        Self {
            error: DVector::zeros(dim),
            jacobian: DMatrix::zeros(dim, dof),
            weight: DVector::zeros(dim),
        }
    }

    /// Adds this task's `(H, c)` to the objective. Scales the terms by `W` in place.
    pub fn add_objective(
        &mut self,
        gain: f64,
        lm_damping: f64,
        h: &mut DMatrix<f64>,
        c: &mut DVector<f64>,
    ) {
        for (r, &w) in self.weight.iter().enumerate() {
            self.jacobian.row_mut(r).scale_mut(w);
            self.error[r] *= w;
        }
        if self.is_square_diagonal() {
            // A diagonal Jacobian (the posture and damping tasks): JᵀJ and Jᵀe have one term
            // an entry. What `gemm_tr`/`gemv_tr` add besides it are products with a zero,
            // which leave every entry's bits as they are (the objective starts at +0, so no
            // entry is −0 for an added ±0 to flip), so this is their result with n² fewer
            // multiplications each.
            for i in 0..self.jacobian.nrows() {
                let d = self.jacobian[(i, i)];
                h[(i, i)] += d * d;
                c[i] += gain * (d * self.error[i]);
            }
        } else {
            h.gemm_tr(1.0, &self.jacobian, &self.jacobian, 1.0);
            c.gemv_tr(gain, &self.jacobian, &self.error, 1.0);
        }
        let mu = lm_damping * gain * gain * self.error.norm_squared();
        if mu > 0.0 {
            for i in 0..h.nrows() {
                h[(i, i)] += mu;
            }
        }
    }
}

impl TaskTerms {
    /// Whether the Jacobian is square with zeros off its diagonal.
    fn is_square_diagonal(&self) -> bool {
        let j = &self.jacobian;
        j.nrows() == j.ncols()
            && (0..j.ncols()).all(|c| (0..j.nrows()).all(|r| r == c || j[(r, c)] == 0.0))
    }
}

/// Validates the common task parameters; `names` are the weight's, gain's and LM factor's.
pub(crate) fn validate_weight_gain(
    names: [&'static str; 3],
    weight: f64,
    gain: f64,
    lm_damping: f64,
) -> Result<(), IkError> {
    use crate::error::check_param;
    check_param(
        names[0],
        weight,
        weight.is_finite() && weight >= 0.0,
        ">= 0",
    )?;
    check_param(names[1], gain, (0.0..=1.0).contains(&gain), "in [0, 1]")?;
    check_param(
        names[2],
        lm_damping,
        lm_damping.is_finite() && lm_damping >= 0.0,
        ">= 0",
    )
}
