//! Active-set polishing of an interior-point QP solution (as OSQP's `polish`).
//!
//! An interior-point method stops when the duality gap and the residuals are below their
//! tolerances (~1e-8). With the IK objective's small weights (damping `H += 1e-4 I`, posture
//! 1e-6) that still allows steps ~1e-3 rad off the optimum along weakly penalised
//! (null-space) directions. Starting from the rows the solver sees as active (dual above
//! slack), this solves the equality-constrained QP on the active set with a direct
//! factorisation, adds violated rows and drops rows with negative multipliers, for a few
//! rounds, and accepts the result only if it satisfies every KKT condition to
//! [`POLISH_TOLERANCE`]. Otherwise the interior-point solution stands.

use nalgebra::{Cholesky, DMatrix, DMatrixViewMut, DVector, DVectorView, DVectorViewMut, Dyn};

/// Acceptance tolerance of a polished step: no constraint row violated, and no multiplier
/// negative, by more than 1e-9 (rad for joint bounds, m for the half-space). This is the
/// accuracy `tests/qp_properties.rs` demands of joint limits.
pub const POLISH_TOLERANCE: f64 = 1e-9;

/// Active-set corrections tried before giving up: 4. Measured by
/// `tests/qp_properties.rs::polished_steps_are_kkt_points` (the share of polished ticks).
pub const POLISH_MAX_ROUNDS: usize = 4;

/// Active-set corrections the fast path ([`crate::QpIkOptions::fast_path`]) tries from no active
/// row before it leaves the tick to Clarabel: 16. It starts further from the active set than
/// polishing does (none of the rows a reach from rest binds), and a round costs a Cholesky
/// solve of at most a few dozen rows, against a Clarabel solve of tens of interior-point
/// iterations. The share of ticks it takes is printed by `imitgym bench ik` (`paths`).
pub const FAST_PATH_MAX_ROUNDS: usize = 16;

/// The scratch of [`polish`] and [`active_set_solve`], sized once for a problem of `n`
/// variables and `m` rows, so that a tick allocates nothing: the Cholesky factor of `H` (its
/// storage taken back after each solve), and buffers for the active rows' blocks, sized for all
/// `m` rows and viewed at the active count.
#[derive(Debug, Clone)]
pub(crate) struct ActiveSetWork {
    n: usize,
    m: usize,
    /// `H`'s storage for its Cholesky factor (`None` only while a factor holds it: a failed
    /// factorisation hands it back too).
    h_storage: Option<DMatrix<f64>>,
    /// The Schur complement's storage, `k × k` at `k` active rows.
    schur: Vec<f64>,
    hinv_c: DVector<f64>,
    /// The solution.
    x: DVector<f64>,
    residual: DVector<f64>,
    /// `H⁻¹ G_Aᵀ` (`n × k`) of a round.
    hinv_gt: Vec<f64>,
    /// `g_iᵀ` and `H⁻¹ g_iᵀ` of every row `i` solved so far in this solve (`n × m`, column
    /// `i`), and which: a row active in several rounds is solved once (each column is solved
    /// on its own, so the bits are those of solving them together).
    g_rows: Vec<f64>,
    hinv_g: Vec<f64>,
    solved: Vec<bool>,
    /// The Schur complement's entries `g_i H⁻¹ g_jᵀ` computed so far in this solve (`m × m`),
    /// and which.
    schur_entries: Vec<f64>,
    schur_known: Vec<bool>,
    /// `G H⁻¹ c`, once per solve (each entry is its row's: the same bits as `G_A H⁻¹ c`).
    t: DVector<f64>,
    /// Whether each row is in `active`.
    is_active: Vec<bool>,
    /// The multipliers (`k`) of a round.
    lambda: Vec<f64>,
    w: DVector<f64>,
    active: Vec<usize>,
    violated: Vec<usize>,
    negative: Vec<usize>,
}

impl ActiveSetWork {
    /// Scratch for `n` variables and `m` rows.
    pub(crate) fn new(n: usize, m: usize) -> Self {
        Self {
            n,
            m,
            h_storage: Some(DMatrix::zeros(n, n)),
            schur: Vec::with_capacity(m * m),
            hinv_c: DVector::zeros(n),
            x: DVector::zeros(n),
            residual: DVector::zeros(m),
            hinv_gt: vec![0.0; n * m],
            g_rows: vec![0.0; n * m],
            hinv_g: vec![0.0; n * m],
            solved: vec![false; m],
            schur_entries: vec![0.0; m * m],
            schur_known: vec![false; m * m],
            t: DVector::zeros(m),
            is_active: vec![false; m],
            lambda: vec![0.0; m],
            w: DVector::zeros(n),
            active: Vec::with_capacity(m),
            violated: Vec::with_capacity(m),
            negative: Vec::with_capacity(m),
        }
    }

    /// The last solution.
    pub(crate) fn x(&self) -> &[f64] {
        self.x.as_slice()
    }
}

/// The exact minimiser of `½ xᵀ H x + cᵀ x` subject to `G x ≤ b`, starting from the active
/// set that the interior-point slacks `s` and duals `z` suggest (`z_i > s_i`); `false` when
/// the active-set solves fail or do not reach a KKT point within [`POLISH_TOLERANCE`]. The
/// minimiser is left in `work` ([`ActiveSetWork::x`]).
pub(crate) fn polish(
    work: &mut ActiveSetWork,
    h: &DMatrix<f64>,
    c: &DVector<f64>,
    g: &DMatrix<f64>,
    b: &DVector<f64>,
    s: &[f64],
    z: &[f64],
) -> bool {
    work.active.clear();
    work.active.extend((0..b.len()).filter(|&i| z[i] > s[i]));
    active_set_rounds(work, h, c, g, b, POLISH_MAX_ROUNDS)
}

/// The exact minimiser of `½ xᵀ H x + cᵀ x` subject to `G x ≤ b` by the active-set rounds of
/// [`polish`], starting from no active row: the first round is the unconstrained minimiser
/// `−H⁻¹c`, which is the optimum when it keeps every row (the QP is strictly convex), and the
/// rounds after it add the rows it violates. `false` when no KKT point within
/// [`POLISH_TOLERANCE`] is reached in `max_rounds` corrections; the minimiser is left in
/// `work`.
pub(crate) fn active_set_solve(
    work: &mut ActiveSetWork,
    h: &DMatrix<f64>,
    c: &DVector<f64>,
    g: &DMatrix<f64>,
    b: &DVector<f64>,
    max_rounds: usize,
) -> bool {
    work.active.clear();
    active_set_rounds(work, h, c, g, b, max_rounds)
}

/// The rounds from `work.active` (sorted). Every product goes into a buffer of the work, by
/// nalgebra kernels that do not allocate (its `gemm` of a matrix by a vector, `gemm_tr`).
fn active_set_rounds(
    work: &mut ActiveSetWork,
    h: &DMatrix<f64>,
    c: &DVector<f64>,
    g: &DMatrix<f64>,
    b: &DVector<f64>,
    max_rounds: usize,
) -> bool {
    let (n, m) = (work.n, work.m);
    debug_assert!(h.shape() == (n, n) && c.len() == n && g.shape() == (m, n) && b.len() == m);
    let mut storage = work
        .h_storage
        .take()
        .unwrap_or_else(|| DMatrix::zeros(n, n));
    storage.copy_from(h);
    let chol = match cholesky_in(storage) {
        Ok(chol) => chol,
        Err(storage) => {
            work.h_storage = Some(storage);
            return false;
        }
    };
    let found = rounds_with(work, &chol, c, g, b, max_rounds);
    work.h_storage = Some(chol.unpack_dirty());
    found
}

/// `matrix.cholesky()` in `matrix`'s own storage, which comes back when the matrix is not
/// positive definite. `Cholesky::new_unchecked` does the arithmetic of `Cholesky::new`
/// without its early return: a pivot that is zero, negative or NaN leaves a diagonal entry
/// that is not positive, exactly when `Cholesky::new` returns `None`; otherwise the factors
/// are the same bits.
fn cholesky_in(matrix: DMatrix<f64>) -> Result<Cholesky<f64, Dyn>, DMatrix<f64>> {
    let factor = Cholesky::new_unchecked(matrix).unpack_dirty();
    if (0..factor.nrows()).all(|i| factor[(i, i)] > 0.0) {
        Ok(Cholesky::pack_dirty(factor))
    } else {
        Err(factor)
    }
}

fn rounds_with(
    work: &mut ActiveSetWork,
    chol: &Cholesky<f64, Dyn>,
    c: &DVector<f64>,
    g: &DMatrix<f64>,
    b: &DVector<f64>,
    max_rounds: usize,
) -> bool {
    let (n, m) = (work.n, work.m);
    work.hinv_c.copy_from(c);
    chol.solve_mut(&mut work.hinv_c);
    work.solved.fill(false);
    work.schur_known.fill(false);
    let mut t_ready = false;
    for _ in 0..=max_rounds {
        let k = work.active.len();
        let mut lambda = DVectorViewMut::from_slice(&mut work.lambda[..k], k);
        if k == 0 {
            for (x, &v) in work.x.iter_mut().zip(work.hinv_c.iter()) {
                *x = -v;
            }
        } else {
            // H x + c + G_Aᵀ λ = 0, G_A x = b_A:  (G_A H⁻¹ G_Aᵀ) λ = −b_A − G_A H⁻¹ c.
            if !t_ready {
                work.t.gemm(1.0, g, &work.hinv_c, 0.0);
                t_ready = true;
            }
            for (r, &row) in work.active.iter().enumerate() {
                let span = row * n..(row + 1) * n;
                if !work.solved[row] {
                    for col in 0..n {
                        work.g_rows[row * n + col] = g[(row, col)];
                    }
                    work.hinv_g[span.clone()].copy_from_slice(&work.g_rows[span.clone()]);
                    chol.solve_mut(&mut DVectorViewMut::from_slice(
                        &mut work.hinv_g[span.clone()],
                        n,
                    ));
                    work.solved[row] = true;
                }
                work.hinv_gt[r * n..(r + 1) * n].copy_from_slice(&work.hinv_g[span]);
            }
            let hinv_gt = DMatrixViewMut::from_slice(&mut work.hinv_gt[..n * k], n, k);
            work.schur.clear();
            work.schur.resize(k * k, 0.0);
            for (c, &col_row) in work.active.iter().enumerate() {
                for (r, &row) in work.active.iter().enumerate() {
                    let at = row * m + col_row;
                    if !work.schur_known[at] {
                        let g_i = DVectorView::from_slice(&work.g_rows[row * n..(row + 1) * n], n);
                        let hinv_g_j = DVectorView::from_slice(
                            &work.hinv_g[col_row * n..(col_row + 1) * n],
                            n,
                        );
                        // What `gemm_tr(1, G_Aᵀ, H⁻¹G_Aᵀ, 0)` computes for this entry.
                        work.schur_entries[at] = 1.0 * g_i.dot(&hinv_g_j);
                        work.schur_known[at] = true;
                    }
                    work.schur[c * k + r] = work.schur_entries[at];
                }
            }
            let schur = DMatrix::from_vec(k, k, std::mem::take(&mut work.schur));
            // The right-hand side −(b_A + G_A H⁻¹ c), in λ's buffer.
            for (l, &row) in lambda.iter_mut().zip(&work.active) {
                *l = -(b[row] + work.t[row]);
            }
            match cholesky_in(schur) {
                Ok(schur_chol) => {
                    schur_chol.solve_mut(&mut lambda);
                    work.schur = schur_chol.unpack_dirty().data.into();
                }
                Err(schur) => {
                    work.schur = schur.data.into();
                    return false;
                }
            }
            work.w.gemm(1.0, &hinv_gt, &lambda, 0.0);
            for ((x, &hc), &w) in work.x.iter_mut().zip(work.hinv_c.iter()).zip(work.w.iter()) {
                *x = -(hc + w);
            }
        }
        if !work.x.iter().all(|v| v.is_finite()) {
            return false;
        }
        work.residual.gemm(1.0, g, &work.x, 0.0);
        work.residual -= b;
        let residual = &work.residual;
        // The active rows hold as equalities up to the solve's accuracy: a nearly dependent
        // set of rows (an ill-conditioned Schur complement) can miss them, and so can rows
        // that no point satisfies together (an infeasible tick). Such a point is no step.
        if work
            .active
            .iter()
            .any(|&i| residual[i].abs() > POLISH_TOLERANCE)
        {
            return false;
        }
        work.is_active.fill(false);
        for &i in &work.active {
            work.is_active[i] = true;
        }
        work.violated.clear();
        work.violated
            .extend((0..m).filter(|&i| residual[i] > POLISH_TOLERANCE && !work.is_active[i]));
        work.negative.clear();
        work.negative
            .extend((0..k).filter(|&i| work.lambda[i] < -POLISH_TOLERANCE));
        if work.violated.is_empty() && work.negative.is_empty() {
            return true;
        }
        // Drop rows with negative multipliers (highest index first), add violated rows.
        for &i in work.negative.iter().rev() {
            work.active.remove(i);
        }
        work.active.extend_from_slice(&work.violated);
        work.active.sort_unstable();
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½|x|² − x₀ s.t. x₀ ≤ 0.5: the optimum is (0.5, 0) with the row active.
    #[test]
    fn polishes_onto_the_active_row() {
        let h = DMatrix::identity(2, 2);
        let c = DVector::from_vec(vec![-1.0, 0.0]);
        let g = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let b = DVector::from_vec(vec![0.5]);
        // Starting from the right active set, and from a wrong (empty) one.
        let mut work = ActiveSetWork::new(2, 1);
        for (s, z) in [(1e-9, 0.5), (0.5, 1e-9)] {
            assert!(polish(&mut work, &h, &c, &g, &b, &[s], &[z]), "polished");
            let x = work.x();
            assert!((x[0] - 0.5).abs() < 1e-15 && x[1].abs() < 1e-15);
        }
    }

    /// An interior optimum: a row wrongly marked active is dropped (negative multiplier).
    #[test]
    fn drops_a_wrongly_active_row() {
        let h = DMatrix::identity(1, 1);
        let c = DVector::from_vec(vec![0.0]);
        let g = DMatrix::from_row_slice(1, 1, &[1.0]);
        let b = DVector::from_vec(vec![0.5]);
        let mut work = ActiveSetWork::new(1, 1);
        assert!(
            polish(&mut work, &h, &c, &g, &b, &[0.0], &[1.0]),
            "polished"
        );
        assert!(work.x()[0].abs() < 1e-15);
    }

    /// Contradictory rows (x ≤ −1 and −x ≤ −1) have no solution: no polished step.
    #[test]
    fn infeasible_rows_give_none() {
        let h = DMatrix::identity(1, 1);
        let c = DVector::from_vec(vec![0.0]);
        let g = DMatrix::from_row_slice(2, 1, &[1.0, -1.0]);
        let b = DVector::from_vec(vec![-1.0, -1.0]);
        let mut work = ActiveSetWork::new(1, 2);
        assert!(!polish(&mut work, &h, &c, &g, &b, &[0.0, 0.0], &[1.0, 1.0]));
    }

    /// A small deterministic generator for the tests below.
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// `cholesky_in` accepts exactly the matrices `Cholesky::new` accepts, with the same
    /// factor, and hands back the storage of the others.
    #[test]
    fn cholesky_in_is_choleskys_new() {
        let mut state = 7;
        let (mut accepted, mut refused) = (0, 0);
        for trial in 0..300 {
            let n = 1 + trial % 9;
            let a = DMatrix::from_fn(n, n, |_, _| lcg(&mut state));
            // Symmetric; positive definite for a large enough shift, indefinite for some.
            let shift = [0.0, 0.5, 1.0, 2.0 * n as f64][trial % 4];
            let m = &a * a.transpose() - DMatrix::identity(n, n) * (n as f64 - shift);
            let expected = m.clone().cholesky().map(|c| c.unpack_dirty());
            match (cholesky_in(m.clone()), expected) {
                (Ok(ours), Some(theirs)) => {
                    let ours = ours.unpack_dirty();
                    assert!(
                        ours.iter()
                            .zip(theirs.iter())
                            .all(|(x, y)| x.to_bits() == y.to_bits())
                    );
                    accepted += 1;
                }
                (Err(back), None) => {
                    assert_eq!(back.shape(), (n, n));
                    refused += 1;
                }
                (ours, theirs) => panic!(
                    "trial {trial}: ours {}, nalgebra's {}",
                    ours.is_ok(),
                    theirs.is_some()
                ),
            }
        }
        assert!(
            accepted > 50 && refused > 50,
            "{accepted} accepted, {refused} refused"
        );
    }

    /// The scratch carries nothing from one solve to the next: a problem solved after others
    /// gives the bits a fresh scratch gives.
    #[test]
    fn a_reused_work_gives_the_bits_of_a_fresh_one() {
        let (n, m) = (6, 12);
        let mut state = 11;
        let mut problem = || {
            let a = DMatrix::from_fn(n, n, |_, _| lcg(&mut state));
            let h = &a * a.transpose() + DMatrix::identity(n, n) * 0.1;
            let c = DVector::from_fn(n, |_, _| lcg(&mut state));
            let g = DMatrix::from_fn(m, n, |_, _| lcg(&mut state));
            let b = DVector::from_fn(m, |_, _| 0.05 + 0.2 * lcg(&mut state).abs());
            (h, c, g, b)
        };
        let mut reused = ActiveSetWork::new(n, m);
        let (mut solved, mut with_rows) = (0, 0);
        for _ in 0..200 {
            let (h, c, g, b) = problem();
            let mut fresh = ActiveSetWork::new(n, m);
            let a = active_set_solve(&mut fresh, &h, &c, &g, &b, FAST_PATH_MAX_ROUNDS);
            let r = active_set_solve(&mut reused, &h, &c, &g, &b, FAST_PATH_MAX_ROUNDS);
            assert_eq!(a, r);
            if a {
                solved += 1;
                with_rows += usize::from(!fresh.active.is_empty());
                let bits =
                    |w: &ActiveSetWork| w.x().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fresh), bits(&reused));
            }
        }
        // The comparison covered solves that ended with active rows.
        assert!(
            solved > 100 && with_rows > 50,
            "{solved} solved, {with_rows} with rows"
        );
    }
}
