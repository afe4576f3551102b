//! `PseudoInverseIk`: the paper's "pseudo-inverse with optimization" (footnote 1, after
//! Tevatia & Schaal 2000), kept as a baseline:
//! `Δq = J⁺ · gain · (x* − x) + (I − J⁺J) · k · (q_rest − q)` with the damped pseudo-inverse
//! `J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹`. It has no hard limits: that is its weakness, and
//! [`IkSolution::max_limit_violation`] measures it.

use nalgebra::{DMatrix, DVector, Vector3};

use crate::error::{IkError, check_param};
use crate::kinematics::Kinematics;
use crate::problem::IkProblem;
use crate::solve::{DEFAULT_DT, DifferentialIk, IkSolution, IkStep, StepStatus, solve_to};
use crate::state::Frames;

/// Damping λ of the pseudo-inverse: 0.01 m. `λ² = 1e-4` is under 0.4 % of the DB arm's
/// smallest squared position singular value at rest (0.026 m²), so away from singularities
/// the step is the plain pseudo-inverse, and near a singularity it bounds the step by
/// `|e| / (2λ)`. Measured by `tests/reach.rs::pseudo_inverse_baseline_is_measured`.
pub const PINV_DAMPING: f64 = 0.01;

/// Null-space gain k: each tick offers 10 % of the way back to the rest posture. Measured by
/// `tests/reach.rs::pseudo_inverse_baseline_is_measured` (converged targets, iterations).
pub const PINV_NULLSPACE_GAIN: f64 = 0.1;

/// Options of a [`PseudoInverseIk`].
#[derive(Debug, Clone, PartialEq)]
pub struct PseudoInverseOptions {
    /// Damping λ (m), `>= 0`.
    pub damping: f64,
    /// Null-space gain k per tick, in `[0, 1]`.
    pub nullspace_gain: f64,
    /// Tick duration passed to [`PseudoInverseIk::solve_to`]'s ticks (s); unused by the
    /// method itself, which has no velocity limit.
    pub solve_dt: f64,
}

impl Default for PseudoInverseOptions {
    fn default() -> Self {
        Self {
            damping: PINV_DAMPING,
            nullspace_gain: PINV_NULLSPACE_GAIN,
            solve_dt: DEFAULT_DT,
        }
    }
}

/// The damped pseudo-inverse with null-space pull to the rest posture.
#[derive(Debug, Clone)]
pub struct PseudoInverseIk {
    problem: IkProblem,
    options: PseudoInverseOptions,
    dof: usize,
    rest: Option<Vec<f64>>,
    frames: Frames,
}

impl PseudoInverseIk {
    /// Uses the position tasks of `problem` (their sites and gains; weights do not apply) and
    /// the rest posture of its posture task, if any (without one there is no null-space term).
    /// Limits, orientation and damping tasks are ignored: the method has none.
    ///
    /// # Errors
    /// As [`QpIk::new`](crate::QpIk::new), plus out-of-range options.
    pub fn new<K: Kinematics + ?Sized>(
        kin: &mut K,
        problem: &IkProblem,
        options: PseudoInverseOptions,
    ) -> Result<Self, IkError> {
        let problem = IkProblem {
            positions: problem.positions.clone(),
            posture: problem.posture.clone(),
            ..IkProblem::default()
        };
        problem.validate(kin)?;
        check_param(
            "PseudoInverseOptions::damping",
            options.damping,
            options.damping.is_finite() && options.damping >= 0.0,
            ">= 0",
        )?;
        check_param(
            "PseudoInverseOptions::nullspace_gain",
            options.nullspace_gain,
            (0.0..=1.0).contains(&options.nullspace_gain),
            "in [0, 1]",
        )?;
        check_param(
            "PseudoInverseOptions::solve_dt",
            options.solve_dt,
            options.solve_dt.is_finite() && options.solve_dt > 0.0,
            "finite and > 0",
        )?;
        Ok(Self {
            frames: Frames::for_sites(problem.sites()),
            rest: problem.posture.as_ref().map(|p| p.rest.clone()),
            problem,
            options,
            dof: kin.dof(),
        })
    }

    /// One tick (see [`DifferentialIk::step`]); `dt` is validated but does not enter the step.
    ///
    /// # Errors
    /// [`IkError`] for malformed input.
    pub fn step<K: Kinematics + ?Sized>(
        &mut self,
        kin: &mut K,
        q: &[f64],
        targets: &[Vector3<f64>],
        dt: f64,
    ) -> Result<IkStep, IkError> {
        let residual = self
            .problem
            .prepare(kin, self.dof, q, targets, dt, &mut self.frames)?;
        let rows = 3 * self.problem.positions.len();
        let mut jac = DMatrix::zeros(rows, self.dof);
        let mut err = DVector::zeros(rows);
        for (i, task) in self.problem.positions.iter().enumerate() {
            if let Some(frame) = self.frames.get(task.site) {
                jac.rows_mut(3 * i, 3).copy_from(&frame.jac_pos);
                err.rows_mut(3 * i, 3)
                    .copy_from(&(task.gain * (task.target - frame.position)));
            }
        }
        // z: the null-space objective's step, k · (q_rest − q).
        let z = match &self.rest {
            Some(rest) => DVector::from_iterator(
                self.dof,
                rest.iter()
                    .zip(q)
                    .map(|(r, qi)| self.options.nullspace_gain * (r - qi)),
            ),
            None => DVector::zeros(self.dof),
        };
        // Δq = J⁺ e + (I − J⁺J) z = z + J⁺ (e − J z), with J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹.
        let lambda2 = self.options.damping * self.options.damping;
        let gram = &jac * jac.transpose() + DMatrix::identity(rows, rows) * lambda2;
        // The Gram matrix is positive definite for λ > 0; with λ = 0 at a singularity the
        // factorisation fails and the tick reports it.
        let dq = gram
            .cholesky()
            .map(|chol| &z + jac.transpose() * chol.solve(&(err - &jac * &z)))
            .filter(|dq| dq.iter().all(|v| v.is_finite()));
        let (dq, status) = match dq {
            Some(dq) => (dq.as_slice().to_vec(), StepStatus::Solved),
            None => (vec![0.0; self.dof], StepStatus::SolverFailed),
        };
        Ok(IkStep {
            dq,
            status,
            residual,
            qp_iterations: 0,
            clipped: 0.0,
            polished: false,
            interior_point: false,
        })
    }

    /// Iterates ticks from `q0` until every target is within `tolerance` (m) or
    /// `max_iterations` ticks are spent. Joint limits are not enforced; see
    /// [`IkSolution::max_limit_violation`].
    ///
    /// # Errors
    /// [`IkError`] for malformed input.
    pub fn solve_to<K: Kinematics + ?Sized>(
        &mut self,
        kin: &mut K,
        targets: &[Vector3<f64>],
        q0: &[f64],
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<IkSolution, IkError> {
        let dt = self.options.solve_dt;
        solve_to(self, kin, targets, q0, tolerance, max_iterations, dt)
    }
}

impl DifferentialIk for PseudoInverseIk {
    fn dof(&self) -> usize {
        self.dof
    }

    fn step<K: Kinematics + ?Sized>(
        &mut self,
        kin: &mut K,
        q: &[f64],
        targets: &[Vector3<f64>],
        dt: f64,
    ) -> Result<IkStep, IkError> {
        PseudoInverseIk::step(self, kin, q, targets, dt)
    }

    fn residual<K: Kinematics + ?Sized>(
        &mut self,
        kin: &mut K,
        q: &[f64],
        targets: &[Vector3<f64>],
    ) -> Result<f64, IkError> {
        let dt = self.options.solve_dt;
        self.problem
            .prepare(kin, self.dof, q, targets, dt, &mut self.frames)
    }
}
