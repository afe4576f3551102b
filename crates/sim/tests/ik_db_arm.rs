//! The IK on the real DB model: MuJoCo Jacobians against finite differences, and 200 seeded
//! random reachable targets for the right arm, QP against the paper's pseudo-inverse.

use imitgym_ik::testing::check_jacobian_fd;
use imitgym_ik::{
    DampingTask, IkProblem, IkStatus, JointPositionLimit, Kinematics, PositionTask, PostureTask,
    PseudoInverseIk, PseudoInverseOptions, QpIk, QpIkOptions, VelocityLimit, limit_violation,
};
use imitgym_sim::{Hand, MjKinematics, REST_POSTURE, Scene};
use nalgebra::Vector3;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_q(kin: &MjKinematics, rng: &mut impl Rng) -> Vec<f64> {
    kin.lower_limits()
        .iter()
        .zip(kin.upper_limits())
        .map(|(&lo, &hi)| rng.random_range(lo..=hi))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn mujoco_jacobians_equal_finite_differences(seed in 0u64..10_000, chain in 0usize..3) {
        let scene = Scene::builtin().unwrap();
        let mut kin = match chain {
            0 => MjKinematics::arm(&scene, Hand::Right).unwrap(),
            1 => MjKinematics::arm_and_trunk(&scene, Hand::Left).unwrap(),
            _ => MjKinematics::both_arms_and_trunk(&scene).unwrap(),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let q = random_q(&kin, &mut rng);
        for site in 0..if chain == 2 { 2 } else { 1 } {
            // eps = 1e-4: the rotation check takes the angle of a tiny rotation, which loses digits below it.
            let err = check_jacobian_fd(&mut kin, &q, site, 1e-4).unwrap();
            prop_assert!(err < 1e-6, "chain {chain} site {site}: max error {err}");
        }
    }
}

#[test]
fn right_arm_reaches_200_random_targets_within_1_mm_without_limit_violations() {
    let scene = Scene::builtin().unwrap();
    let mut kin = MjKinematics::arm(&scene, Hand::Right).unwrap();
    let rest = kin.chain_q(&REST_POSTURE);
    let problem = IkProblem {
        positions: vec![PositionTask::new(0)],
        posture: Some(PostureTask::new(rest.clone())),
        damping: Some(DampingTask::default()),
        joint_limits: Some(JointPositionLimit::default()),
        velocity_limits: Some(VelocityLimit::uniform(7, 5.0)),
        ..IkProblem::default()
    };
    let mut qp = QpIk::new(&mut kin, problem.clone(), QpIkOptions::default()).unwrap();
    let mut pinv =
        PseudoInverseIk::new(&mut kin, &problem, PseudoInverseOptions::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2004);
    let (lo, hi) = (kin.lower_limits().to_vec(), kin.upper_limits().to_vec());
    let (mut qp_fail, mut qp_violations) = (0, 0);
    let (mut pinv_fail, mut pinv_violations, mut pinv_worst) = (0, 0, 0.0f64);
    let mut iterations = Vec::new();
    for _ in 0..200 {
        let q_goal = random_q(&kin, &mut rng);
        let target: Vector3<f64> = kin.frame(&q_goal, 0).unwrap().position;
        let s = qp.solve_to(&mut kin, &[target], &rest, 1e-3, 1000).unwrap();
        if s.status != IkStatus::Converged || s.residual > 1e-3 {
            qp_fail += 1;
        }
        if s.max_limit_violation > 1e-9 || limit_violation(&s.q, &lo, &hi) > 1e-9 {
            qp_violations += 1;
        }
        iterations.push(s.iterations);
        let p = pinv
            .solve_to(&mut kin, &[target], &rest, 1e-3, 1000)
            .unwrap();
        if p.status != IkStatus::Converged {
            pinv_fail += 1;
        }
        if p.max_limit_violation > 1e-9 {
            pinv_violations += 1;
            pinv_worst = pinv_worst.max(p.max_limit_violation);
        }
    }
    iterations.sort_unstable();
    eprintln!(
        "DB right arm, 200 targets: QP {qp_fail} failures, {qp_violations} limit violations, median {} iterations; \
         pseudo-inverse {pinv_fail} failures, {pinv_violations} runs leaving the limits (worst {pinv_worst:.3} rad)",
        iterations[100]
    );
    // The QP's guarantee is asserted; the baseline's numbers are reported, not asserted.
    assert_eq!(qp_violations, 0);
    assert_eq!(qp_fail, 0, "every reachable target reached within 1 mm");
}
