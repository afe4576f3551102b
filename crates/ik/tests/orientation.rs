//! The optional orientation task: the hand's plate turned to a target orientation while the
//! hand reaches its position.

use crate::common;

use imitgym_ik::db::DbChain;
use imitgym_ik::{
    DEFAULT_MAX_ITERATIONS, IkError, IkStatus, Kinematics, OrientationTask, QpIk, QpIkOptions,
};
use nalgebra::{Rotation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Position and orientation of random reachable poses are both reached: the position within
/// 1 mm, the orientation within 3e-3 rad. The orientation settles where the posture pull
/// balances it (posture weight² / orientation weight² = 1e-4 times the posture error): about
/// 1e-3 rad at worst on these poses, measured here (the plateau does not move between 50 and
/// 300 extra ticks).
#[test]
fn orientation_task_converges() {
    let kind = DbChain::RightArm;
    let mut chain = kind.chain();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut problem = kind.reach_problem();
    problem
        .orientations
        .push(OrientationTask::new(0, Rotation3::identity()));
    let mut ik = QpIk::new(&mut chain, problem, QpIkOptions::default()).unwrap();
    let mut worst = 0.0_f64;
    for _ in 0..20 {
        let (q, targets) = common::reachable_targets(kind, &mut chain, &mut rng, 0.05);
        let goal = chain.frame(&q, 0).unwrap().rotation;
        ik.set_orientation_target(0, Rotation3::from_matrix(&goal))
            .unwrap();
        let s = ik
            .solve_to(
                &mut chain,
                &targets,
                &kind.rest(),
                1e-3,
                DEFAULT_MAX_ITERATIONS,
            )
            .unwrap();
        assert_eq!(s.status, IkStatus::Converged);
        // solve_to stops on position; a few more ticks settle the orientation.
        let mut q = s.q;
        for _ in 0..50 {
            let step = ik.step(&mut chain, &q, &targets, 0.01).unwrap();
            for (qi, d) in q.iter_mut().zip(&step.dq) {
                *qi += d;
            }
        }
        let f = chain.frame(&q, 0).unwrap();
        let angle = Rotation3::from_matrix(&(f.rotation * goal.transpose())).angle();
        assert!((f.position - targets[0]).norm() <= 1e-3);
        worst = worst.max(angle);
        assert!(angle <= 3e-3, "orientation error {angle} rad");
    }
    println!("orientation: worst settled error {worst:.2e} rad");
}

/// Without the orientation task the plate's orientation is free and ends elsewhere: the task
/// is what turns it.
#[test]
fn without_the_task_the_orientation_is_not_reached() {
    let kind = DbChain::RightArm;
    let mut chain = kind.chain();
    let mut ik = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut far = 0;
    for _ in 0..20 {
        let (q, targets) = common::reachable_targets(kind, &mut chain, &mut rng, 0.05);
        let goal = chain.frame(&q, 0).unwrap().rotation;
        let s = ik
            .solve_to(
                &mut chain,
                &targets,
                &kind.rest(),
                1e-3,
                DEFAULT_MAX_ITERATIONS,
            )
            .unwrap();
        let f = chain.frame(&s.q, 0).unwrap();
        if Rotation3::from_matrix(&(f.rotation * goal.transpose())).angle() > 0.1 {
            far += 1;
        }
    }
    assert!(
        far >= 10,
        "only {far} of 20 plate orientations differ by > 0.1 rad"
    );
}

#[test]
fn orientation_target_index_out_of_range_is_an_error() {
    let kind = DbChain::RightArm;
    let mut chain = kind.chain();
    let mut ik = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default()).unwrap();
    assert!(matches!(
        ik.set_orientation_target(0, Rotation3::identity()),
        Err(IkError::DimensionMismatch { .. })
    ));
    let _ = Vector3::<f64>::zeros();
}
