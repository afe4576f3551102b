//! Properties of every QP tick: the limits hold, zero error gives a zero step, the step is the
//! QP's exact optimum, in-place updates give the same steps as rebuilding every tick, and the
//! fast path (the active-set solve before Clarabel) gives Clarabel's steps.

use crate::common;

use imitgym_ik::db::{DbChain, TABLE_TOP_HEIGHT};
use imitgym_ik::limits::{DEFAULT_MAX_JOINT_VELOCITY, TABLE_MARGIN};
use imitgym_ik::{
    IkProblem, Kinematics, QP_MAX_ITERATIONS, QpIk, QpIkOptions, SiteHalfSpace, StepStatus,
    UpdateMode,
};
use nalgebra::{DMatrix, DVector, Vector3};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The accuracy the issue asks of joint position and velocity limits after a solve.
const JOINT_TOL: f64 = 1e-9;
/// The accuracy the issue asks of the linearised table half-space.
const HALF_SPACE_TOL: f64 = 1e-6;

/// A random tick: configuration anywhere inside the hard limits (also inside the margin band),
/// targets anywhere within 1 m of the hand (also below the table), dt from 2 to 50 ms.
fn random_tick(
    kind: DbChain,
    chain: &mut imitgym_ik::SerialChain,
    rng: &mut ChaCha8Rng,
) -> (Vec<f64>, Vec<Vector3<f64>>, f64) {
    let q = common::sample_q(chain, rng, 0.0);
    let targets = common::hands(kind, chain, &q)
        .into_iter()
        .map(|p| p + Vector3::from_fn(|_, _| rng.random_range(-0.6..0.6)))
        .collect();
    (q, targets, rng.random_range(0.002..0.05))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn limits_hold_after_every_solve(seed in any::<u64>(), which in 0usize..3) {
        let kind = DbChain::ALL[which];
        let mut chain = kind.chain();
        let problem = kind.reach_problem();
        let mut ik = QpIk::new(&mut chain, problem.clone(), QpIkOptions::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (lower, upper) = (chain.lower_limits().to_vec(), chain.upper_limits().to_vec());
        for _ in 0..8 {
            let (q, targets, dt) = random_tick(kind, &mut chain, &mut rng);
            let step = ik.step(&mut chain, &q, &targets, dt).unwrap();
            if step.status != StepStatus::Solved {
                // Infeasible ticks (a joint in its margin band with too small a dt, or a hand
                // far below the table) leave the robot where it is.
                prop_assert_eq!(step.status, StepStatus::Infeasible);
                prop_assert!(step.dq.iter().all(|&d| d == 0.0));
                continue;
            }
            for j in 0..q.len() {
                let next = q[j] + step.dq[j];
                prop_assert!(next >= lower[j] - JOINT_TOL && next <= upper[j] + JOINT_TOL,
                    "joint {j}: {next} outside [{}, {}]", lower[j], upper[j]);
                prop_assert!(step.dq[j].abs() <= DEFAULT_MAX_JOINT_VELOCITY * dt + JOINT_TOL,
                    "joint {j}: step {} over the velocity limit", step.dq[j]);
            }
            // The table half-space, at the linearisation point.
            for half in &problem.half_spaces {
                let frame = chain.frame(&q, half.site).unwrap();
                let predicted = frame.position + &frame.jac_pos * DVector::from_vec(step.dq.clone());
                let before = half.clearance(&frame.position);
                let after = half.clearance(&predicted);
                // `after ≥ (1 − gain) · before`: at least the margin when starting above it.
                let bound = (1.0 - half.gain) * before;
                prop_assert!(after >= bound - HALF_SPACE_TOL,
                    "clearance {after} below {bound} (was {before})");
                if before >= 0.0 {
                    prop_assert!(after >= -HALF_SPACE_TOL);
                }
            }
            // The clip that makes the joint rows exact moves the solver's step only by its
            // feasibility tolerance.
            prop_assert!(step.clipped <= 1e-6, "clipped {}", step.clipped);
        }
    }

    #[test]
    fn zero_task_error_gives_zero_step(seed in any::<u64>(), which in 0usize..3) {
        let kind = DbChain::ALL[which];
        let mut chain = kind.chain();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // A configuration inside the margined limits with the hands above the table, its own
        // hand positions as targets and itself as rest: every task error is zero.
        let (q, targets) = common::reachable_targets(kind, &mut chain, &mut rng, 0.02);
        let mut problem = kind.reach_problem();
        if let Some(posture) = problem.posture.as_mut() {
            posture.rest = q.clone();
        }
        let mut ik = QpIk::new(&mut chain, problem, QpIkOptions::default()).unwrap();
        let step = ik.step(&mut chain, &q, &targets, 0.01).unwrap();
        prop_assert_eq!(step.status, StepStatus::Solved);
        let norm = step.dq.iter().map(|d| d * d).sum::<f64>().sqrt();
        prop_assert!(norm <= 1e-9, "|dq| = {norm:e}");
    }

    #[test]
    fn steps_are_kkt_points(seed in any::<u64>(), which in 0usize..3) {
        let kind = DbChain::ALL[which];
        let mut chain = kind.chain();
        let mut ik = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (q, targets, dt) = random_tick(kind, &mut chain, &mut rng);
        let step = ik.step(&mut chain, &q, &targets, dt).unwrap();
        prop_assume!(step.status == StepStatus::Solved);
        let (h, c) = ik.objective();
        let (g, b) = ik.constraints();
        let kkt = kkt_error(h, c, g, b, &DVector::from_vec(step.dq.clone()));
        prop_assert!(kkt <= 1e-8, "KKT error {kkt:e} (polished: {})", step.polished);
    }
}

/// Independent optimality check of `x` for `min ½xᵀHx + cᵀx s.t. Gx ≤ b`: the largest of the
/// primal violation, and of the stationarity residual and multiplier negativity of the
/// least-squares multipliers on the rows active at `x`.
fn kkt_error(
    h: &DMatrix<f64>,
    c: &DVector<f64>,
    g: &DMatrix<f64>,
    b: &DVector<f64>,
    x: &DVector<f64>,
) -> f64 {
    let slack = b - g * x;
    let primal = (-slack.min()).max(0.0);
    let active: Vec<usize> = (0..b.len()).filter(|&i| slack[i] <= 1e-9).collect();
    let gradient = h * x + c;
    if active.is_empty() {
        return primal.max(gradient.amax());
    }
    // Least-squares multipliers: G_Aᵀ λ = −∇.
    let gt = g.select_rows(active.iter()).transpose();
    let svd = gt.clone().svd(true, true);
    let lambda = svd.solve(&(-&gradient), 1e-12).expect("svd solve");
    let stationarity = (&gt * &lambda + &gradient).amax();
    let dual = (-lambda.min()).max(0.0);
    primal.max(stationarity).max(dual)
}

/// Clarabel without the fast path ([`QpIkOptions::fast_path`] off, every tick an
/// interior-point solve).
fn clarabel_only() -> QpIkOptions {
    QpIkOptions {
        fast_path: false,
        ..QpIkOptions::default()
    }
}

/// Clarabel's ticks: nearly every one is polished onto its active set (the rare unpolished
/// ones are still interior-point solutions; the share is what `POLISH_MAX_ROUNDS` is chosen
/// for), no tick fails, and none needs more than half of `QP_MAX_ITERATIONS`.
#[test]
fn polished_steps_are_kkt_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for kind in DbChain::ALL {
        let mut chain = kind.chain();
        let mut ik = QpIk::new(&mut chain, kind.reach_problem(), clarabel_only()).unwrap();
        let (mut solved, mut polished, mut failed, mut max_qp) = (0, 0, 0, 0);
        for _ in 0..300 {
            let (q, targets, dt) = random_tick(kind, &mut chain, &mut rng);
            let step = ik.step(&mut chain, &q, &targets, dt).unwrap();
            max_qp = max_qp.max(step.qp_iterations);
            if step.status == StepStatus::SolverFailed {
                failed += 1;
            }
            if step.status == StepStatus::Solved {
                solved += 1;
                if step.polished {
                    polished += 1;
                    let (h, c) = ik.objective();
                    let (g, b) = ik.constraints();
                    let kkt = kkt_error(h, c, g, b, &DVector::from_vec(step.dq.clone()));
                    assert!(
                        kkt <= 1e-9,
                        "{kind:?}: polished step with KKT error {kkt:e}"
                    );
                }
            }
        }
        println!(
            "{kind:?}: {polished} of {solved} solved ticks polished; at most {max_qp} \
             interior-point iterations"
        );
        assert_eq!(failed, 0, "{kind:?}: solver failures");
        assert!(
            max_qp * 2 <= QP_MAX_ITERATIONS,
            "{kind:?}: {max_qp} iterations"
        );
        assert!(
            solved >= 200,
            "{kind:?}: only {solved} of 300 ticks feasible"
        );
        assert!(
            polished * 100 >= solved * 98,
            "{kind:?}: {polished}/{solved} polished"
        );
    }
}

#[test]
fn in_place_updates_equal_rebuilding() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for kind in DbChain::ALL {
        let mut chain = kind.chain();
        // Clarabel on every tick: the fast path would leave it little to compare.
        let options = |update| QpIkOptions {
            update,
            ..clarabel_only()
        };
        let mut in_place = QpIk::new(
            &mut chain,
            kind.reach_problem(),
            options(UpdateMode::InPlace),
        )
        .unwrap();
        let mut rebuild = QpIk::new(
            &mut chain,
            kind.reach_problem(),
            options(UpdateMode::Rebuild),
        )
        .unwrap();
        // A reach from rest, tick by tick, both solvers fed the same states.
        let (_, targets) = common::reachable_targets(kind, &mut chain, &mut rng, 0.01);
        let mut q = kind.rest();
        let mut worst: f64 = 0.0;
        for _ in 0..60 {
            let a = in_place.step(&mut chain, &q, &targets, 0.01).unwrap();
            let b = rebuild.step(&mut chain, &q, &targets, 0.01).unwrap();
            assert_eq!(a.status, b.status);
            for (x, y) in a.dq.iter().zip(&b.dq) {
                worst = worst.max((x - y).abs());
            }
            for (qi, d) in q.iter_mut().zip(&a.dq) {
                *qi += d;
            }
        }
        assert!(
            worst <= 1e-8,
            "{kind:?}: in-place and rebuild differ by {worst:e}"
        );
    }
}

/// Reaching for targets under the table: the real (not linearised) hand never goes below the
/// table top, and the margin is eaten into by at most the linearisation error of a step.
#[test]
fn hand_stays_above_the_table() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut lowest = f64::INFINITY;
    for kind in DbChain::ALL {
        let mut chain = kind.chain();
        let mut ik = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default()).unwrap();
        for _ in 0..20 {
            let mut q = kind.rest();
            // Targets 20 cm under the table top, somewhere in front of the robot.
            let targets: Vec<_> = common::hands(kind, &mut chain, &q)
                .into_iter()
                .map(|p| {
                    Vector3::new(
                        p.x + rng.random_range(-0.1..0.2),
                        p.y + rng.random_range(-0.2..0.2),
                        TABLE_TOP_HEIGHT - 0.2,
                    )
                })
                .collect();
            for _ in 0..150 {
                let step = ik.step(&mut chain, &q, &targets, 0.01).unwrap();
                assert_eq!(step.status, StepStatus::Solved);
                for (qi, d) in q.iter_mut().zip(&step.dq) {
                    *qi += d;
                }
                for z in common::hands(kind, &mut chain, &q).iter().map(|p| p.z) {
                    lowest = lowest.min(z);
                }
            }
        }
    }
    println!("lowest hand height {lowest:.5} m (table {TABLE_TOP_HEIGHT}, margin {TABLE_MARGIN})");
    assert!(
        lowest >= TABLE_TOP_HEIGHT + TABLE_MARGIN - 1e-3,
        "lowest {lowest}"
    );
}

/// A half-space on a site is a general row: with it alone (no joint rows) the QP still works.
#[test]
fn half_space_alone_is_a_valid_problem() {
    let mut chain = DbChain::RightArm.chain();
    let problem = IkProblem {
        positions: vec![imitgym_ik::PositionTask::new(0)],
        damping: Some(imitgym_ik::DampingTask::default()),
        half_spaces: vec![SiteHalfSpace::above(0, TABLE_TOP_HEIGHT)],
        ..IkProblem::default()
    };
    let mut ik = QpIk::new(&mut chain, problem, QpIkOptions::default()).unwrap();
    assert_eq!(ik.n_constraints(), 1);
    let q = DbChain::RightArm.rest();
    let hand = chain.frame(&q, 0).unwrap().position;
    let target = Vector3::new(hand.x, hand.y, TABLE_TOP_HEIGHT - 0.5);
    let step = ik.step(&mut chain, &q, &[target], 0.01).unwrap();
    assert_eq!(step.status, StepStatus::Solved);
    let frame = chain.frame(&q, 0).unwrap();
    let predicted = frame.position + &frame.jac_pos * DVector::from_vec(step.dq);
    // Without velocity limits the full-gain step would reach 0.5 m down; the row stops it.
    let half = SiteHalfSpace::above(0, TABLE_TOP_HEIGHT);
    let floor = (1.0 - half.gain) * half.clearance(&frame.position);
    assert!(half.clearance(&predicted) >= floor - HALF_SPACE_TOL);
    assert!(
        half.clearance(&predicted) <= floor + 1e-6,
        "the row is active"
    );
}

/// A problem without any limit has no constraint rows; Clarabel accepts it.
#[test]
fn unconstrained_problem_solves() {
    let mut chain = DbChain::RightArm.chain();
    let problem = IkProblem {
        positions: vec![imitgym_ik::PositionTask::new(0)],
        damping: Some(imitgym_ik::DampingTask::default()),
        ..IkProblem::default()
    };
    let mut ik = QpIk::new(&mut chain, problem, clarabel_only()).unwrap();
    assert_eq!(ik.n_constraints(), 0);
    let q = DbChain::RightArm.rest();
    let hand = chain.frame(&q, 0).unwrap().position;
    let step = ik
        .step(&mut chain, &q, &[hand + Vector3::new(0.0, 0.0, 0.01)], 0.01)
        .unwrap();
    assert_eq!(step.status, StepStatus::Solved);
    let (h, c) = ik.objective();
    let exact = -h.clone().cholesky().unwrap().solve(c);
    let diff = (DVector::from_vec(step.dq) - exact).amax();
    assert!(diff <= 1e-12, "differs from −H⁻¹c by {diff:e}");
}

/// The fast path against Clarabel, both fed the same ticks: random ones (targets up to 60 cm
/// away, any dt: many leave the limits and need rows) and every tick of reaches from rest to
/// reachable targets (the planner's ticks). Where the fast path took a tick its step is a KKT
/// point, and equals Clarabel's step to 1e-8 wherever Clarabel's was polished onto its active
/// set (where it was not, Clarabel's is the interior-point solution and the fast path's the
/// exact optimum). Prints the share of ticks on each path.
#[test]
fn fast_path_steps_are_clarabels_steps() {
    let mut rng = ChaCha8Rng::seed_from_u64(23);
    for kind in DbChain::ALL {
        let mut chain = kind.chain();
        let mut fast = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default()).unwrap();
        let mut clarabel = QpIk::new(&mut chain, kind.reach_problem(), clarabel_only()).unwrap();
        let mut ticks: Vec<(Vec<f64>, Vec<Vector3<f64>>, f64)> = (0..300)
            .map(|_| random_tick(kind, &mut chain, &mut rng))
            .collect();
        for _ in 0..10 {
            let (_, targets) = common::reachable_targets(kind, &mut chain, &mut rng, 0.01);
            let mut q = kind.rest();
            for _ in 0..40 {
                let step = clarabel.step(&mut chain, &q, &targets, 0.01).unwrap();
                ticks.push((q.clone(), targets.clone(), 0.01));
                for (qi, d) in q.iter_mut().zip(&step.dq) {
                    *qi += d;
                }
            }
        }
        let (mut on_fast, mut unpolished, mut worst) = (0, 0, 0.0_f64);
        for (q, targets, dt) in &ticks {
            let a = fast.step(&mut chain, q, targets, *dt).unwrap();
            let b = clarabel.step(&mut chain, q, targets, *dt).unwrap();
            assert!(b.interior_point, "fast_path off: every tick is Clarabel's");
            assert_eq!(a.status, b.status, "{kind:?}");
            if a.interior_point || a.status != StepStatus::Solved {
                continue;
            }
            on_fast += 1;
            assert_eq!(a.qp_iterations, 0);
            let (h, c) = fast.objective();
            let (g, bb) = fast.constraints();
            let kkt = kkt_error(h, c, g, bb, &DVector::from_vec(a.dq.clone()));
            assert!(
                kkt <= 1e-9,
                "{kind:?}: fast-path step with KKT error {kkt:e}"
            );
            if !b.polished {
                unpolished += 1;
                continue;
            }
            for (x, y) in a.dq.iter().zip(&b.dq) {
                worst = worst.max((x - y).abs());
            }
        }
        println!(
            "{kind:?}: {on_fast} of {} ticks on the fast path, the rest Clarabel's; fast-path \
             steps within {worst:e} of Clarabel's polished ones ({unpolished} fast-path ticks \
             where Clarabel's was not polished)",
            ticks.len()
        );
        assert!(
            worst <= 1e-8,
            "{kind:?}: fast path and Clarabel differ by {worst:e}"
        );
        // Both paths were exercised: the comparison compared something.
        assert!(on_fast > 0 && on_fast < ticks.len(), "{kind:?}: {on_fast}");
    }
}
