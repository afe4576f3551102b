//! One tick and the iterative solve loop, shared by [`QpIk`](crate::QpIk) and
//! [`PseudoInverseIk`](crate::PseudoInverseIk).

use nalgebra::Vector3;

use crate::error::{IkError, check_param};
use crate::kinematics::{Kinematics, validate_q};

/// Default step duration: 10 ms, the agent's 100 Hz control step (`docs/ARCHITECTURE.md`). `solve_to` uses
/// it too, so that "iterations to 1 mm" are control ticks under the velocity limits.
pub const DEFAULT_DT: f64 = 0.01;

/// Default reach tolerance: 1 mm, the accuracy the issue asks of a reach.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;

/// Default iteration budget of `solve_to`: 500 ticks (5 s of control at [`DEFAULT_DT`]); the
/// slowest of the 200 random reaches in `tests/reach.rs` needs 42, and the test asserts it
/// needs under half of the budget.
pub const DEFAULT_MAX_ITERATIONS: usize = 500;

/// Outcome of one tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StepStatus {
    /// `dq` is the solution of the tick's problem.
    Solved,
    /// The limits cannot all hold (e.g. a joint outside its margined range that the velocity
    /// limit does not let back in one step); `dq` is zero.
    Infeasible,
    /// The QP solver stopped without a solution (iteration limit, numerical trouble); `dq` is
    /// zero.
    SolverFailed,
}

/// Result of one tick: the step and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct IkStep {
    /// Joint step (rad), to add to `q`.
    pub dq: Vec<f64>,
    /// Outcome.
    pub status: StepStatus,
    /// Largest site-to-target distance (m) at the `q` the step was computed from.
    pub residual: f64,
    /// Interior-point iterations of the QP (0 for the pseudo-inverse).
    pub qp_iterations: u32,
    /// Largest change (rad) made by enforcing single-joint rows (joint position and velocity
    /// limits) exactly after the QP solve; bounded by the solver's feasibility tolerance.
    pub clipped: f64,
    /// Whether the QP step was polished onto its active set (exact optimum); `false` for
    /// the pseudo-inverse and for a step left as the interior-point solver returned it.
    pub polished: bool,
    /// Whether Clarabel's interior-point solve ran for this tick: `false` when the active-set
    /// solve from no active row reached the optimum first ([`QpIkOptions::fast_path`]), and
    /// for the pseudo-inverse.
    ///
    /// [`QpIkOptions::fast_path`]: crate::QpIkOptions::fast_path
    pub interior_point: bool,
}

/// Outcome of [`solve_to`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum IkStatus {
    /// Every position target is within the tolerance.
    Converged,
    /// The iteration budget ran out; `q` is the closest configuration visited.
    MaxIterations,
    /// A tick's limits could not all hold; `q` is the closest configuration visited.
    Infeasible,
    /// The QP solver failed in a tick; `q` is the closest configuration visited.
    SolverFailed,
}

/// Result of [`solve_to`].
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Outcome.
    pub status: IkStatus,
    /// Final configuration: the converged one, or else the closest to the targets visited.
    pub q: Vec<f64>,
    /// Ticks taken.
    pub iterations: usize,
    /// Largest site-to-target distance (m) at `q`.
    pub residual: f64,
    /// Largest joint-limit violation (rad) over every configuration visited, 0 if none.
    pub max_limit_violation: f64,
}

/// A differential IK method: one step toward the targets per tick.
pub trait DifferentialIk {
    /// Number of joints of the problem.
    fn dof(&self) -> usize;

    /// One tick: the step from `q` toward the position `targets` (one per position task),
    /// over a step of `dt` seconds.
    ///
    /// # Errors
    /// [`IkError`] for malformed input: wrong lengths, NaN, `dt <= 0`, a kinematics of another
    /// size, or a kinematics error.
    fn step<K: Kinematics + ?Sized>(
        &mut self,
        kin: &mut K,
        q: &[f64],
        targets: &[Vector3<f64>],
        dt: f64,
    ) -> Result<IkStep, IkError>;

    /// Largest site-to-target distance (m) at `q`, without computing a step.
    ///
    /// # Errors
    /// As for [`step`](Self::step).
    fn residual<K: Kinematics + ?Sized>(
        &mut self,
        kin: &mut K,
        q: &[f64],
        targets: &[Vector3<f64>],
    ) -> Result<f64, IkError>;
}

/// Largest amount (rad) by which `q` leaves the joint limits, 0 inside.
pub fn limit_violation(q: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
    q.iter()
        .zip(lower.iter().zip(upper))
        .map(|(&q, (&lo, &hi))| (lo - q).max(q - hi).max(0.0))
        .fold(0.0, f64::max)
}

/// Iterates `ik` from `q0` with ticks of `dt` until every target is within `tolerance` (m) or
/// `max_iterations` ticks are spent.
///
/// # Errors
/// [`IkError`] for malformed input (see [`DifferentialIk::step`]), or a `tolerance` that is not
/// finite and positive.
pub fn solve_to<I, K>(
    ik: &mut I,
    kin: &mut K,
    targets: &[Vector3<f64>],
    q0: &[f64],
    tolerance: f64,
    max_iterations: usize,
    dt: f64,
) -> Result<IkSolution, IkError>
where
    I: DifferentialIk + ?Sized,
    K: Kinematics + ?Sized,
{
    check_param(
        "tolerance",
        tolerance,
        tolerance.is_finite() && tolerance > 0.0,
        "finite and > 0",
    )?;
    validate_q(ik.dof(), q0)?;
    let mut q = q0.to_vec();
    let mut best_q = q.clone();
    let mut best_residual = f64::INFINITY;
    let mut violation = limit_violation(&q, kin.lower_limits(), kin.upper_limits());
    let finish = |status, q: Vec<f64>, iterations, residual, violation| IkSolution {
        status,
        q,
        iterations,
        residual,
        max_limit_violation: violation,
    };
    for iteration in 0..max_iterations {
        let step = ik.step(kin, &q, targets, dt)?;
        if step.residual < best_residual {
            best_residual = step.residual;
            best_q.copy_from_slice(&q);
        }
        if step.residual <= tolerance {
            return Ok(finish(
                IkStatus::Converged,
                q,
                iteration,
                step.residual,
                violation,
            ));
        }
        let status = match step.status {
            StepStatus::Solved => None,
            StepStatus::Infeasible => Some(IkStatus::Infeasible),
            StepStatus::SolverFailed => Some(IkStatus::SolverFailed),
        };
        if let Some(status) = status {
            return Ok(finish(status, best_q, iteration, best_residual, violation));
        }
        for (qi, dqi) in q.iter_mut().zip(&step.dq) {
            *qi += dqi;
        }
        violation = violation.max(limit_violation(&q, kin.lower_limits(), kin.upper_limits()));
    }
    let residual = ik.residual(kin, &q, targets)?;
    if residual <= tolerance {
        return Ok(finish(
            IkStatus::Converged,
            q,
            max_iterations,
            residual,
            violation,
        ));
    }
    if residual < best_residual {
        best_residual = residual;
        best_q = q;
    }
    Ok(finish(
        IkStatus::MaxIterations,
        best_q,
        max_iterations,
        best_residual,
        violation,
    ))
}
