//! The analytic chain's Jacobians equal finite differences (mink's Jacobian test), and so do
//! the position and orientation tasks' Jacobians.

use crate::common;

use imitgym_ik::db::DbChain;
use imitgym_ik::testing::{check_jacobian_fd, check_task_jacobian_fd};
use imitgym_ik::{IkError, Kinematics, OrientationTask, PositionTask, SiteFrame};
use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Central differences with ε = 1e-6 rad are exact to ~1e-10 on these metre-sized chains.
const FD_EPS: f64 = 1e-6;
const FD_TOL: f64 = 1e-7;
/// Angles (rad) this close to π are left out of the orientation task's check. There the
/// rotation vector comes from a vanishing antisymmetric part, so its rounding error grows as
/// 1/(π − θ), and the central difference divides it by 2ε: at π − 5.3e-5 rad the difference
/// is off by 3.5e-6 while the analytic Jacobian is right (the seed in the regressions file);
/// beyond 1e-3 rad it is within the 1e-6 tolerance. A step of ±ε may also cross π itself,
/// where the rotation vector flips. `so3`'s own tests check the Jacobian up to π.
const BRANCH_CUT_MARGIN: f64 = 1e-3;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn chain_jacobians_equal_finite_differences(seed in any::<u64>(), which in 0usize..3) {
        let kind = DbChain::ALL[which];
        let mut chain = kind.chain();
        let q = common::sample_q(&chain, &mut ChaCha8Rng::seed_from_u64(seed), 0.0);
        for site in kind.hand_sites() {
            let err = check_jacobian_fd(&mut chain, &q, site, FD_EPS).expect("fd check");
            prop_assert!(err < FD_TOL, "{kind:?} site {site}: max error {err:e}");
        }
    }

    #[test]
    fn task_jacobians_equal_finite_differences(seed in any::<u64>(), which in 0usize..3) {
        let kind = DbChain::ALL[which];
        let mut chain = kind.chain();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let q = common::sample_q(&chain, &mut rng, 0.0);
        let other = common::sample_q(&chain, &mut rng, 0.0);
        // Targets from another configuration: errors of up to a metre and tens of degrees.
        let target = chain.frame(&other, 0).expect("frame");
        let position = PositionTask { target: target.position, ..PositionTask::new(0) };
        let orientation = OrientationTask::new(0, Rotation3::from_matrix(&target.rotation));
        let err = check_task_jacobian_fd(&mut chain, &position, &q, FD_EPS).expect("fd");
        prop_assert!(err < FD_TOL, "position task: {err:e}");
        // The rotation vector flips at an angle of π: differences across it are meaningless.
        let angle = Rotation3::from_matrix(&(chain.frame(&q, 0).expect("frame").rotation
            * target.rotation.transpose()))
        .angle();
        prop_assume!(std::f64::consts::PI - angle > BRANCH_CUT_MARGIN);
        let err = check_task_jacobian_fd(&mut chain, &orientation, &q, FD_EPS).expect("fd");
        prop_assert!(err < 1e-6, "orientation task at {angle} rad: {err:e}");
    }
}

/// A kinematics whose reported Jacobian has one column sign-flipped: the check must see it.
struct FlippedColumn(imitgym_ik::SerialChain);

impl Kinematics for FlippedColumn {
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn lower_limits(&self) -> &[f64] {
        self.0.lower_limits()
    }
    fn upper_limits(&self) -> &[f64] {
        self.0.upper_limits()
    }
    fn frame(&mut self, q: &[f64], site: usize) -> Result<SiteFrame, IkError> {
        let mut f = self.0.frame(q, site)?;
        let flipped = -f.jac_pos.column(3).into_owned();
        f.jac_pos.set_column(3, &flipped);
        Ok(f)
    }
}

#[test]
fn finite_difference_check_detects_a_wrong_jacobian() {
    let mut kin = FlippedColumn(DbChain::RightArm.chain());
    let q = DbChain::RightArm.rest();
    let err = check_jacobian_fd(&mut kin, &q, 0, FD_EPS).expect("fd check");
    assert!(err > 0.1, "a flipped elbow column must show: {err:e}");
}

#[test]
fn finite_difference_check_rejects_bad_input() {
    let mut chain = DbChain::RightArm.chain();
    let q = DbChain::RightArm.rest();
    assert!(matches!(
        check_jacobian_fd(&mut chain, &q[..6], 0, FD_EPS),
        Err(IkError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        check_jacobian_fd(&mut chain, &q, 0, 0.0),
        Err(IkError::InvalidParameter { .. })
    ));
    assert!(matches!(
        check_jacobian_fd(&mut chain, &q, 5, FD_EPS),
        Err(IkError::UnknownSite { site: 5, .. })
    ));
    let _ = Vector3::<f64>::zeros();
}
