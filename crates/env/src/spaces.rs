//! Observation and action spaces, described so that the Python layer builds gymnasium spaces.

use imitgym_sim::{Hand, HandValues, JointValues, N_BOXES, Simulation};

use serde::Serialize;

use crate::EnvError;

/// A named box-shaped space: shape, element-wise bounds (row-major) and dtype (`float64`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoxSpace {
    /// The entry's name (`joint_pos`, ...).
    pub name: &'static str,
    /// Shape.
    pub shape: Vec<usize>,
    /// Lower bounds, one per element (−inf where physics gives no bound).
    pub low: Vec<f64>,
    /// Upper bounds.
    pub high: Vec<f64>,
    /// Element type, as numpy names it.
    pub dtype: &'static str,
}

impl BoxSpace {
    fn new(name: &'static str, shape: Vec<usize>, low: Vec<f64>, high: Vec<f64>) -> Self {
        debug_assert_eq!(shape.iter().product::<usize>(), low.len());
        debug_assert_eq!(low.len(), high.len());
        BoxSpace {
            name,
            shape,
            low,
            high,
            dtype: "float64",
        }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.low.len()
    }

    /// Whether the space has no elements.
    pub fn is_empty(&self) -> bool {
        self.low.is_empty()
    }

    /// Whether `values` (flat, row-major) lie within the bounds.
    pub fn contains(&self, values: &[f64]) -> bool {
        values.len() == self.len()
            && values
                .iter()
                .zip(self.low.iter().zip(&self.high))
                .all(|(v, (lo, hi))| *v >= *lo && *v <= *hi)
    }
}

/// A dict of named boxes, in a fixed order (gymnasium's `Dict` of `Box`es), and its flat
/// variant (the boxes concatenated in that order, as [`Observation::to_vec`] lays them out).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DictSpace {
    /// The entries, in order.
    pub entries: Vec<BoxSpace>,
}

impl DictSpace {
    /// The entry called `name`.
    pub fn get(&self, name: &str) -> Option<&BoxSpace> {
        self.entries.iter().find(|e| e.name == name)
    }

    /// The flat variant: one box of all the entries' elements, in entry order.
    pub fn flat(&self) -> BoxSpace {
        let low: Vec<f64> = self.entries.iter().flat_map(|e| e.low.clone()).collect();
        let high: Vec<f64> = self.entries.iter().flat_map(|e| e.high.clone()).collect();
        BoxSpace::new("flat", vec![low.len()], low, high)
    }
}

/// How the imitator acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ActionMode {
    /// One target per joint (30 on the DB humanoid) in [−1, 1], mapped linearly onto each
    /// joint's range and tracked by the
    /// computed-torque controller; over the 10 ms step the reference moves at constant speed
    /// from the previous target to this one (a stream of targets is followed without lag, a
    /// constant target is held).
    #[default]
    JointPosition,
    /// One torque per joint in [−1, 1], as fractions of each joint's torque limit.
    JointTorque,
    /// Desired positions of the right and left hand (m, world frame, 6 numbers; 3 for a
    /// one-armed imitator); the env moves the hands' chains (the DB humanoid's trunk and arms)
    /// toward them with one QP IK tick per control step.
    HandTargets,
}

/// Serialised as its name (`joint_position`, ...).
impl Serialize for ActionMode {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl ActionMode {
    /// Parses `joint_position`, `joint_torque` or `hand_targets`.
    pub fn parse(s: &str) -> Result<Self, EnvError> {
        match s {
            "joint_position" => Ok(Self::JointPosition),
            "joint_torque" => Ok(Self::JointTorque),
            "hand_targets" => Ok(Self::HandTargets),
            other => Err(EnvError::Option {
                name: "action_mode",
                value: other.to_string(),
                allowed: "one of joint_position, joint_torque, hand_targets".into(),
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

    /// Number of values an action of this mode has for a robot with `joints` actuated joints
    /// and `hands` hands (30 and 2 on the DB humanoid).
    pub fn len(self, joints: usize, hands: usize) -> usize {
        match self {
            Self::JointPosition | Self::JointTorque => joints,
            Self::HandTargets => 3 * hands,
        }
    }

    /// The action space for a robot with `joints` joints and `hands` hands whose hand targets
    /// are clipped into `hand_box`: one box named after the mode.
    pub fn space(self, joints: usize, hands: usize, hand_box: &HandTargetBox) -> BoxSpace {
        match self {
            Self::JointPosition | Self::JointTorque => BoxSpace::new(
                self.name(),
                vec![joints],
                vec![-1.0; joints],
                vec![1.0; joints],
            ),
            Self::HandTargets => BoxSpace::new(
                self.name(),
                vec![hands, 3],
                hand_box.low.repeat(hands),
                hand_box.high.repeat(hands),
            ),
        }
    }
}

/// The box (m) a robot's hand targets are clipped into: from [`HAND_TARGET_LOW`] to
/// [`HAND_TARGET_HIGH`], grown to hold where its hands rest, so that holding the rest is an
/// action. The DB humanoid's hands rest inside the box; a humanoid's that hang beside the
/// table, below its top, would otherwise be lifted to the top's height at the table's side, the
/// forearm into its edge (Talos of `tests/robot_corpus`: every push was refused for that).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandTargetBox {
    /// Lower corner.
    pub low: [f64; 3],
    /// Upper corner.
    pub high: [f64; 3],
}

impl Default for HandTargetBox {
    /// [`HAND_TARGET_LOW`] to [`HAND_TARGET_HIGH`] (the DB humanoid's).
    fn default() -> Self {
        HandTargetBox {
            low: HAND_TARGET_LOW,
            high: HAND_TARGET_HIGH,
        }
    }
}

impl HandTargetBox {
    /// The box of the robot of `sim`, which is at its rest posture.
    pub fn at_rest(sim: &Simulation) -> Result<Self, EnvError> {
        let mut b = HandTargetBox::default();
        for &hand in sim.layout().hands() {
            let p = sim.hand_position(hand)?;
            b.low = std::array::from_fn(|k| b.low[k].min(p[k]));
            b.high = std::array::from_fn(|k| b.high[k].max(p[k]));
        }
        Ok(b)
    }

    /// `p` clipped into the box.
    pub fn clip(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|k| p[k].clamp(self.low[k], self.high[k]))
    }

    /// Where a hand resting at `rest` waits while another works (its target), the table top
    /// being `table` (its box, [`Simulation::table_top_box`]): its rest, unless that is below
    /// the top and within the table's width, in front of or under its edge: then its rest
    /// clipped into the DB humanoid's box ([`HandTargetBox::default`]), above the top. A hand
    /// hanging in front of the table's edge is in the way when the trunk leans to reach (the
    /// two-armed test torso's, held at its rest: its other hand reached 2 of the 13 places a
    /// box can be put at and its level 2 was 9.5 %; lifted, 13 and 0.1 %, `imitgym table1
    /// --trials 20`); one hanging beside the table is not, and lifted there puts its forearm
    /// into the table's side (Talos' letters: 32 % lifted, 5.2 % at rest).
    pub fn waiting(rest: [f64; 3], table: &[[f64; 3]; 2]) -> [f64; 3] {
        let [lo, hi] = table;
        if rest[2] < hi[2] && lo[1] <= rest[1] && rest[1] <= hi[1] && rest[0] <= hi[0] {
            HandTargetBox::default().clip(rest)
        } else {
            rest
        }
    }
}

/// Lower corner of the DB humanoid's hand-target box (m): behind the shoulders to the table's
/// far half, both sides of the table, from the table top up ([`HandTargetBox`]).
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
    /// See [`ActionMode::HandTargets`]: `[right, left]` (`[right]` for a one-armed imitator).
    HandTargets(HandValues),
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

    /// The action's values, flat (hand targets: right x, y, z, then left).
    pub fn values(&self) -> &[f64] {
        match self {
            Action::JointPosition(v) | Action::JointTorque(v) => v,
            Action::HandTargets(h) => h.as_flattened(),
        }
    }

    /// An action of `mode` from a flat vector (as the Python layer sends) for a robot with
    /// `joints` joints and `hands` hands, of the right length. Its values are checked once,
    /// by [`Env::step`](crate::Env::step) (every value finite), not here as well.
    pub fn from_flat(
        mode: ActionMode,
        values: &[f64],
        joints: usize,
        hands: usize,
    ) -> Result<Self, EnvError> {
        check_length(mode, values.len(), mode.len(joints, hands))?;
        let action = match mode {
            ActionMode::JointPosition => Action::JointPosition(values.to_vec()),
            ActionMode::JointTorque => Action::JointTorque(values.to_vec()),
            ActionMode::HandTargets => {
                if hands > 2 {
                    return Err(EnvError::Option {
                        name: "hands",
                        value: hands.to_string(),
                        allowed: "1 or 2 (a robot's hands)".into(),
                    });
                }
                let mut h = HandValues::with_len(hands);
                h.as_flattened_mut().copy_from_slice(values);
                Action::HandTargets(h)
            }
        };
        Ok(action)
    }

    /// Checks the length (for a robot with `joints` joints and `hands` hands) and that every
    /// value is finite.
    pub fn check(&self, joints: usize, hands: usize) -> Result<(), EnvError> {
        let v = self.values();
        check_length(self.mode(), v.len(), self.mode().len(joints, hands))?;
        match v.iter().position(|x| !x.is_finite()) {
            Some(index) => Err(EnvError::ActionNotFinite {
                index,
                value: v[index],
            }),
            None => Ok(()),
        }
    }
}

fn check_length(mode: ActionMode, got: usize, expected: usize) -> Result<(), EnvError> {
    if got == expected {
        Ok(())
    } else {
        Err(EnvError::ActionLength {
            mode: mode.name(),
            expected,
            got,
        })
    }
}

/// How far (rad) an observed joint angle may lie outside the joint's range: MuJoCo's joint
/// limits are soft constraints, which a joint pushed toward a limit penetrates a little. Angles
/// beyond are clipped. Slamming every joint at full torque goes further on the light joints
/// (`tests/env_api.rs::observations_stay_in_the_space` prints how far; the observation stays
/// in the space through the clipping).
pub const JOINT_RANGE_MARGIN: f64 = 0.05;
/// Bound of the observed joint speeds (rad/s): far above anything the tracking controller
/// commands (the IK's 2 rad/s, a fast letter's 1.1 rad/s); faster values (full-torque actions
/// on the light joints reach them, the same test prints how fast) are clipped.
pub const MAX_OBSERVED_JOINT_SPEED: f64 = 50.0;
/// Half-width of the box around the midpoint of the shoulders in which the hands are observed
/// (m): the arm (0.2577 + 0.2408 + 0.136 m) plus what the trunk's three joints move the
/// shoulders by, with margin.
pub const HAND_REACH: f64 = 1.2;
/// Bound of the observed box positions (m, |x|, |y| and z): the floor plane of the scene is
/// 3 m in half-extent; a box further away has been thrown, and is clipped there.
pub const ROOM_HALF_EXTENT: f64 = 3.0;
/// Bound of the observed box speeds: 10 m/s linear, 100 rad/s angular; pushes move boxes at
/// up to 0.4 m/s.
pub const MAX_OBSERVED_BOX_SPEED: [f64; 2] = [10.0, 100.0];

/// What the imitator observes at each step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observation {
    /// Time in the episode (s).
    pub time: f64,
    /// Joint angles (rad, m for a slide), in the imitator's joint order (SL order on the DB
    /// humanoid).
    pub joint_pos: JointValues,
    /// Joint velocities (rad/s).
    pub joint_vel: JointValues,
    /// Hand positions (m): right, left (the hands the imitator has).
    pub hand_pos: HandValues,
    /// Box poses: position (m) and quaternion (w, x, y, z), box order.
    pub box_pose: [[f64; 7]; N_BOXES],
    /// Box velocities: linear (m/s) and angular (rad/s).
    pub box_vel: [[f64; 6]; N_BOXES],
}

impl Observation {
    /// Length of [`Observation::to_vec`]: 30 + 30 + 6 + 21 + 18 + 1 on the DB humanoid.
    pub fn len(&self) -> usize {
        2 * self.joint_pos.len() + 3 * self.hand_pos.len() + 7 * N_BOXES + 6 * N_BOXES + 1
    }

    /// Whether the observation has no value (never: the time is always there).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Flattened, in the order of [`Observation::space`]'s entries: joint_pos, joint_vel,
    /// hand_pos, box_pose, box_vel, time.
    pub fn to_vec(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.len());
        v.extend_from_slice(&self.joint_pos);
        v.extend_from_slice(&self.joint_vel);
        v.extend(self.hand_pos.iter().flatten());
        v.extend(self.box_pose.iter().flatten());
        v.extend(self.box_vel.iter().flatten());
        v.push(self.time);
        v
    }

    /// The DB humanoid's hand box, one `(low, high)` per hand: [`HAND_REACH`] around the
    /// midpoint of its shoulders at rest (right, left).
    pub fn db_hand_bounds(shoulders: &[[f64; 3]; 2]) -> Vec<([f64; 3], [f64; 3])> {
        let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (shoulders[0][k] + shoulders[1][k]));
        let b = (
            centre.map(|c| c - HAND_REACH),
            centre.map(|c| c + HAND_REACH),
        );
        vec![b, b]
    }

    /// The observation space of a robot with these joint ranges, hand boxes (one `(low,
    /// high)` per hand: [`Observation::db_hand_bounds`] on the DB humanoid) and episode
    /// length: a dict of named boxes with the bounds physics gives (joint ranges with
    /// [`JOINT_RANGE_MARGIN`], [`MAX_OBSERVED_JOINT_SPEED`], the hands' reach, the room,
    /// [`MAX_OBSERVED_BOX_SPEED`], the horizon). Observations are clipped into it.
    pub fn space(
        joint_ranges: &[[f64; 2]],
        hand_bounds: &[([f64; 3], [f64; 3])],
        horizon_s: f64,
    ) -> DictSpace {
        let n_joints = joint_ranges.len();
        let hand_lo: Vec<f64> = hand_bounds.iter().flat_map(|b| b.0).collect();
        let hand_hi: Vec<f64> = hand_bounds.iter().flat_map(|b| b.1).collect();
        let pose_bound = |hi: bool| -> Vec<f64> {
            let s = if hi { 1.0 } else { -1.0 };
            let one = [
                s * ROOM_HALF_EXTENT,
                s * ROOM_HALF_EXTENT,
                if hi { ROOM_HALF_EXTENT } else { -0.1 },
                s,
                s,
                s,
                s,
            ];
            one.repeat(N_BOXES)
        };
        let [v, w] = MAX_OBSERVED_BOX_SPEED;
        let vel_hi = [v, v, v, w, w, w].repeat(N_BOXES);
        DictSpace {
            entries: vec![
                BoxSpace::new(
                    "joint_pos",
                    vec![n_joints],
                    joint_ranges
                        .iter()
                        .map(|r| r[0] - JOINT_RANGE_MARGIN)
                        .collect(),
                    joint_ranges
                        .iter()
                        .map(|r| r[1] + JOINT_RANGE_MARGIN)
                        .collect(),
                ),
                BoxSpace::new(
                    "joint_vel",
                    vec![n_joints],
                    vec![-MAX_OBSERVED_JOINT_SPEED; n_joints],
                    vec![MAX_OBSERVED_JOINT_SPEED; n_joints],
                ),
                BoxSpace::new("hand_pos", vec![hand_bounds.len(), 3], hand_lo, hand_hi),
                BoxSpace::new(
                    "box_pose",
                    vec![N_BOXES, 7],
                    pose_bound(false),
                    pose_bound(true),
                ),
                BoxSpace::new(
                    "box_vel",
                    vec![N_BOXES, 6],
                    vel_hi.iter().map(|x| -x).collect(),
                    vel_hi,
                ),
                BoxSpace::new("time", vec![1], vec![0.0], vec![horizon_s]),
            ],
        }
    }

    /// This observation with every value clipped into `space` (as [`Observation::space`]
    /// made it). Values beyond the space's length, and bounds that are not an interval (NaN,
    /// low above high: a space built by hand), are left as they are.
    pub fn clipped(mut self, space: &DictSpace) -> Self {
        let clip = |x: &mut f64, lo: f64, hi: f64| {
            if lo <= hi {
                *x = x.clamp(lo, hi);
            }
        };
        let at = |name: &str, values: &mut [f64]| {
            if let Some(e) = space.get(name) {
                for ((x, &lo), &hi) in values.iter_mut().zip(&e.low).zip(&e.high) {
                    clip(x, lo, hi);
                }
            }
        };
        at("joint_pos", &mut self.joint_pos);
        at("joint_vel", &mut self.joint_vel);
        at("hand_pos", self.hand_pos.as_flattened_mut());
        at("box_pose", self.box_pose.as_flattened_mut());
        at("box_vel", self.box_vel.as_flattened_mut());
        at("time", std::slice::from_mut(&mut self.time));
        self
    }

    /// Hand position of `hand`; `None` for a hand the imitator does not have.
    pub fn hand(&self, hand: Hand) -> Option<[f64; 3]> {
        self.hand_pos.get(hand.index()).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_db_humanoids_hand_target_box_is_the_constants_and_a_box_clips() {
        let scene = imitgym_sim::Scene::builtin().unwrap();
        let b = HandTargetBox::at_rest(&Simulation::new(&scene)).unwrap();
        assert_eq!(b, HandTargetBox::default());
        assert_eq!((b.low, b.high), (HAND_TARGET_LOW, HAND_TARGET_HIGH));
        assert_eq!(b.clip([-1.0, 0.2, 2.0]), [-0.1, 0.2, 1.6]);
    }
}
