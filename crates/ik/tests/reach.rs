//! Reaching: 200 seeded random reachable targets on the 7-DOF analytic DB arm by the QP from
//! rest (all within 1 mm, joint limits never violated), the pseudo-inverse baseline on the
//! same targets (its limit violations and failures counted), out-of-reach targets, the
//! posture pull's bias and two-hand reaches on the 17-DOF chain.

use crate::common;

use imitgym_ik::db::{DbChain, FOREARM, HAND, UPPER_ARM};
use imitgym_ik::workload::target_sets;
use imitgym_ik::{
    DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE, IkStatus, Kinematics, PseudoInverseIk,
    PseudoInverseOptions, QpIk, QpIkOptions, StepStatus, limit_violation,
};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N_TARGETS: usize = 200;
const SEED: u64 = 2004;

/// The 200 targets: hands of random configurations inside the margined limits, above the
/// table by the margin.
fn targets() -> Vec<Vector3<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    target_sets(DbChain::RightArm, N_TARGETS, &mut || rng.random())
        .expect("preset frames")
        .into_iter()
        .map(|t| t[0])
        .collect()
}

#[test]
fn qp_reaches_200_random_targets() {
    let kind = DbChain::RightArm;
    let mut chain = kind.chain();
    let mut ik = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default()).unwrap();
    let rest = kind.rest();
    let mut iterations = Vec::new();
    for (i, target) in targets().iter().enumerate() {
        let s = ik
            .solve_to(
                &mut chain,
                &[*target],
                &rest,
                DEFAULT_TOLERANCE,
                DEFAULT_MAX_ITERATIONS,
            )
            .unwrap();
        assert_eq!(
            s.status,
            IkStatus::Converged,
            "target {i} {target:?}: {s:?}"
        );
        // Independent check of the reported residual.
        let reached = chain.frame(&s.q, 0).unwrap().position;
        assert!((reached - target).norm() <= DEFAULT_TOLERANCE, "target {i}");
        assert_eq!(s.max_limit_violation, 0.0, "target {i}: limits violated");
        assert_eq!(
            limit_violation(&s.q, chain.lower_limits(), chain.upper_limits()),
            0.0
        );
        iterations.push(s.iterations);
    }
    iterations.sort_unstable();
    println!(
        "QP: {N_TARGETS}/{N_TARGETS} within 1 mm; iterations median {} p99 {} max {}",
        iterations[N_TARGETS / 2],
        iterations[N_TARGETS * 99 / 100],
        iterations[N_TARGETS - 1]
    );
    // DEFAULT_MAX_ITERATIONS leaves room: the slowest reach needs under half of it.
    assert!(iterations[N_TARGETS - 1] * 2 < DEFAULT_MAX_ITERATIONS);
}

/// The baseline on the same targets, measured: how many it reaches, how many of its reaches
/// leave the joint limits and by how much. The counts are printed; what is asserted is that
/// the measurement is right (an independent step-by-step replay gives the same violation and
/// outcome) and that the baseline's weakness shows (it does violate limits), since a baseline
/// that never leaves its limits on these targets would make the QP's hard limits moot.
#[test]
fn pseudo_inverse_baseline_is_measured() {
    let kind = DbChain::RightArm;
    let mut chain = kind.chain();
    let problem = kind.reach_problem();
    let mut pinv =
        PseudoInverseIk::new(&mut chain, &problem, PseudoInverseOptions::default()).unwrap();
    let rest = kind.rest();
    let (lower, upper) = (chain.lower_limits().to_vec(), chain.upper_limits().to_vec());
    let (mut converged, mut violating, mut worst) = (0, 0, 0.0_f64);
    let mut iterations = Vec::new();
    for target in targets() {
        let s = pinv
            .solve_to(
                &mut chain,
                &[target],
                &rest,
                DEFAULT_TOLERANCE,
                DEFAULT_MAX_ITERATIONS,
            )
            .unwrap();
        // Replay the iterations by hand.
        let mut q = rest.clone();
        let mut violation = 0.0_f64;
        let mut reached_at = None;
        for it in 0..DEFAULT_MAX_ITERATIONS {
            let step = pinv.step(&mut chain, &q, &[target], 0.01).unwrap();
            assert_eq!(step.status, StepStatus::Solved);
            if step.residual <= DEFAULT_TOLERANCE {
                reached_at = Some(it);
                break;
            }
            for (qi, d) in q.iter_mut().zip(&step.dq) {
                *qi += d;
            }
            violation = violation.max(limit_violation(&q, &lower, &upper));
        }
        assert_eq!(s.max_limit_violation, violation);
        match reached_at {
            Some(it) => {
                assert_eq!(s.status, IkStatus::Converged);
                assert_eq!(s.iterations, it);
                converged += 1;
                iterations.push(it);
            }
            None => assert_eq!(s.status, IkStatus::MaxIterations),
        }
        if violation > 0.0 {
            violating += 1;
        }
        worst = worst.max(violation);
    }
    iterations.sort_unstable();
    println!(
        "pseudo-inverse: {converged}/{N_TARGETS} within 1 mm, {violating}/{N_TARGETS} reaches \
         violate joint limits (worst by {worst:.3} rad); iterations median {}",
        iterations.get(iterations.len() / 2).copied().unwrap_or(0)
    );
    assert!(
        violating > 0,
        "the baseline has no hard limits; it should show"
    );
}

/// A target 2 m in front of the shoulder: the arm ends stretched toward it, the residual is
/// the distance minus the arm's length (to a few mm: the elbow keeps its margin), no NaN.
#[test]
fn out_of_reach_target_ends_without_nan() {
    let kind = DbChain::RightArm;
    let mut chain = kind.chain();
    let shoulder = chain.base();
    let target = shoulder + Vector3::new(2.0, 0.0, 0.0);
    let reach = UPPER_ARM + FOREARM + HAND;
    let rest = kind.rest();
    let mut qp = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default()).unwrap();
    let s = qp
        .solve_to(
            &mut chain,
            &[target],
            &rest,
            DEFAULT_TOLERANCE,
            DEFAULT_MAX_ITERATIONS,
        )
        .unwrap();
    assert!(
        matches!(s.status, IkStatus::MaxIterations | IkStatus::Infeasible),
        "{s:?}"
    );
    assert!(s.q.iter().all(|v| v.is_finite()) && s.residual.is_finite());
    assert_eq!(s.max_limit_violation, 0.0);
    let gap = s.residual - (2.0 - reach);
    assert!(
        (0.0..0.005).contains(&gap),
        "residual {} vs {}",
        s.residual,
        2.0 - reach
    );
    // The returned q is the closest visited: its residual is the reported one.
    let at_q = (chain.frame(&s.q, 0).unwrap().position - target).norm();
    assert!((at_q - s.residual).abs() < 1e-12);

    let mut pinv =
        PseudoInverseIk::new(&mut chain, &kind.reach_problem(), Default::default()).unwrap();
    let p = pinv
        .solve_to(
            &mut chain,
            &[target],
            &rest,
            DEFAULT_TOLERANCE,
            DEFAULT_MAX_ITERATIONS,
        )
        .unwrap();
    assert_eq!(p.status, IkStatus::MaxIterations);
    assert!(p.q.iter().all(|v| v.is_finite()) && p.residual.is_finite());
    assert!(p.residual >= 2.0 - reach - 1e-9);
}

/// Run long enough, the QP's residual settles where the posture pull balances the position
/// task; with `POSTURE_WEIGHT` that bias is far below the 1 mm tolerance.
#[test]
fn posture_pull_does_not_bias_the_reach() {
    let kind = DbChain::RightArm;
    let mut chain = kind.chain();
    let mut ik = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default()).unwrap();
    let rest = kind.rest();
    let mut worst = 0.0_f64;
    for target in targets().into_iter().take(20) {
        // A tolerance no step can meet: the solve runs out its budget at the plateau.
        let s = ik
            .solve_to(&mut chain, &[target], &rest, 1e-12, 400)
            .unwrap();
        worst = worst.max(s.residual);
    }
    println!("posture bias: worst plateau residual {worst:.2e} m");
    assert!(worst < 1e-4, "posture pull biases the reach by {worst} m");
}

/// The 17-DOF chain (trunk and both arms) reaches two hand targets at once.
#[test]
fn both_hands_reach_their_targets() {
    let kind = DbChain::TrunkBothArms;
    let mut chain = kind.chain();
    let mut ik = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    for _ in 0..20 {
        let (_, targets) = common::reachable_targets(kind, &mut chain, &mut rng, 0.01);
        let s = ik
            .solve_to(
                &mut chain,
                &targets,
                &kind.rest(),
                DEFAULT_TOLERANCE,
                DEFAULT_MAX_ITERATIONS,
            )
            .unwrap();
        assert_eq!(s.status, IkStatus::Converged, "{targets:?}: {s:?}");
        for (site, t) in kind.hand_sites().into_iter().zip(&targets) {
            assert!((chain.frame(&s.q, site).unwrap().position - t).norm() <= DEFAULT_TOLERANCE);
        }
        assert_eq!(s.max_limit_violation, 0.0);
    }
}

/// Without a velocity limit to bound the step, the position task's Levenberg–Marquardt term
/// is what keeps far reaches from overshooting: with `POSITION_LM_DAMPING` all 200 targets are
/// reached (without it, the same run leaves one in a few hundred iterations, measured when
/// choosing the constant).
#[test]
fn lm_damping_reaches_all_targets_without_velocity_limits() {
    let kind = DbChain::RightArm;
    let mut chain = kind.chain();
    let mut problem = kind.reach_problem();
    problem.velocity_limits = None;
    let mut ik = QpIk::new(&mut chain, problem, QpIkOptions::default()).unwrap();
    let mut iterations = Vec::new();
    for (i, target) in targets().iter().enumerate() {
        let s = ik
            .solve_to(
                &mut chain,
                &[*target],
                &kind.rest(),
                DEFAULT_TOLERANCE,
                DEFAULT_MAX_ITERATIONS,
            )
            .unwrap();
        assert_eq!(s.status, IkStatus::Converged, "target {i}: {s:?}");
        assert_eq!(s.max_limit_violation, 0.0);
        iterations.push(s.iterations);
    }
    iterations.sort_unstable();
    println!(
        "QP without velocity limits: iterations median {} max {}",
        iterations[N_TARGETS / 2],
        iterations[N_TARGETS - 1]
    );
}
