//! Malformed input is an `Err` at construction (or at the call that received it), one test per
//! kind of mistake; numerical outcomes (infeasible, solver failure) are statuses.

use imitgym_ik::db::DbChain;
use imitgym_ik::{
    IkError, IkProblem, IkStatus, JointPositionLimit, Kinematics, PositionTask, PostureTask,
    PseudoInverseIk, PseudoInverseOptions, QpIk, QpIkOptions, SerialChain, SiteFrame,
    SiteHalfSpace, StepStatus, VelocityLimit,
};
use nalgebra::{Matrix3, Matrix3xX, Vector3};

fn arm() -> SerialChain {
    DbChain::RightArm.chain()
}

fn qp(problem: IkProblem) -> Result<QpIk, IkError> {
    QpIk::new(&mut arm(), problem, QpIkOptions::default())
}

fn default_qp() -> (SerialChain, QpIk) {
    let mut chain = arm();
    let ik = QpIk::new(
        &mut chain,
        DbChain::RightArm.reach_problem(),
        QpIkOptions::default(),
    )
    .unwrap();
    (chain, ik)
}

fn rest() -> Vec<f64> {
    DbChain::RightArm.rest()
}

fn hand() -> Vector3<f64> {
    arm().frame(&rest(), 0).unwrap().position
}

#[test]
fn step_with_wrong_q_length() {
    let (mut chain, mut ik) = default_qp();
    let err = ik
        .step(&mut chain, &rest()[..6], &[hand()], 0.01)
        .unwrap_err();
    assert_eq!(
        err,
        IkError::DimensionMismatch {
            what: "q",
            expected: 7,
            found: 6
        }
    );
}

#[test]
fn step_with_wrong_number_of_targets() {
    let (mut chain, mut ik) = default_qp();
    let err = ik
        .step(&mut chain, &rest(), &[hand(), hand()], 0.01)
        .unwrap_err();
    assert_eq!(
        err,
        IkError::DimensionMismatch {
            what: "targets",
            expected: 1,
            found: 2
        }
    );
}

#[test]
fn step_with_nan_in_q() {
    let (mut chain, mut ik) = default_qp();
    let mut q = rest();
    q[3] = f64::NAN;
    let err = ik.step(&mut chain, &q, &[hand()], 0.01).unwrap_err();
    assert!(matches!(
        err,
        IkError::NonFinite {
            what: "q",
            index: 3,
            ..
        }
    ));
}

#[test]
fn step_with_nan_target() {
    let (mut chain, mut ik) = default_qp();
    let target = Vector3::new(0.5, f64::NAN, 1.0);
    let err = ik.step(&mut chain, &rest(), &[target], 0.01).unwrap_err();
    assert!(matches!(
        err,
        IkError::NonFinite {
            what: "target",
            index: 1,
            ..
        }
    ));
}

#[test]
fn step_with_non_positive_dt() {
    let (mut chain, mut ik) = default_qp();
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        let err = ik.step(&mut chain, &rest(), &[hand()], dt).unwrap_err();
        assert!(
            matches!(err, IkError::InvalidParameter { name: "dt", .. }),
            "{dt}"
        );
    }
}

#[test]
fn step_with_a_kinematics_of_another_size() {
    let (_, mut ik) = default_qp();
    let mut other = DbChain::TrunkRightArm.chain();
    let err = ik.step(&mut other, &rest(), &[hand()], 0.01).unwrap_err();
    assert!(matches!(
        err,
        IkError::DimensionMismatch {
            expected: 7,
            found: 10,
            ..
        }
    ));
}

#[test]
fn posture_rest_of_wrong_length() {
    let mut problem = DbChain::RightArm.reach_problem();
    problem.posture = Some(PostureTask::new(vec![0.0; 6]));
    assert!(matches!(
        qp(problem),
        Err(IkError::DimensionMismatch {
            what: "PostureTask::rest",
            expected: 7,
            found: 6
        })
    ));
}

#[test]
fn posture_weights_of_wrong_length() {
    let mut problem = DbChain::RightArm.reach_problem();
    if let Some(p) = problem.posture.as_mut() {
        p.weights.pop();
    }
    assert!(matches!(
        qp(problem),
        Err(IkError::DimensionMismatch {
            what: "PostureTask::weights",
            ..
        })
    ));
}

#[test]
fn velocity_limit_of_wrong_length() {
    let mut problem = DbChain::RightArm.reach_problem();
    problem.velocity_limits = Some(VelocityLimit::uniform(8, 4.0));
    assert!(matches!(
        qp(problem),
        Err(IkError::DimensionMismatch {
            what: "VelocityLimit::max_velocity",
            expected: 7,
            found: 8
        })
    ));
}

#[test]
fn velocity_limit_not_positive() {
    let mut problem = DbChain::RightArm.reach_problem();
    problem.velocity_limits = Some(VelocityLimit::uniform(7, 0.0));
    assert!(matches!(qp(problem), Err(IkError::InvalidParameter { .. })));
}

#[test]
fn joint_limit_gain_out_of_range() {
    let mut problem = DbChain::RightArm.reach_problem();
    problem.joint_limits = Some(JointPositionLimit {
        gain: 1.5,
        ..Default::default()
    });
    assert!(matches!(
        qp(problem),
        Err(IkError::InvalidParameter {
            name: "JointPositionLimit::gain",
            ..
        })
    ));
}

#[test]
fn joint_limit_margin_wider_than_a_range() {
    let mut problem = DbChain::RightArm.reach_problem();
    // WFE's range is 0.78 rad: a 0.5 rad margin on both sides leaves nothing.
    problem.joint_limits = Some(JointPositionLimit {
        margin: 0.5,
        ..Default::default()
    });
    assert!(matches!(qp(problem), Err(IkError::InvalidParameter { .. })));
}

#[test]
fn position_task_gain_out_of_range() {
    let mut problem = DbChain::RightArm.reach_problem();
    problem.positions[0].gain = -0.1;
    assert!(matches!(qp(problem), Err(IkError::InvalidParameter { .. })));
}

#[test]
fn position_task_on_an_unknown_site() {
    let mut problem = DbChain::RightArm.reach_problem();
    problem.positions.push(PositionTask::new(3));
    assert!(matches!(
        qp(problem),
        Err(IkError::UnknownSite {
            site: 3,
            n_sites: 1
        })
    ));
}

#[test]
fn half_space_on_an_unknown_site() {
    let mut problem = DbChain::RightArm.reach_problem();
    problem.half_spaces.push(SiteHalfSpace::above(2, 0.8));
    assert!(matches!(
        qp(problem),
        Err(IkError::UnknownSite { site: 2, .. })
    ));
}

#[test]
fn half_space_with_zero_normal() {
    let mut problem = DbChain::RightArm.reach_problem();
    problem.half_spaces[0].normal = Vector3::zeros();
    assert!(matches!(qp(problem), Err(IkError::InvalidParameter { .. })));
}

#[test]
fn problem_without_position_task() {
    let mut problem = DbChain::RightArm.reach_problem();
    problem.positions.clear();
    problem.half_spaces.clear();
    assert_eq!(qp(problem).unwrap_err(), IkError::NoPositionTask);
}

#[test]
fn solve_to_with_non_positive_tolerance() {
    let (mut chain, mut ik) = default_qp();
    let err = ik
        .solve_to(&mut chain, &[hand()], &rest(), 0.0, 10)
        .unwrap_err();
    assert!(matches!(
        err,
        IkError::InvalidParameter {
            name: "tolerance",
            ..
        }
    ));
}

#[test]
fn solve_to_with_wrong_q0_length() {
    let (mut chain, mut ik) = default_qp();
    let err = ik
        .solve_to(&mut chain, &[hand()], &[0.0; 8], 1e-3, 10)
        .unwrap_err();
    assert!(matches!(
        err,
        IkError::DimensionMismatch {
            what: "q",
            expected: 7,
            found: 8
        }
    ));
}

#[test]
fn pseudo_inverse_with_negative_damping() {
    let options = PseudoInverseOptions {
        damping: -1.0,
        ..Default::default()
    };
    let err =
        PseudoInverseIk::new(&mut arm(), &DbChain::RightArm.reach_problem(), options).unwrap_err();
    assert!(matches!(err, IkError::InvalidParameter { .. }));
}

/// A user kinematics with broken limits or frames, to check what the solver checks.
struct Custom {
    lower: Vec<f64>,
    upper: Vec<f64>,
    jac_cols: usize,
}

impl Kinematics for Custom {
    fn dof(&self) -> usize {
        2
    }
    fn lower_limits(&self) -> &[f64] {
        &self.lower
    }
    fn upper_limits(&self) -> &[f64] {
        &self.upper
    }
    fn frame(&mut self, _q: &[f64], _site: usize) -> Result<SiteFrame, IkError> {
        Ok(SiteFrame {
            position: Vector3::zeros(),
            rotation: Matrix3::identity(),
            jac_pos: Matrix3xX::zeros(self.jac_cols),
            jac_rot: Matrix3xX::zeros(self.jac_cols),
        })
    }
}

fn custom_problem() -> IkProblem {
    IkProblem {
        positions: vec![PositionTask::new(0)],
        joint_limits: Some(JointPositionLimit::default()),
        ..IkProblem::default()
    }
}

#[test]
fn kinematics_with_lower_above_upper() {
    let mut kin = Custom {
        lower: vec![-1.0, 1.0],
        upper: vec![1.0, 0.5],
        jac_cols: 2,
    };
    let err = QpIk::new(&mut kin, custom_problem(), QpIkOptions::default()).unwrap_err();
    assert_eq!(
        err,
        IkError::InvalidLimits {
            joint: 1,
            lower: 1.0,
            upper: 0.5
        }
    );
}

#[test]
fn kinematics_with_nan_limit() {
    let mut kin = Custom {
        lower: vec![f64::NAN, -1.0],
        upper: vec![1.0, 1.0],
        jac_cols: 2,
    };
    let err = QpIk::new(&mut kin, custom_problem(), QpIkOptions::default()).unwrap_err();
    assert!(matches!(err, IkError::InvalidLimits { joint: 0, .. }));
}

#[test]
fn kinematics_with_limits_of_wrong_length() {
    let mut kin = Custom {
        lower: vec![-1.0],
        upper: vec![1.0, 1.0],
        jac_cols: 2,
    };
    let err = QpIk::new(&mut kin, custom_problem(), QpIkOptions::default()).unwrap_err();
    assert!(matches!(
        err,
        IkError::DimensionMismatch {
            what: "lower limits",
            ..
        }
    ));
}

#[test]
fn kinematics_with_wrong_jacobian_width() {
    let mut kin = Custom {
        lower: vec![-1.0; 2],
        upper: vec![1.0; 2],
        jac_cols: 3,
    };
    let err = QpIk::new(&mut kin, custom_problem(), QpIkOptions::default()).unwrap_err();
    assert!(matches!(
        err,
        IkError::DimensionMismatch {
            expected: 2,
            found: 3,
            ..
        }
    ));
}

/// Unlimited joints (infinite limits) are allowed: they just get no position-limit bound.
#[test]
fn kinematics_with_unlimited_joints_is_fine() {
    let mut kin = Custom {
        lower: vec![f64::NEG_INFINITY, -1.0],
        upper: vec![f64::INFINITY, 1.0],
        jac_cols: 2,
    };
    let ik = QpIk::new(&mut kin, custom_problem(), QpIkOptions::default()).unwrap();
    assert_eq!(ik.n_constraints(), 2);
}

/// A joint outside its margined range that the velocity limit cannot bring back in one tick:
/// the tick is infeasible (a status, not an error), and `solve_to` says so and returns q0.
#[test]
fn conflicting_limits_are_infeasible_not_an_error() {
    let mut chain = arm();
    let mut problem = DbChain::RightArm.reach_problem();
    problem.joint_limits = Some(JointPositionLimit {
        margin: 0.2,
        gain: 1.0,
    });
    problem.velocity_limits = Some(VelocityLimit::uniform(7, 1.0));
    let mut ik = QpIk::new(&mut chain, problem, QpIkOptions::default()).unwrap();
    let mut q = rest();
    q[3] = 0.0; // the elbow at its hard stop, 0.2 rad inside the margin band
    let step = ik.step(&mut chain, &q, &[hand()], 0.01).unwrap();
    assert_eq!(step.status, StepStatus::Infeasible);
    assert!(step.dq.iter().all(|&d| d == 0.0));
    let s = ik.solve_to(&mut chain, &[hand()], &q, 1e-3, 50).unwrap();
    assert_eq!(s.status, IkStatus::Infeasible);
    assert_eq!(s.q, q);
    assert_eq!(s.iterations, 0);
}

/// A QP iteration cap too small to converge: the tick reports `SolverFailed` with a zero step.
#[test]
fn solver_failure_is_a_status() {
    let mut chain = arm();
    // Clarabel on every tick (the fast path would solve this one without it).
    let options = QpIkOptions {
        qp_max_iterations: 1,
        fast_path: false,
        ..Default::default()
    };
    let mut ik = QpIk::new(&mut chain, DbChain::RightArm.reach_problem(), options).unwrap();
    let target = hand() + Vector3::new(0.1, 0.1, -0.1);
    let step = ik.step(&mut chain, &rest(), &[target], 0.01).unwrap();
    assert_eq!(step.status, StepStatus::SolverFailed);
    assert!(step.dq.iter().all(|&d| d == 0.0));
    let s = ik
        .solve_to(&mut chain, &[target], &rest(), 1e-3, 50)
        .unwrap();
    assert_eq!(s.status, IkStatus::SolverFailed);
}

#[test]
fn options_out_of_range() {
    let options = QpIkOptions {
        qp_max_iterations: 0,
        ..Default::default()
    };
    let err = QpIk::new(&mut arm(), DbChain::RightArm.reach_problem(), options).unwrap_err();
    assert!(matches!(err, IkError::InvalidParameter { .. }));
    let options = QpIkOptions {
        solve_dt: 0.0,
        ..Default::default()
    };
    let err = QpIk::new(&mut arm(), DbChain::RightArm.reach_problem(), options).unwrap_err();
    assert!(matches!(err, IkError::InvalidParameter { .. }));
}

/// The undamped pseudo-inverse at a singularity (the arm hanging straight: no radial motion)
/// cannot factor `J Jᵀ`: a `SolverFailed` status with a zero step, not a panic or NaN.
#[test]
fn undamped_pseudo_inverse_at_a_singularity_is_a_status() {
    let mut chain = arm();
    let options = PseudoInverseOptions {
        damping: 0.0,
        ..Default::default()
    };
    let mut pinv =
        PseudoInverseIk::new(&mut chain, &DbChain::RightArm.reach_problem(), options).unwrap();
    let q = [0.0; 7];
    let target = chain.frame(&q, 0).unwrap().position + Vector3::new(0.0, 0.0, 0.1);
    let step = pinv.step(&mut chain, &q, &[target], 0.01).unwrap();
    assert_eq!(step.status, StepStatus::SolverFailed);
    assert!(step.dq.iter().all(|&d| d == 0.0));
    // With the default damping the same tick is solved.
    let mut damped = PseudoInverseIk::new(
        &mut chain,
        &DbChain::RightArm.reach_problem(),
        Default::default(),
    )
    .unwrap();
    let step = damped.step(&mut chain, &q, &[target], 0.01).unwrap();
    assert_eq!(step.status, StepStatus::Solved);
    assert!(step.dq.iter().all(|d| d.is_finite()));
}
