//! The DB humanoid's right arm, trunk and arms as analytic [`SerialChain`]s, for tests and
//! benchmarks that must run without MuJoCo, and their default IK problem.
//!
//! Dimensions and joint ranges are those of `docs/ARCHITECTURE.md` (the SL models of DB's
//! successor CB). Where that is silent this module assumes, and says so: the order and axes of the
//! trunk joints, the shoulder offset (SHOULDERX along a 45° axis, SHOULDERY left out), a
//! pelvis 0.95 m above the floor and a table top at 0.80 m. The MuJoCo model in `mjcf/` is the
//! reference; these chains only have to be equivalent robots of the right size.
//!
//! Frames: world x forward, y left, z up. At `q = 0` the arms hang straight down. Positive
//! SFE and EB swing the (upper/fore) arm forward; negative SAA abducts the right arm to −y.
//! The left arm is the mirror image (x and z axes negated), so it uses the same ranges.

use nalgebra::Vector3;

use crate::chain::{ChainSite, RevoluteJoint, SerialChain};
use crate::limits::{DEFAULT_MAX_JOINT_VELOCITY, JointPositionLimit, SiteHalfSpace, VelocityLimit};
use crate::problem::IkProblem;
use crate::tasks::{DampingTask, PositionTask, PostureTask};

/// Upper arm, shoulder to elbow (m).
pub const UPPER_ARM: f64 = 0.2577;
/// Forearm, elbow to wrist (m).
pub const FOREARM: f64 = 0.2408;
/// Hand plate, wrist to the hand site at the end of the plate (m).
pub const HAND: f64 = 0.136;
/// Pelvis to thorax (m).
pub const PELVIS_TO_THORAX: f64 = 0.1761;
/// SHOULDERX (m), taken along a 45° axis up and out from the thorax: the shoulders end up
/// 2 · 0.2768 · sin 45° ≈ 0.39 m apart, as `docs/ARCHITECTURE.md` says.
pub const SHOULDER_X: f64 = 0.2768;
/// Assumed pelvis height above the floor (m); the robot is mounted there.
pub const PELVIS_HEIGHT: f64 = 0.95;
/// Assumed table-top height (m) for the keep-above-the-table half-space.
pub const TABLE_TOP_HEIGHT: f64 = 0.80;

/// Arm joint names, shoulder to wrist.
pub const ARM_JOINTS: [&str; 7] = ["SFE", "SAA", "HR", "EB", "WR", "WFE", "WAA"];
/// Arm joint ranges (rad), in [`ARM_JOINTS`] order.
pub const ARM_LIMITS: [(f64, f64); 7] = [
    (-0.35, 1.75),
    (-1.75, 0.0),
    (-0.79, 0.79),
    (0.0, 2.09),
    (-0.79, 0.79),
    (-0.39, 0.39),
    (-0.78, 0.78),
];
/// Arm rest posture (rad): upper arm 29° forward and 17° out, elbow bent 80°, wrist neutral;
/// the hand is 0.47 m in front of the shoulder and 0.43 m above the table top.
pub const ARM_REST: [f64; 7] = [0.5, -0.3, 0.0, 1.4, 0.0, 0.0, 0.0];
/// Trunk joint names, pelvis to thorax (the order is an assumption).
pub const TRUNK_JOINTS: [&str; 3] = ["B_TFE", "B_TAA", "B_TR"];
/// Trunk joint ranges (rad), in [`TRUNK_JOINTS`] order.
pub const TRUNK_LIMITS: [(f64, f64); 3] = [(-0.17, 0.61), (-0.48, 0.48), (-0.31, 0.31)];
/// Trunk rest posture (rad): upright.
pub const TRUNK_REST: [f64; 3] = [0.0, 0.0, 0.0];

/// The three benchmark chains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DbChain {
    /// Right arm, 7 DOF, based at the right shoulder.
    RightArm,
    /// Trunk and right arm, 10 DOF, based at the pelvis.
    TrunkRightArm,
    /// Trunk and both arms, 17 DOF, two hand sites (right = 0, left = 1).
    TrunkBothArms,
}

impl DbChain {
    /// All three, smallest first.
    pub const ALL: [DbChain; 3] = [
        DbChain::RightArm,
        DbChain::TrunkRightArm,
        DbChain::TrunkBothArms,
    ];

    /// Number of joints.
    pub fn dof(self) -> usize {
        match self {
            DbChain::RightArm => 7,
            DbChain::TrunkRightArm => 10,
            DbChain::TrunkBothArms => 17,
        }
    }

    /// The hand sites (position-task sites), right first.
    pub fn hand_sites(self) -> Vec<usize> {
        match self {
            DbChain::TrunkBothArms => vec![0, 1],
            _ => vec![0],
        }
    }

    /// The chain.
    pub fn chain(self) -> SerialChain {
        let pelvis = Vector3::new(0.0, 0.0, PELVIS_HEIGHT);
        let shoulder = |side: f64| {
            let s = SHOULDER_X * std::f64::consts::FRAC_1_SQRT_2;
            Vector3::new(0.0, side * s, PELVIS_TO_THORAX + s)
        };
        let (joints, sites, base) = match self {
            DbChain::RightArm => {
                let (joints, site) = arm("R", -1.0, None, Vector3::zeros(), 0);
                (joints, vec![site], pelvis + shoulder(-1.0))
            }
            DbChain::TrunkRightArm => {
                let mut joints = trunk();
                let (arm, site) = arm("R", -1.0, Some(2), shoulder(-1.0), 3);
                joints.extend(arm);
                (joints, vec![site], pelvis)
            }
            DbChain::TrunkBothArms => {
                let mut joints = trunk();
                let (right, r_site) = arm("R", -1.0, Some(2), shoulder(-1.0), 3);
                let (left, l_site) = arm("L", 1.0, Some(2), shoulder(1.0), 10);
                joints.extend(right);
                joints.extend(left);
                (joints, vec![r_site, l_site], pelvis)
            }
        };
        // The presets are constants; their validity is checked by `presets_are_valid` below.
        SerialChain::new(base, joints, sites).expect("DB preset chains are valid")
    }

    /// The rest posture: [`TRUNK_REST`] and [`ARM_REST`] for each arm.
    pub fn rest(self) -> Vec<f64> {
        match self {
            DbChain::RightArm => ARM_REST.to_vec(),
            DbChain::TrunkRightArm => [&TRUNK_REST[..], &ARM_REST[..]].concat(),
            DbChain::TrunkBothArms => [&TRUNK_REST[..], &ARM_REST[..], &ARM_REST[..]].concat(),
        }
    }

    /// The default reaching problem: a position task per hand, posture pull to [`rest`],
    /// damping, joint position limits, [`DEFAULT_MAX_JOINT_VELOCITY`] on every joint, and each
    /// hand kept above the table top ([`TABLE_TOP_HEIGHT`]).
    ///
    /// [`rest`]: DbChain::rest
    pub fn reach_problem(self) -> IkProblem {
        let hands = self.hand_sites();
        IkProblem {
            positions: hands.iter().map(|&s| PositionTask::new(s)).collect(),
            orientations: Vec::new(),
            posture: Some(PostureTask::new(self.rest())),
            damping: Some(DampingTask::default()),
            joint_limits: Some(JointPositionLimit::default()),
            velocity_limits: Some(VelocityLimit::uniform(
                self.dof(),
                DEFAULT_MAX_JOINT_VELOCITY,
            )),
            half_spaces: hands
                .iter()
                .map(|&s| SiteHalfSpace::above(s, TABLE_TOP_HEIGHT))
                .collect(),
        }
    }
}

/// The trunk: pelvis → B_TFE (about y, positive leans forward) → B_TAA (about x) → B_TR
/// (about z), all three axes through the pelvis point.
fn trunk() -> Vec<RevoluteJoint> {
    let axes = [Vector3::y(), Vector3::x(), Vector3::z()];
    (0..3)
        .map(|i| RevoluteJoint {
            name: TRUNK_JOINTS[i].into(),
            parent: i.checked_sub(1),
            offset: Vector3::zeros(),
            axis: axes[i],
            lower: TRUNK_LIMITS[i].0,
            upper: TRUNK_LIMITS[i].1,
        })
        .collect()
}

/// One arm: three shoulder axes at the shoulder, the elbow one upper arm below, three wrist
/// axes one forearm below that, the hand site one plate below the wrist. `side` is −1 for the
/// right arm and +1 for the left (mirror: x and z axes negated). `first` is the index of the
/// arm's first joint in the whole chain.
fn arm(
    prefix: &str,
    side: f64,
    parent: Option<usize>,
    shoulder: Vector3<f64>,
    first: usize,
) -> (Vec<RevoluteJoint>, ChainSite) {
    let m = -side; // 1 for the right arm, −1 for the left.
    let axes = [
        -Vector3::y(),    // SFE: positive swings the arm forward.
        m * Vector3::x(), // SAA: negative abducts (outward).
        m * Vector3::z(), // HR: about the upper arm.
        -Vector3::y(),    // EB: positive flexes the forearm forward.
        m * Vector3::z(), // WR: about the forearm.
        Vector3::y(),     // WFE
        m * Vector3::x(), // WAA
    ];
    let down = |l: f64| Vector3::new(0.0, 0.0, -l);
    let offsets = [
        shoulder,
        Vector3::zeros(),
        Vector3::zeros(),
        down(UPPER_ARM),
        down(FOREARM),
        Vector3::zeros(),
        Vector3::zeros(),
    ];
    let joints = (0..7)
        .map(|i| RevoluteJoint {
            name: format!("{prefix}_{}", ARM_JOINTS[i]),
            parent: if i == 0 { parent } else { Some(first + i - 1) },
            offset: offsets[i],
            axis: axes[i],
            lower: ARM_LIMITS[i].0,
            upper: ARM_LIMITS[i].1,
        })
        .collect();
    let site = ChainSite {
        name: format!("{prefix}_HAND"),
        joint: first + 6,
        offset: down(HAND),
    };
    (joints, site)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Kinematics;
    use approx::assert_relative_eq;

    #[test]
    fn presets_are_valid() {
        for kind in DbChain::ALL {
            let chain = kind.chain();
            assert_eq!(chain.dof(), kind.dof());
            assert_eq!(kind.rest().len(), kind.dof());
            assert_eq!(chain.sites().len(), kind.hand_sites().len());
        }
    }

    #[test]
    fn arm_hangs_down_at_zero_and_rest_is_in_front_above_the_table() {
        let mut chain = DbChain::RightArm.chain();
        let base = chain.base();
        let f = chain.frame(&[0.0; 7], 0).expect("frame");
        assert_relative_eq!(
            f.position,
            base - Vector3::new(0.0, 0.0, UPPER_ARM + FOREARM + HAND),
            epsilon = 1e-12
        );
        let rest = chain.frame(&ARM_REST, 0).expect("frame");
        assert!(rest.position.x > 0.3, "hand in front: {}", rest.position);
        assert!(rest.position.y < base.y, "right hand out to the right");
        assert!(
            rest.position.z > TABLE_TOP_HEIGHT + 0.2,
            "{}",
            rest.position
        );
    }

    #[test]
    fn both_arms_mirror_each_other() {
        let mut chain = DbChain::TrunkBothArms.chain();
        let q = DbChain::TrunkBothArms.rest();
        let r = chain.frame(&q, 0).expect("right");
        let l = chain.frame(&q, 1).expect("left");
        assert_relative_eq!(r.position.x, l.position.x, epsilon = 1e-12);
        assert_relative_eq!(r.position.y, -l.position.y, epsilon = 1e-12);
        assert_relative_eq!(r.position.z, l.position.z, epsilon = 1e-12);
        assert_eq!(chain.site_index("L_HAND"), Some(1));
    }
}
