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

use nalgebra::{DMatrix, DVector};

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

/// The exact minimiser of `½ xᵀ H x + cᵀ x` subject to `G x ≤ b`, starting from the active
/// set that the interior-point slacks `s` and duals `z` suggest (`z_i > s_i`); `None` when
/// the active-set solves fail or do not reach a KKT point within [`POLISH_TOLERANCE`].
pub(crate) fn polish(
    h: &DMatrix<f64>,
    c: &DVector<f64>,
    g: &DMatrix<f64>,
    b: &DVector<f64>,
    s: &[f64],
    z: &[f64],
) -> Option<DVector<f64>> {
    active_set_solve(
        h,
        c,
        g,
        b,
        (0..b.len()).filter(|&i| z[i] > s[i]).collect(),
        POLISH_MAX_ROUNDS,
    )
}

/// The exact minimiser of `½ xᵀ H x + cᵀ x` subject to `G x ≤ b` by the active-set rounds of
/// [`polish`], starting from the rows in `active` (sorted): with none, the first round is the
/// unconstrained minimiser `−H⁻¹c`, which is the optimum when it keeps every row (the QP is
/// strictly convex), and the rounds after it add the rows it violates. `None` when no KKT
/// point within [`POLISH_TOLERANCE`] is reached in `max_rounds` corrections.
pub(crate) fn active_set_solve(
    h: &DMatrix<f64>,
    c: &DVector<f64>,
    g: &DMatrix<f64>,
    b: &DVector<f64>,
    mut active: Vec<usize>,
    max_rounds: usize,
) -> Option<DVector<f64>> {
    let chol = h.clone().cholesky()?;
    let hinv_c = chol.solve(c);
    for _ in 0..=max_rounds {
        let (x, lambda) = if active.is_empty() {
            (-&hinv_c, DVector::zeros(0))
        } else {
            // H x + c + G_Aᵀ λ = 0, G_A x = b_A:  (G_A H⁻¹ G_Aᵀ) λ = −b_A − G_A H⁻¹ c.
            let g_a = g.select_rows(active.iter());
            let b_a = b.select_rows(active.iter());
            let hinv_gt = chol.solve(&g_a.transpose());
            let schur = &g_a * &hinv_gt;
            let lambda = schur.cholesky()?.solve(&(-(b_a + &g_a * &hinv_c)));
            (-(&hinv_c + hinv_gt * &lambda), lambda)
        };
        if !x.iter().all(|v| v.is_finite()) {
            return None;
        }
        let residual = g * &x - b;
        // The active rows hold as equalities up to the solve's accuracy: a nearly dependent
        // set of rows (an ill-conditioned Schur complement) can miss them, and so can rows
        // that no point satisfies together (an infeasible tick). Such a point is no step.
        if active.iter().any(|&i| residual[i].abs() > POLISH_TOLERANCE) {
            return None;
        }
        let violated: Vec<usize> = (0..b.len())
            .filter(|&i| residual[i] > POLISH_TOLERANCE && !active.contains(&i))
            .collect();
        let negative: Vec<usize> = (0..active.len())
            .filter(|&k| lambda[k] < -POLISH_TOLERANCE)
            .collect();
        if violated.is_empty() && negative.is_empty() {
            return Some(x);
        }
        // Drop rows with negative multipliers (highest index first), add violated rows.
        for &k in negative.iter().rev() {
            active.remove(k);
        }
        active.extend(violated);
        active.sort_unstable();
    }
    None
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
        for (s, z) in [(1e-9, 0.5), (0.5, 1e-9)] {
            let x = polish(&h, &c, &g, &b, &[s], &[z]).expect("polished");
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
        let x = polish(&h, &c, &g, &b, &[0.0], &[1.0]).expect("polished");
        assert!(x[0].abs() < 1e-15);
    }

    /// Contradictory rows (x ≤ −1 and −x ≤ −1) have no solution: no polished step.
    #[test]
    fn infeasible_rows_give_none() {
        let h = DMatrix::identity(1, 1);
        let c = DVector::from_vec(vec![0.0]);
        let g = DMatrix::from_row_slice(2, 1, &[1.0, -1.0]);
        let b = DVector::from_vec(vec![-1.0, -1.0]);
        assert!(polish(&h, &c, &g, &b, &[0.0, 0.0], &[1.0, 1.0]).is_none());
    }
}
