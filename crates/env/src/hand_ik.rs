//! The `hand_targets` action mode's IK: one QP IK tick per control step moves the hands'
//! chains toward the commanded hand positions. Public so that an agent can plan with the very
//! IK the env will execute its hand targets with (the paper's agent checks that a push is
//! reachable this way with imitators other than the DB humanoid).

use imitgym_ik::{
    DampingTask, IkProblem, IkStep, JointPositionLimit, OrientationTask, PositionTask, PostureTask,
    QpIk, QpIkOptions, SiteHalfSpace, VelocityLimit,
};
use imitgym_sim::{JointValues, MjKinematics, REST_POSTURE, Scene, Simulation};
use nalgebra::Vector3;

use crate::EnvError;
use crate::spaces::HandTargetBox;

/// Joint speed limit (rad/s) of the `hand_targets` mode's IK tick: a brisk human arm, and slow
/// enough for the tracker to follow within a control step.
pub const HAND_TARGET_MAX_JOINT_VELOCITY: f64 = 2.0;

/// The hands' IK of a robot: its kinematics over the hands' chains and the QP of one tick.
pub struct HandTargetIk {
    kin: MjKinematics,
    qp: QpIk,
    hands: usize,
    /// What targets are clipped into.
    hand_box: HandTargetBox,
    /// A tick's chain angles, targets and step, kept so that a tick allocates nothing.
    chain_q: Vec<f64>,
    targets: Vec<Vector3<f64>>,
    dq: Vec<f64>,
    /// What the last tick's QP did (its `dq` empty: the step is in `dq`).
    last: Option<IkStep>,
    /// Each hand's tool axis in its site's frame (another imitator's; none for the DB
    /// humanoid), the sites' indices and their frames, kept for the tick.
    tool_axes: Vec<Vector3<f64>>,
    tool_sites: Vec<usize>,
    tool_frames: Vec<imitgym_ik::SiteFrame>,
}

impl std::fmt::Debug for HandTargetIk {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HandTargetIk")
            .field("joints", &self.kin.joint_names())
            .finish()
    }
}

impl HandTargetIk {
    /// The IK of `scene`'s robot. `chains`: the joints each hand's IK moves (robot joint
    /// names), for an imitator other than the DB humanoid; `None` for the DB humanoid, whose
    /// chains are its trunk and both arms (17 DOF). The hands' sites are position tasks, the
    /// posture task pulls toward the robot's rest ([`imitgym_sim::Layout::rest`]), and each
    /// hand is kept above the table top's plane if it rests above it (the DB humanoid's
    /// hands wait above it; an arm hanging beside the table could not jump above the plane in
    /// one tick, so it gets no such limit, and the table's contact still stops it).
    pub fn new(scene: &Scene, chains: Option<&[Vec<String>]>) -> Result<Self, EnvError> {
        let hands = scene.layout().hands();
        let (mut kin, rest) = match chains {
            None => {
                let kin = MjKinematics::both_arms_and_trunk(scene)?;
                let rest = kin.chain_q(&REST_POSTURE);
                (kin, rest)
            }
            Some(chains) => {
                let mut joints: Vec<&str> = Vec::new();
                for j in chains.iter().flatten() {
                    if !joints.contains(&j.as_str()) {
                        joints.push(j);
                    }
                }
                let sites = &["r_hand", "l_hand"][..hands.len()];
                let kin = MjKinematics::new(scene, &joints, sites)?;
                let rest = kin.chain_q(&scene.layout().rest);
                (kin, rest)
            }
        };
        let dof = rest.len();
        let table = scene.layout().table_height;
        let at_rest = Simulation::new(scene);
        let hand_box = HandTargetBox::at_rest(&at_rest)?;
        let mut half_spaces = Vec::with_capacity(hands.len());
        for (h, &hand) in hands.iter().enumerate() {
            let limit = SiteHalfSpace::above(h, table);
            let p = at_rest.hand_position(hand)?;
            if chains.is_none() || limit.clearance(&Vector3::from(p)) >= 0.0 {
                half_spaces.push(limit);
            }
        }
        let (orientations, tool_axes) = match chains {
            None => (Vec::new(), Vec::new()),
            Some(_) => tool_down(&at_rest, &mut kin, &rest)?,
        };
        let problem = IkProblem {
            positions: (0..hands.len()).map(PositionTask::new).collect(),
            orientations,
            posture: Some(PostureTask::new(rest)),
            damping: Some(DampingTask::default()),
            joint_limits: Some(JointPositionLimit::default()),
            velocity_limits: Some(VelocityLimit::uniform(dof, HAND_TARGET_MAX_JOINT_VELOCITY)),
            half_spaces,
        };
        let qp = QpIk::new(&mut kin, problem, QpIkOptions::default())?;
        Ok(HandTargetIk {
            kin,
            qp,
            hands: hands.len(),
            hand_box,
            chain_q: vec![0.0; dof],
            targets: Vec::with_capacity(hands.len()),
            dq: vec![0.0; dof],
            last: None,
            tool_sites: (0..tool_axes.len()).collect(),
            tool_frames: vec![imitgym_ik::SiteFrame::zeros(dof); tool_axes.len()],
            tool_axes,
        })
    }

    /// The hands' positions (m) at the robot's joint targets `q` (one per joint), by the
    /// IK's own forward kinematics.
    pub fn hand_positions(&mut self, q: &[f64]) -> Result<Vec<[f64; 3]>, EnvError> {
        use imitgym_ik::Kinematics;
        // The length checked before the chain's angles are read from it.
        self.kin.set_base_configuration(q)?;
        let chain_q = self.kin.chain_q(q);
        (0..self.hands)
            .map(|h| {
                let p = self.kin.frame(&chain_q, h)?.position;
                Ok([p[0], p[1], p[2]])
            })
            .collect()
    }

    /// Forgets what earlier ticks left behind (the QP's Clarabel solver, whose in-place
    /// updates keep its first problem's scaling; the last step), so that the ticks after give
    /// the bits a new `HandTargetIk`'s would: called at every env reset.
    pub fn reset(&mut self) {
        self.qp.reset_solver();
        self.last = None;
    }

    /// What the QP of the last [`HandTargetIk::tick`] did: its status, whether Clarabel
    /// solved it ([`IkStep::interior_point`]) or the active-set fast path did; its `dq` is
    /// empty. `None` before the first tick and after a tick that failed.
    pub fn last_step(&self) -> Option<&IkStep> {
        self.last.as_ref()
    }

    /// One tick of `dt` from the robot's joint targets `q` (one per joint) toward `targets`
    /// (one per hand, each clipped into the robot's [`HandTargetBox`], the env's action
    /// space's): the next joint targets, the joints outside the chains unchanged.
    pub fn tick(
        &mut self,
        q: &[f64],
        targets: &[[f64; 3]],
        dt: f64,
    ) -> Result<JointValues, EnvError> {
        self.kin.set_base_configuration(q)?;
        for (c, &i) in self.chain_q.iter_mut().zip(self.kin.joint_indices()) {
            *c = q[i];
        }
        self.targets.clear();
        let hand_box = self.hand_box;
        self.targets
            .extend(targets.iter().map(|&p| Vector3::from(hand_box.clip(p))));
        self.last = None;
        if !self.tool_axes.is_empty() {
            // The tool's tilt off the vertical, from where it is now: the target is the
            // frame turned by the shortest turn that points the axis down, so that only the
            // tilt is an error and the tool keeps the heading it has.
            use imitgym_ik::Kinematics;
            self.kin
                .frames_into(&self.chain_q, &self.tool_sites, &mut self.tool_frames)?;
            for (h, (frame, axis)) in self.tool_frames.iter().zip(&self.tool_axes).enumerate() {
                self.qp
                    .set_orientation_target(h, tool_down_target(&frame.rotation, axis))?;
            }
        }
        let step = self.qp.step_into(
            &mut self.kin,
            &self.chain_q,
            &self.targets,
            dt,
            &mut self.dq,
        )?;
        self.last = Some(step);
        for (c, d) in self.chain_q.iter_mut().zip(&self.dq) {
            *c += d;
        }
        let mut out = JointValues::from_slice(q);
        self.kin.write_chain_q(&self.chain_q, &mut out);
        Ok(out)
    }
}

/// Weight of 1 rad of a URDF robot's tool axis off the vertical (its orientation task; the
/// position task's is 1 a metre): 0.03, so that the tool turns down where it can and yields
/// to reaching where it cannot. Measured on a published 7-DOF arm (the Panda of
/// `tests/robot_corpus`, `imitgym table1 --imitator … --trials 5`, levels 1 / 2 / 4 reproduction
/// error; the base found by `--base auto` with each weight, the rest at 0 clamped into range): 0.3 → 60 / 80 / 4.0 %,
/// 0.1 → 100 / 100 / 6.2 %, 0.03 → 0 / 0 / 3.9 %, 0.01 → 0 / 23 / 5.9 %; without the task
/// (0) the gripper reached the boxes sideways, its body on the table, and no base let it
/// reach more than 5 of the 13 places. The response is not monotonic: a weight is only
/// trusted where it was measured.
pub const TOOL_DOWN_WEIGHT: f64 = 0.03;

/// The orientation tasks of another imitator's hands, and their tool axes: each tool axis is
/// turned to point down, by the shortest turn from where it is (updated every tick, so that
/// only its tilt counts), with [`TOOL_DOWN_WEIGHT`]. The tool axis is the
/// direction from the hand link's body to the hand point (`--hands LINK@x,y,z`, or a tool
/// frame merged into it, as `panda_hand_tcp`), else toward the hand's bulk, else the link's
/// z axis ([`tool_axis`]).
fn tool_down(
    at_rest: &Simulation,
    kin: &mut MjKinematics,
    rest: &[f64],
) -> Result<(Vec<OrientationTask>, Vec<Vector3<f64>>), EnvError> {
    use imitgym_ik::Kinematics;
    let mut tasks = Vec::new();
    let mut axes = Vec::new();
    let layout = at_rest.scene().layout();
    for (h, (&hand, &site)) in layout.hands().iter().zip(&layout.hand_sites).enumerate() {
        let axis = tool_axis(at_rest, hand, site)?;
        let frame = kin.frame(rest, h)?;
        let mut task = OrientationTask::new(h, tool_down_target(&frame.rotation, &axis));
        task.weight = TOOL_DOWN_WEIGHT;
        tasks.push(task);
        axes.push(axis);
    }
    Ok((tasks, axes))
}

/// How far (m) from a hand point the hand's mass centre (its link's and the links' below it,
/// [`Simulation::hand_mass_centre`]) must lie for the tool axis to point at it rather than
/// along the link's z axis, for a hand point on its link's origin: 2 cm, past the centre of a
/// flange (xArm7's `link7`: 1.3 cm, whose z is the tool's) and short of a hand's bulk, which
/// points where the fingers are (a wrist link whose z runs back up the forearm, JVRC-1's; a
/// palm along x, the PR2's, iCub's, G1's). `imitgym robot check` reports the overhang along
/// the axis so found (`tests/tests/env_imitators.rs`,
/// `a_wrist_hand_point_turns_its_fingers_down`).
pub const TOOL_AXIS_MASS_OFFSET: f64 = 0.02;

/// The tool axis of hand `hand` (site `site` of `sim`'s scene), in the site's frame: the
/// direction from the hand link's body to the hand point if it is over a centimetre off the
/// body's origin; else toward the hand's mass centre if it is over
/// [`TOOL_AXIS_MASS_OFFSET`] from the point; else z (ROS's tool frames point z out of the
/// tool; see [`TOOL_DOWN_WEIGHT`]'s task).
fn tool_axis(
    sim: &Simulation,
    hand: imitgym_sim::Hand,
    site: usize,
) -> Result<Vector3<f64>, EnvError> {
    use nalgebra::{Quaternion, UnitQuaternion};
    let model = sim.scene().model();
    let local = Vector3::from(model.site_pos()[site]);
    let q = model.site_quat()[site];
    let in_body = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
    // The axis in the site's own frame: the body-frame offset turned into it.
    if local.norm() > 0.01 {
        return Ok(in_body.inverse() * local.normalize());
    }
    let bulk = Vector3::from(sim.hand_mass_centre(hand)?);
    Ok(if bulk.norm() > TOOL_AXIS_MASS_OFFSET {
        bulk.normalize()
    } else {
        Vector3::z()
    })
}

/// A hand's tool axis and how far its geometry reaches beyond the hand point along it
/// ([`tool_overhangs`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolOverhang {
    /// The tool axis (unit), in the hand link's frame: see [`TOOL_AXIS_MASS_OFFSET`].
    pub axis: [f64; 3],
    /// How far (m) the hand's geometry reaches beyond the hand point along `axis` (0 if
    /// nothing does).
    pub overhang: f64,
}

/// How far (m) each hand's geometry (its link's and the links below it: fingers, a gripper)
/// reaches beyond the hand point along its tool axis, at rest
/// ([`imitgym_sim::Simulation::hand_overhang`]), for another imitator than the DB humanoid:
/// the tool turns down to push, and what reaches further than half a box's height below the
/// hand point is in the table when it pushes a box at mid-height (`imitgym robot check`
/// warns, with the hand point that would not be).
pub fn tool_overhangs(scene: &Scene) -> Result<Vec<ToolOverhang>, EnvError> {
    let sim = Simulation::new(scene);
    let layout = scene.layout();
    layout
        .hands()
        .iter()
        .zip(&layout.hand_sites)
        .map(|(&hand, &site)| {
            let a = tool_axis(&sim, hand, site)?;
            let axis = [a[0], a[1], a[2]];
            Ok(ToolOverhang {
                axis,
                overhang: sim.hand_overhang(hand, axis)?,
            })
        })
        .collect()
}

/// The orientation `rotation` (a site's) takes when turned the shortest way that points its
/// `axis` (in the site's frame) straight down.
fn tool_down_target(
    rotation: &nalgebra::Matrix3<f64>,
    axis: &Vector3<f64>,
) -> nalgebra::Rotation3<f64> {
    use nalgebra::{Rotation3, UnitQuaternion};
    let world_axis = rotation * axis;
    let turn = UnitQuaternion::rotation_between(&world_axis, &-Vector3::z()).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    turn.to_rotation_matrix() * Rotation3::from_matrix_unchecked(*rotation)
}
