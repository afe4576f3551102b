//! Observation and action spaces, described so that the Python layer builds gymnasium spaces.

use imitgym_sim::{Hand, N_BOXES, N_JOINTS};

use crate::EnvError;

/// A box-shaped space: shape, element-wise bounds and dtype (`float64`).
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    /// Shape (one dimension here).
    pub shape: Vec<usize>,
    /// Lower bounds (−inf where unbounded).
    pub low: Vec<f64>,
    /// Upper bounds (+inf where unbounded).
    pub high: Vec<f64>,
    /// Element type, as numpy names it.
    pub dtype: &'static str,
}

impl Space {
    fn bounded(low: Vec<f64>, high: Vec<f64>) -> Self {
        Space {
            shape: vec![low.len()],
            low,
            high,
            dtype: "float64",
        }
    }
}

/// How the imitator acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ActionMode {
    /// 30 joint targets in [−1, 1], mapped linearly onto each joint's range and tracked by the
    /// computed-torque controller; over the 10 ms step the reference moves at constant speed
    /// from the previous target to this one (a stream of targets is followed without lag, a
    /// constant target is held).
    #[default]
    JointPosition,
    /// 30 joint torques in [−1, 1], as fractions of each joint's torque limit.
    JointTorque,
    /// Desired positions of the right and left hand (m, world frame, 6 numbers); the env moves
    /// trunk and arms toward them with one QP IK tick per control step.
    HandTargets,
}

impl ActionMode {
    /// Parses `joint_position`, `joint_torque` or `hand_targets`.
    pub fn parse(s: &str) -> Result<Self, EnvError> {
        match s {
            "joint_position" => Ok(Self::JointPosition),
            "joint_torque" => Ok(Self::JointTorque),
            "hand_targets" => Ok(Self::HandTargets),
            other => Err(EnvError::Option {
                name: "action_mode".into(),
                reason: format!(
                    "`{other}` is not one of joint_position, joint_torque, hand_targets"
                ),
            }),
        }
    }

    /// The mode's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::JointPosition => "joint_position",
            Self::JointTorque => "joint_torque",
            Self::HandTargets => "hand_targets",
        }
    }

    /// The action space.
    pub fn space(self) -> Space {
        match self {
            Self::JointPosition | Self::JointTorque => {
                Space::bounded(vec![-1.0; N_JOINTS], vec![1.0; N_JOINTS])
            }
            Self::HandTargets => {
                let lo = HAND_TARGET_LOW.repeat(2);
                let hi = HAND_TARGET_HIGH.repeat(2);
                Space::bounded(lo, hi)
            }
        }
    }
}

/// Lower corner of the hand-target box (m): behind the shoulders to the table's far half, both
/// sides of the table, from the table top up.
pub const HAND_TARGET_LOW: [f64; 3] = [-0.1, -0.5, 0.95];
/// Upper corner of the hand-target box (m).
pub const HAND_TARGET_HIGH: [f64; 3] = [0.8, 0.5, 1.6];

/// One action, in the env's mode.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// See [`ActionMode::JointPosition`].
    JointPosition(Vec<f64>),
    /// See [`ActionMode::JointTorque`].
    JointTorque(Vec<f64>),
    /// See [`ActionMode::HandTargets`]: `[right, left]`.
    HandTargets([[f64; 3]; 2]),
}

impl Action {
    /// The mode of this action.
    pub fn mode(&self) -> ActionMode {
        match self {
            Action::JointPosition(_) => ActionMode::JointPosition,
            Action::JointTorque(_) => ActionMode::JointTorque,
            Action::HandTargets(_) => ActionMode::HandTargets,
        }
    }

    /// An action of `mode` from a flat vector (as the Python layer sends).
    pub fn from_flat(mode: ActionMode, values: &[f64]) -> Result<Self, EnvError> {
        let want = mode.space().shape[0];
        if values.len() != want {
            return Err(EnvError::Action {
                reason: format!(
                    "{} action has length {}, expected {want}",
                    mode.name(),
                    values.len()
                ),
            });
        }
        Ok(match mode {
            ActionMode::JointPosition => Action::JointPosition(values.to_vec()),
            ActionMode::JointTorque => Action::JointTorque(values.to_vec()),
            ActionMode::HandTargets => Action::HandTargets([
                [values[0], values[1], values[2]],
                [values[3], values[4], values[5]],
            ]),
        })
    }
}

/// What the imitator observes at each step.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    /// Time in the episode (s).
    pub time: f64,
    /// Joint angles (rad), SL joint order.
    pub joint_pos: [f64; N_JOINTS],
    /// Joint velocities (rad/s).
    pub joint_vel: [f64; N_JOINTS],
    /// Hand positions (m): right, left.
    pub hand_pos: [[f64; 3]; 2],
    /// Box poses: position (m) and quaternion (w, x, y, z), box order.
    pub box_pose: [[f64; 7]; N_BOXES],
    /// Box velocities: linear (m/s) and angular (rad/s).
    pub box_vel: [[f64; 6]; N_BOXES],
}

/// Length of [`Observation::to_vec`]: 30 + 30 + 6 + 21 + 18 + 1.
pub const OBSERVATION_LEN: usize = 2 * N_JOINTS + 6 + 7 * N_BOXES + 6 * N_BOXES + 1;

impl Observation {
    /// Flattened, in field order: joint_pos, joint_vel, hand_pos, box_pose, box_vel, time.
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(OBSERVATION_LEN);
        v.extend_from_slice(&self.joint_pos);
        v.extend_from_slice(&self.joint_vel);
        v.extend(self.hand_pos.iter().flatten());
        v.extend(self.box_pose.iter().flatten());
        v.extend(self.box_vel.iter().flatten());
        v.push(self.time);
        v
    }

    /// The observation space (unbounded, float64).
    pub fn space() -> Space {
        Space::bounded(
            vec![f64::NEG_INFINITY; OBSERVATION_LEN],
            vec![f64::INFINITY; OBSERVATION_LEN],
        )
    }

    /// Hand position of `hand`.
    pub fn hand(&self, hand: Hand) -> [f64; 3] {
        self.hand_pos[hand.index()]
    }
}
