//! `QpIk`: differential IK as a quadratic program solved with Clarabel.
//!
//! Each tick the tasks sum into `min ½ Δqᵀ H Δq + cᵀ Δq`; the limits' per-joint bounds are
//! intersected into `lo ≤ Δq ≤ hi` (one row per bounded side of a joint) and their general rows
//! stacked below, giving `G Δq ≤ h`, passed to Clarabel as `P = triu(H)`, `q = c`, `A = G`,
//! `b = h` with one non-negative cone (`s = h − G Δq ≥ 0`). The sparsity of `P` (dense upper
//! triangle) and of `A` (bound rows, then the limits' patterns) is fixed for the problem
//! shape, so the solver is
//! built on the first tick and then updated in place (`update_P/q/A/b`), reusing Clarabel's
//! symbolic factorisation; [`UpdateMode::Rebuild`] builds a new solver every tick instead, for
//! comparison.
//!
//! The fast path ([`QpIkOptions::fast_path`], on by default): the QP is strictly convex (the
//! damping task makes `H` positive definite), so a point that satisfies its KKT conditions is
//! its one optimum. Before Clarabel, each tick tries the active-set solve of the polishing step
//! from no active row: the unconstrained minimiser `−H⁻¹c` (one Cholesky solve) and, if it
//! leaves some row, up to [`FAST_PATH_MAX_ROUNDS`](crate::FAST_PATH_MAX_ROUNDS) rounds adding
//! the rows it violates and dropping those with negative multipliers. When that reaches a KKT
//! point within [`POLISH_TOLERANCE`](crate::POLISH_TOLERANCE) it is the step, the very point
//! that Clarabel followed by polishing would return; otherwise Clarabel solves the tick.
//! [`IkStep::interior_point`] says which path a tick took.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, Rotation3, Vector3};

use crate::error::{IkError, check_len, check_param};
use crate::kinematics::Kinematics;
use crate::limits::Shape;
use crate::polish::{ActiveSetWork, FAST_PATH_MAX_ROUNDS, active_set_solve, polish};
use crate::problem::IkProblem;
use crate::solve::{DEFAULT_DT, DifferentialIk, IkSolution, IkStep, StepStatus, solve_to};
use crate::state::{Frames, State};
use crate::tasks::TaskTerms;

/// Interior-point iteration cap of one tick's QP: 50. Clarabel's default is 200; these QPs
/// (≤ 17 variables) take 7–8 iterations on average and at most 12 on the 200-target reaches,
/// so a tick that needs more than 50 is numerically in trouble and is reported as
/// [`StepStatus::SolverFailed`] instead of stalling the control loop. Measured by
/// `tests/qp_properties.rs::polished_steps_are_kkt_points` (via `IkStep::qp_iterations`).
pub const QP_MAX_ITERATIONS: u32 = 50;

/// Clarabel's iterative refinement of each KKT solve: off. On these small QPs it took about a
/// third of the solve time (profiled with `perf`: 7-DOF tick 36 → 27 µs median) and changed
/// neither the mean interior-point iteration count (7.45 on 3,000 reach ticks of the 7-DOF arm,
/// both ways) nor the step once polished onto its active set. The exactness of the steps
/// without it is tested by `tests/qp_properties.rs::steps_are_kkt_points`.
pub const QP_ITERATIVE_REFINEMENT: bool = false;

/// How the Clarabel problem is refreshed every tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UpdateMode {
    /// Build once, then `update_P/q/A/b` in place with a fixed sparsity pattern.
    #[default]
    InPlace,
    /// Build a new solver every tick (for comparison).
    Rebuild,
}

/// Options of a [`QpIk`] solver.
#[derive(Debug, Clone, PartialEq)]
pub struct QpIkOptions {
    /// In-place updates or a rebuild every tick.
    pub update: UpdateMode,
    /// Tick duration used by [`QpIk::solve_to`] (s).
    pub solve_dt: f64,
    /// Interior-point iteration cap per tick.
    pub qp_max_iterations: u32,
    /// Try the active-set solve from no active row before Clarabel (the module's fast path);
    /// `false` sends every tick to Clarabel, for comparison.
    pub fast_path: bool,
}

impl Default for QpIkOptions {
    fn default() -> Self {
        Self {
            update: UpdateMode::InPlace,
            solve_dt: DEFAULT_DT,
            qp_max_iterations: QP_MAX_ITERATIONS,
            fast_path: true,
        }
    }
}

/// Differential IK as a QP (tasks → objective, limits → inequalities), solved with Clarabel.
pub struct QpIk {
    problem: IkProblem,
    options: QpIkOptions,
    settings: DefaultSettings<f64>,
    dof: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    frames: Frames,
    terms: Vec<TaskTerms>,
    /// Dense objective and constraints, refilled every tick.
    hessian: DMatrix<f64>,
    linear: DVector<f64>,
    g: DMatrix<f64>,
    h: DVector<f64>,
    /// Joints with an upper bound row, then joints with a lower bound row (rows 0.. of `A`).
    bounded_above: Vec<usize>,
    bounded_below: Vec<usize>,
    /// This tick's intersected bounds on `Δq`.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// First row and row count of each limit's general rows.
    limit_rows: Vec<(usize, usize)>,
    /// Structure of `P` (upper triangle) and `A`, with the dense entry behind each non-zero.
    p_csc: CscMatrix<f64>,
    a_csc: CscMatrix<f64>,
    a_entries: Vec<(usize, usize)>,
    /// One non-negative cone over all rows (none without rows).
    cones: Vec<SupportedConeT<f64>>,
    solver: Option<DefaultSolver<f64>>,
    /// The active-set solves' scratch (fast path and polishing).
    work: ActiveSetWork,
}

impl std::fmt::Debug for QpIk {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpIk")
            .field("problem", &self.problem)
            .field("options", &self.options)
            .field("dof", &self.dof)
            .field("constraints", &self.h.len())
            .field("built", &self.solver.is_some())
            .finish_non_exhaustive()
    }
}

impl QpIk {
    /// Validates `problem` against `kin` and fixes the QP's shape.
    ///
    /// # Errors
    /// [`IkError`] for malformed input: a task or limit of the wrong size or with an
    /// out-of-range parameter, NaN, `lower > upper`, an unknown site, no position task.
    pub fn new<K: Kinematics + ?Sized>(
        kin: &mut K,
        problem: IkProblem,
        options: QpIkOptions,
    ) -> Result<Self, IkError> {
        problem.validate(kin)?;
        check_param(
            "QpIkOptions::solve_dt",
            options.solve_dt,
            options.solve_dt.is_finite() && options.solve_dt > 0.0,
            "finite and > 0",
        )?;
        check_param(
            "QpIkOptions::qp_max_iterations",
            f64::from(options.qp_max_iterations),
            options.qp_max_iterations > 0,
            "> 0",
        )?;
        let dof = kin.dof();
        let (lower, upper) = (kin.lower_limits().to_vec(), kin.upper_limits().to_vec());
        let shape = Shape {
            dof,
            lower: &lower,
            upper: &upper,
        };

        // Constraint rows: one per bounded side of a joint (the union over the limits), then
        // each limit's general rows.
        let mut above = vec![false; dof];
        let mut below = vec![false; dof];
        for limit in problem.limits() {
            let b = limit.bounded_joints(&shape);
            check_len("Limit::bounded_joints below", dof, b.below.len())?;
            check_len("Limit::bounded_joints above", dof, b.above.len())?;
            for j in 0..dof {
                above[j] |= b.above[j];
                below[j] |= b.below[j];
            }
        }
        let bounded_above: Vec<usize> = (0..dof).filter(|&j| above[j]).collect();
        let bounded_below: Vec<usize> = (0..dof).filter(|&j| below[j]).collect();
        let mut m = bounded_above.len() + bounded_below.len();
        let mut entries: Vec<(usize, usize)> = bounded_above
            .iter()
            .chain(&bounded_below)
            .enumerate()
            .map(|(r, &j)| (r, j))
            .collect();
        let mut limit_rows = Vec::new();
        for limit in problem.limits() {
            let rows = limit.rows(&shape);
            limit_rows.push((m, rows));
            for (r, c) in limit.pattern(&shape) {
                if r >= rows || c >= dof {
                    return Err(IkError::DimensionMismatch {
                        what: "Limit::pattern entry (row below rows(), column below dof)",
                        expected: rows.max(dof),
                        found: r.max(c),
                    });
                }
                entries.push((m + r, c));
            }
            m += rows;
        }
        // CSC order: by column, then row.
        entries.sort_unstable_by_key(|&(r, c)| (c, r));
        entries.dedup();
        let mut colptr = vec![0; dof + 1];
        for &(_, c) in &entries {
            colptr[c + 1] += 1;
        }
        for c in 0..dof {
            colptr[c + 1] += colptr[c];
        }
        let rowval = entries.iter().map(|&(r, _)| r).collect();
        let a_csc = CscMatrix::new(m, dof, colptr, rowval, vec![0.0; entries.len()]);

        // P: the dense upper triangle, column by column.
        let mut colptr = Vec::with_capacity(dof + 1);
        let mut rowval = Vec::with_capacity(dof * (dof + 1) / 2);
        colptr.push(0);
        for c in 0..dof {
            rowval.extend(0..=c);
            colptr.push(rowval.len());
        }
        let nnz = rowval.len();
        let p_csc = CscMatrix::new(dof, dof, colptr, rowval, vec![0.0; nnz]);

        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(options.qp_max_iterations)
            .iterative_refinement_enable(QP_ITERATIVE_REFINEMENT)
            .build()
            .map_err(|e| IkError::Solver {
                message: e.to_string(),
            })?;

        let terms = problem
            .tasks()
            .map(|t| TaskTerms::new(t.dim(dof), dof))
            .collect();
        Ok(Self {
            frames: Frames::for_sites(problem.sites()),
            problem,
            options,
            settings,
            dof,
            lower,
            upper,
            terms,
            hessian: DMatrix::zeros(dof, dof),
            linear: DVector::zeros(dof),
            g: DMatrix::zeros(m, dof),
            h: DVector::zeros(m),
            bounded_above,
            bounded_below,
            lo: vec![0.0; dof],
            hi: vec![0.0; dof],
            limit_rows,
            p_csc,
            a_csc,
            a_entries: entries,
            cones: if m > 0 {
                vec![SupportedConeT::NonnegativeConeT(m)]
            } else {
                Vec::new()
            },
            solver: None,
            work: ActiveSetWork::new(dof, m),
        })
    }

    /// Drops the Clarabel solver, so that the next tick builds a new one. An in-place update
    /// keeps the equilibration scaling computed from the first problem the solver was built
    /// for, so what a long-lived `QpIk` returns depends, in the last bits, on what it solved
    /// first; a caller that needs results independent of its history resets it first.
    pub fn reset_solver(&mut self) {
        self.solver = None;
    }

    /// The problem as configured (targets hold the last tick's values).
    pub fn problem(&self) -> &IkProblem {
        &self.problem
    }

    /// The last tick's objective `(H, c)`: `min ½ Δqᵀ H Δq + cᵀ Δq` (for tests and diagnostics).
    pub fn objective(&self) -> (&DMatrix<f64>, &DVector<f64>) {
        (&self.hessian, &self.linear)
    }

    /// The last tick's constraints `(G, h)`: `G Δq ≤ h`, bound rows first.
    pub fn constraints(&self) -> (&DMatrix<f64>, &DVector<f64>) {
        (&self.g, &self.h)
    }

    /// Number of inequality rows of the QP.
    pub fn n_constraints(&self) -> usize {
        self.h.len()
    }

    /// Sets the target orientation of orientation task `index`.
    ///
    /// # Errors
    /// [`IkError::DimensionMismatch`] for an index beyond the orientation tasks,
    /// [`IkError::NonFinite`] for a NaN in `target`.
    pub fn set_orientation_target(
        &mut self,
        index: usize,
        target: Rotation3<f64>,
    ) -> Result<(), IkError> {
        self.problem.set_orientation_target(index, target)
    }

    /// One tick: the step from `q` toward `targets` (one per position task, in order) over
    /// `dt` seconds. Numerical outcomes are in [`IkStep::status`].
    ///
    /// # Errors
    /// [`IkError`] for malformed input (see [`DifferentialIk::step`]).
    pub fn step<K: Kinematics + ?Sized>(
        &mut self,
        kin: &mut K,
        q: &[f64],
        targets: &[Vector3<f64>],
        dt: f64,
    ) -> Result<IkStep, IkError> {
        let mut dq = vec![0.0; self.dof];
        let step = self.step_into(kin, q, targets, dt, &mut dq)?;
        Ok(IkStep { dq, ..step })
    }

    /// [`QpIk::step`] into `dq` (one entry per joint), allocating nothing once the solver is
    /// built when the tick takes the fast path (the env's `hand_targets` mode, one tick per
    /// control step); the returned step's own `dq` is empty. A tick Clarabel solves allocates
    /// inside Clarabel.
    ///
    /// # Errors
    /// [`IkError`] for malformed input (see [`DifferentialIk::step`]), and for a `dq` of
    /// another length.
    pub fn step_into<K: Kinematics + ?Sized>(
        &mut self,
        kin: &mut K,
        q: &[f64],
        targets: &[Vector3<f64>],
        dt: f64,
        dq: &mut [f64],
    ) -> Result<IkStep, IkError> {
        check_len("dq", self.dof, dq.len())?;
        dq.fill(0.0);
        let residual = self
            .problem
            .prepare(kin, self.dof, q, targets, dt, &mut self.frames)?;
        let state = State {
            q,
            lower: &self.lower,
            upper: &self.upper,
            dt,
            frames: &self.frames,
        };

        // Objective: the sum of the tasks.
        self.hessian.fill(0.0);
        self.linear.fill(0.0);
        for (task, terms) in self.problem.tasks().zip(&mut self.terms) {
            task.evaluate(&state, terms);
            terms.add_objective(
                task.gain(),
                task.lm_damping(),
                &mut self.hessian,
                &mut self.linear,
            );
        }
        // Constraints: the limits' bounds, intersected, then their rows, stacked.
        self.lo.fill(f64::NEG_INFINITY);
        self.hi.fill(f64::INFINITY);
        for limit in self.problem.limits() {
            limit.tighten_bounds(&state, &mut self.lo, &mut self.hi);
        }
        if self.lo.iter().chain(&self.hi).any(|b| b.is_nan()) {
            return Ok(self.failed(StepStatus::SolverFailed, residual, None));
        }
        if self.lo.iter().zip(&self.hi).any(|(lo, hi)| lo > hi) {
            // Some joint's bounds exclude each other: no step satisfies them.
            return Ok(self.failed(StepStatus::Infeasible, residual, None));
        }
        self.g.fill(0.0);
        let n_above = self.bounded_above.len();
        for (r, &j) in self.bounded_above.iter().enumerate() {
            self.g[(r, j)] = 1.0;
            self.h[r] = self.hi[j];
        }
        for (r, &j) in self.bounded_below.iter().enumerate() {
            self.g[(n_above + r, j)] = -1.0;
            self.h[n_above + r] = -self.lo[j];
        }
        for (limit, &(start, rows)) in self.problem.limits().zip(&self.limit_rows) {
            limit.evaluate(
                &state,
                self.g.rows_mut(start, rows),
                self.h.rows_mut(start, rows),
            );
        }
        // Non-finite data cannot come from validated input and frames (the bounds are finite
        // on every row that exists); guard anyway so that Clarabel never sees it.
        if !(self.hessian.iter().all(|v| v.is_finite())
            && self.linear.iter().all(|v| v.is_finite())
            && self.h.iter().all(|v| v.is_finite()))
        {
            return Ok(self.failed(StepStatus::SolverFailed, residual, None));
        }
        if self.options.fast_path
            && active_set_solve(
                &mut self.work,
                &self.hessian,
                &self.linear,
                &self.g,
                &self.h,
                FAST_PATH_MAX_ROUNDS,
            )
        {
            dq.copy_from_slice(self.work.x());
            let clipped = self.enforce_bounds(dq);
            return Ok(IkStep {
                dq: Vec::new(),
                status: StepStatus::Solved,
                residual,
                qp_iterations: 0,
                clipped,
                polished: true,
                interior_point: false,
            });
        }
        let mut k = 0;
        for c in 0..self.dof {
            for r in 0..=c {
                self.p_csc.nzval[k] = self.hessian[(r, c)];
                k += 1;
            }
        }
        for (nz, &(r, c)) in self.a_csc.nzval.iter_mut().zip(&self.a_entries) {
            *nz = self.g[(r, c)];
        }

        self.prepare_solver()?;
        let Some(solver) = self.solver.as_mut() else {
            return Err(IkError::Solver {
                message: "no solver after set-up".into(),
            });
        };
        solver.solve();
        let status = solver.solution.status;
        let iterations = solver.solution.iterations;
        match status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Ok(self.failed(StepStatus::Infeasible, residual, Some(iterations)));
            }
            _ => return Ok(self.failed(StepStatus::SolverFailed, residual, Some(iterations))),
        }
        let solution = &solver.solution;
        let is_polished = polish(
            &mut self.work,
            &self.hessian,
            &self.linear,
            &self.g,
            &self.h,
            &solution.s,
            &solution.z,
        );
        if is_polished {
            dq.copy_from_slice(self.work.x());
        } else {
            check_len("Clarabel's solution", self.dof, solution.x.len())?;
            dq.copy_from_slice(&solution.x);
        }
        if dq.iter().any(|v| !v.is_finite()) {
            dq.fill(0.0);
            return Ok(self.failed(StepStatus::SolverFailed, residual, Some(iterations)));
        }
        let clipped = self.enforce_bounds(dq);
        Ok(IkStep {
            dq: Vec::new(),
            status: StepStatus::Solved,
            residual,
            qp_iterations: iterations,
            clipped,
            polished: is_polished,
            interior_point: true,
        })
    }

    /// The solver for this tick: built on the first tick (or every tick in rebuild mode),
    /// otherwise updated in place.
    fn prepare_solver(&mut self) -> Result<(), IkError> {
        let to_ik = |e: &dyn std::fmt::Display| IkError::Solver {
            message: e.to_string(),
        };
        let rebuild = self.options.update == UpdateMode::Rebuild || self.solver.is_none();
        if rebuild {
            let solver = DefaultSolver::new(
                &self.p_csc,
                self.linear.as_slice(),
                &self.a_csc,
                self.h.as_slice(),
                &self.cones,
                self.settings.clone(),
            )
            .map_err(|e| to_ik(&e))?;
            self.solver = Some(solver);
            return Ok(());
        }
        match self.solver.as_mut() {
            Some(solver) => {
                solver.update_P(&self.p_csc.nzval).map_err(|e| to_ik(&e))?;
                solver
                    .update_q(self.linear.data.as_vec())
                    .map_err(|e| to_ik(&e))?;
                solver.update_A(&self.a_csc.nzval).map_err(|e| to_ik(&e))?;
                solver
                    .update_b(self.h.data.as_vec())
                    .map_err(|e| to_ik(&e))?;
                Ok(())
            }
            None => Err(IkError::Solver {
                message: "no solver to update".into(),
            }),
        }
    }

    /// Clips `dq` to this tick's bounds: Clarabel meets its rows only to its feasibility
    /// tolerance (~1e-8), this makes joint position and velocity limits exact. Returns the
    /// largest change.
    fn enforce_bounds(&self, dq: &mut [f64]) -> f64 {
        let mut clipped: f64 = 0.0;
        for ((x, &lo), &hi) in dq.iter_mut().zip(&self.lo).zip(&self.hi) {
            let y = x.clamp(lo, hi);
            clipped = clipped.max((y - *x).abs());
            *x = y;
        }
        clipped
    }

    /// A zero step with the given status, after Clarabel's `iterations` (`None`: found
    /// before Clarabel ran); its `dq` is empty, the caller's buffer holds the zeros.
    fn failed(&self, status: StepStatus, residual: f64, iterations: Option<u32>) -> IkStep {
        IkStep {
            dq: Vec::new(),
            status,
            residual,
            qp_iterations: iterations.unwrap_or(0),
            clipped: 0.0,
            polished: false,
            interior_point: iterations.is_some(),
        }
    }

    /// Iterates ticks of [`QpIkOptions::solve_dt`] from `q0` until every target is within
    /// `tolerance` (m) or `max_iterations` ticks are spent.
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

impl DifferentialIk for QpIk {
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
        QpIk::step(self, kin, q, targets, dt)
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
