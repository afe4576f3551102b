//! The running simulation: MuJoCo data, the tracking controller, read-outs and recording.

use std::sync::Arc;
use std::time::{Duration, Instant};

use mujoco_rs::prelude::*;

use crate::SimError;
use crate::error::{check_finite, check_vector};
use crate::inline_vec::{HandContacts, HandValues, JointValues};
use crate::layout::{Hand, Layout, N_BOXES};
use crate::recorder::{Frame, Recorder, Recording};
use crate::scene::Scene;
use crate::state::SimState;
use crate::tracker::{JointReference, TrajectoryTracker};

/// Physics steps per control step: the agent commands at 100 Hz over DB's 2 ms (500 Hz) servo
/// step.
pub const FRAME_SKIP: usize = 5;

/// What the robot is told to do for one control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command<'a> {
    /// Track a joint reference with the computed-torque controller. Over the control step the
    /// reference advances with its own velocity and acceleration (a second-order hold), so a
    /// smooth trajectory sampled at 100 Hz is tracked smoothly at 500 Hz.
    Track(JointReference<'a>),
    /// Apply these joint torques (N m, clipped to the torque limits) for the whole control step.
    Torque(&'a [f64]),
}

impl<'a> Command<'a> {
    /// Track `q` with zero desired velocity and acceleration.
    pub fn hold(q: &'a [f64]) -> Self {
        Command::Track(JointReference {
            q,
            qd: None,
            qdd: None,
        })
    }
}

/// Why a step was cut short.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Divergence {
    /// MuJoCo raised this warning (it then resets the state itself).
    Warning(&'static str),
    /// A position or velocity became NaN or infinite.
    NonFinite,
}

/// The numerical outcome of [`Simulation::step`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepOutcome {
    /// `Some` when the physics diverged during the step; the episode should end.
    pub diverged: Option<Divergence>,
}

/// A box's pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxPose {
    /// Centre position (m).
    pub pos: [f64; 3],
    /// Orientation quaternion (w, x, y, z).
    pub quat: [f64; 4],
}

/// MuJoCo's warnings that mean the physics has diverged.
const DIVERGENCE_WARNINGS: [(MjtWarning, &str); 4] = [
    (MjtWarning::mjWARN_BADQPOS, "bad qpos (NaN or huge)"),
    (MjtWarning::mjWARN_BADQVEL, "bad qvel (NaN or huge)"),
    (MjtWarning::mjWARN_BADQACC, "bad qacc (simulation unstable)"),
    (MjtWarning::mjWARN_BADCTRL, "bad ctrl"),
];

/// One simulated world: the robot under computed-torque control, the table and the boxes.
///
/// `Send` (the model is shared through an `Arc`), so simulations can run on worker threads.
#[derive(Debug)]
pub struct Simulation {
    scene: Scene,
    data: MjData<Arc<MjModel>>,
    tracker: TrajectoryTracker,
    steps: u64,
    warnings_seen: [i32; 4],
    recorder: Option<Recorder>,
    tau: Vec<f64>,
    q_ref: Vec<f64>,
    qd_ref: Vec<f64>,
    physics_time: Duration,
}

impl Simulation {
    /// A simulation of `scene`, reset to the rest posture.
    pub fn new(scene: &Scene) -> Self {
        crate::init();
        let data = MjData::new(scene.model().clone());
        let nv = scene.layout().dims.1;
        let n = scene.layout().joints.len();
        let mut sim = Simulation {
            scene: scene.clone(),
            data,
            tracker: TrajectoryTracker::new(nv),
            steps: 0,
            warnings_seen: [0; 4],
            recorder: None,
            tau: vec![0.0; n],
            q_ref: vec![0.0; n],
            qd_ref: vec![0.0; n],
            physics_time: Duration::ZERO,
        };
        sim.reset();
        sim
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The layout.
    pub fn layout(&self) -> &Layout {
        self.scene.layout()
    }

    /// Resets to the model's initial state with the robot in its rest posture ([`Layout::rest`]:
    /// [`crate::REST_POSTURE`] on the DB humanoid), at rest.
    pub fn reset(&mut self) {
        self.data.reset();
        let layout = self.scene.layout_arc();
        {
            let qpos = self.data.qpos_mut();
            for (j, &q) in layout.joints.iter().zip(&layout.rest) {
                qpos[j.qpos] = q;
            }
        }
        self.steps = 0;
        self.recorder = None;
        self.data.forward();
        self.warnings_seen = self.divergence_counts();
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.data.time()
    }

    /// Physics steps since reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Time spent inside MuJoCo's physics (`mj_step1` and `mj_step2`) by [`Simulation::step`]
    /// since this simulation was made: the physics alone, without the controller, the checks
    /// or the recording around it. A running total, not part of the state: neither
    /// [`Simulation::reset`] nor [`Simulation::restore`] turns it back. The demonstrator reads
    /// it around each push to report the physics floor of its demonstrations
    /// (`DemonstratorProfile::physics_kept`).
    pub fn physics_time(&self) -> Duration {
        self.physics_time
    }

    /// Control period (s): [`FRAME_SKIP`] physics steps.
    pub fn control_dt(&self) -> f64 {
        self.scene.timestep() * FRAME_SKIP as f64
    }

    /// The integration state: time, positions, velocities, actuation, controls and the
    /// solver's warm start. It is all there is to an awake simulation; it cannot hold what
    /// MuJoCo keeps of a sleeping island (the boxes at rest sleep: `mjcf/scene.xml`), so
    /// [`Simulation::set_state`] wakes it and stepping on from there may differ in the last
    /// bits. For a bit-identical copy use [`Simulation::checkpoint`] or
    /// [`Simulation::copy_from`].
    pub fn state(&self) -> SimState {
        SimState {
            steps: self.steps,
            time: self.data.time(),
            qpos: self.data.qpos().to_vec(),
            qvel: self.data.qvel().to_vec(),
            act: self.data.act().to_vec(),
            ctrl: self.data.ctrl().to_vec(),
            qacc_warmstart: self.data.qacc_warmstart().to_vec(),
        }
    }

    /// Restores a state taken with [`Simulation::state`] (from a simulation of the same scene),
    /// from a reset of MuJoCo's data, so every island awake whatever this simulation held:
    /// bit-identical to the simulation the state came from when nothing in that one slept
    /// ([`Simulation::state`]).
    pub fn set_state(&mut self, state: &SimState) -> Result<(), SimError> {
        let (nq, nv, nu) = self.scene.layout().dims;
        check_vector("state.qpos", &state.qpos, nq)?;
        check_vector("state.qvel", &state.qvel, nv)?;
        check_vector("state.act", &state.act, self.data.act().len())?;
        check_vector("state.ctrl", &state.ctrl, nu)?;
        check_vector("state.qacc_warmstart", &state.qacc_warmstart, nv)?;
        check_finite("state.time", &[state.time])?;
        // From a reset: what the destination held before (a sleeping island's latent state,
        // applied forces) does not leak into the restored run.
        self.data.reset();
        self.data.qpos_mut().copy_from_slice(&state.qpos);
        self.data.qvel_mut().copy_from_slice(&state.qvel);
        self.data.act_mut().copy_from_slice(&state.act);
        self.data.ctrl_mut().copy_from_slice(&state.ctrl);
        self.data
            .qacc_warmstart_mut()
            .copy_from_slice(&state.qacc_warmstart);
        self.data.set_time(state.time);
        self.steps = state.steps;
        self.data.forward();
        // The reset cleared MuJoCo's warning counts: read from there on.
        self.warnings_seen = self.divergence_counts();
        Ok(())
    }

    /// Takes the state of `other`, a simulation of the same scene, whole (all of MuJoCo's
    /// data, sleeping islands included: `mj_copyData`), so that stepping both on gives the
    /// same bits; [`Simulation::set_state`] of `other.state()` wakes what sleeps. The
    /// recording and the torques of this simulation are left as they are. A simulation of
    /// another scene is a [`SimError::ModelMismatch`].
    pub fn copy_from(&mut self, other: &Simulation) -> Result<(), SimError> {
        self.take_data(&other.data, other.steps, "the copied simulation's")
    }

    /// MuJoCo's whole data from `data` (`mj_copyData`) and the step count `steps`; `what`
    /// names the source in the [`SimError::ModelMismatch`] of another scene's data.
    fn take_data(
        &mut self,
        data: &MjData<Arc<MjModel>>,
        steps: u64,
        what: &'static str,
    ) -> Result<(), SimError> {
        data.copy_to(&mut self.data)
            .map_err(|e| SimError::ModelMismatch {
                what,
                reason: e.to_string(),
            })?;
        self.steps = steps;
        self.warnings_seen = self.divergence_counts();
        Ok(())
    }

    /// Number of actuated joints (30 on the DB humanoid).
    pub fn n_joints(&self) -> usize {
        self.tau.len()
    }

    /// Joint angles (rad, or m for a slide), joint order.
    pub fn joint_positions(&self) -> JointValues {
        let qpos = self.data.qpos();
        let mut out = JointValues::with_len(self.n_joints());
        for (o, j) in out.iter_mut().zip(&self.scene.layout().joints) {
            *o = qpos[j.qpos];
        }
        out
    }

    /// Joint velocities (rad/s), joint order.
    pub fn joint_velocities(&self) -> JointValues {
        let qvel = self.data.qvel();
        let mut out = JointValues::with_len(self.n_joints());
        for (o, j) in out.iter_mut().zip(&self.scene.layout().joints) {
            *o = qvel[j.dof];
        }
        out
    }

    /// Joint torques applied at the last physics step (N m).
    pub fn joint_torques(&self) -> JointValues {
        JointValues::from_slice(&self.tau)
    }

    /// Puts the robot in configuration `q` (one finite angle per joint) at rest, without
    /// simulating.
    pub fn set_joint_positions(&mut self, q: &[f64]) -> Result<(), SimError> {
        check_vector("joint positions", q, self.n_joints())?;
        let layout = self.scene.layout_arc();
        for (j, &v) in layout.joints.iter().zip(q) {
            self.data.qpos_mut()[j.qpos] = v;
            self.data.qvel_mut()[j.dof] = 0.0;
        }
        self.data.forward();
        Ok(())
    }

    /// Position of a hand site (the end of the palm plate on the DB humanoid), m. A hand the
    /// robot does not have (the left of a one-armed imitator) is a [`SimError::OutOfRange`].
    pub fn hand_position(&self, hand: Hand) -> Result<[f64; 3], SimError> {
        let site = self.hand_site(&self.scene.layout().hand_sites, hand)?;
        Ok(self.data.site_xpos()[site])
    }

    /// Positions of every hand the robot has (right, then left).
    pub fn hand_positions(&self) -> HandValues {
        let xpos = self.data.site_xpos();
        let sites = &self.scene.layout().hand_sites;
        let mut out = HandValues::with_len(sites.len());
        for (o, &s) in out.iter_mut().zip(sites) {
            *o = xpos[s];
        }
        out
    }

    /// Position of a shoulder site, m (as [`Simulation::hand_position`]).
    pub fn shoulder_position(&self, hand: Hand) -> Result<[f64; 3], SimError> {
        let site = self.hand_site(&self.scene.layout().shoulder_sites, hand)?;
        Ok(self.data.site_xpos()[site])
    }

    /// A ball the hand cannot leave, whatever the joints do: its centre (m) is the origin of
    /// the highest moving body on the path from the world to the hand now, its radius (m)
    /// the sum of the offsets below it along that path (body and site offsets, joint anchors,
    /// slide ranges). For the observation space of imitators other than the DB humanoid.
    pub fn hand_reach(&self, hand: Hand) -> Result<([f64; 3], f64), SimError> {
        let site = self.hand_site(&self.scene.layout().hand_sites, hand)?;
        let m = self.scene.model();
        let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let (parents, body_pos) = (m.body_parentid(), m.body_pos());
        let (jntnum, jntadr) = (m.body_jntnum(), m.body_jntadr());
        let (jnt_pos, jnt_type, jnt_range) = (m.jnt_pos(), m.jnt_type(), m.jnt_range());
        // The path from the hand's body up to the world, with each body's own reach: its
        // joints' anchors and slide travel.
        let mut path = Vec::new();
        let mut b = m.site_bodyid()[site] as usize;
        while b != 0 {
            path.push(b);
            b = parents[b] as usize;
        }
        if path.is_empty() {
            // A hand on the world body never moves.
            return Ok((self.data.site_xpos()[site], 0.0));
        }
        let top = path.iter().rposition(|&b| jntnum[b] > 0).unwrap_or(0);
        let mut reach = norm(&m.site_pos()[site]);
        for (i, &b) in path.iter().enumerate().take(top + 1) {
            for j in jntadr[b].max(0) as usize..(jntadr[b].max(0) + jntnum[b]) as usize {
                reach += norm(&jnt_pos[j]);
                if jnt_type[j] == mujoco_rs::prelude::MjtJoint::mjJNT_SLIDE {
                    reach += jnt_range[j][0].abs().max(jnt_range[j][1].abs());
                }
            }
            if i < top {
                reach += norm(&body_pos[b]);
            }
        }
        Ok((self.data.xpos()[path[top]], reach))
    }

    /// How far (m) the colliding geoms of a hand's body and of every body below it (fingers,
    /// a gripper) reach beyond the hand's site along `axis`, a direction in the site's frame
    /// (normalised here): the largest (point − site) · axis over a mesh's vertices and the
    /// corners of another geom's bounding box, or 0 if none reaches past the site. A hand
    /// pushing with its site at a box's mid-height, its axis down, puts whatever reaches
    /// further than half the box's height into the table (`imitgym robot check` warns).
    pub fn hand_overhang(&self, hand: Hand, axis: [f64; 3]) -> Result<f64, SimError> {
        let site = self.hand_site(&self.scene.layout().hand_sites, hand)?;
        let m = self.scene.model();
        let r = &self.data.site_xmat()[site];
        let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if !norm.is_finite() || norm == 0.0 {
            return Err(SimError::OutOfRange {
                what: "tool axis",
                value: format!("{axis:?}"),
                allowed: "a nonzero direction".into(),
            });
        }
        let a: [f64; 3] =
            std::array::from_fn(|i| (0..3).map(|k| r[3 * i + k] * axis[k]).sum::<f64>() / norm);
        let p = self.data.site_xpos()[site];
        Ok(self
            .hand_geoms(site)
            .map(|g| crate::geom_extent::geom_reach(m, &self.data, g, p, a))
            .fold(0.0f64, f64::max))
    }

    /// The centre of mass (m) of a hand's body and of every body below it (the hand, its
    /// fingers, a gripper), in the hand's site frame: where the hand's bulk lies from its point.
    pub fn hand_mass_centre(&self, hand: Hand) -> Result<[f64; 3], SimError> {
        let site = self.hand_site(&self.scene.layout().hand_sites, hand)?;
        let body = self.scene.model().site_bodyid()[site] as usize;
        let (c, p) = (self.data.subtree_com()[body], self.data.site_xpos()[site]);
        let r = &self.data.site_xmat()[site];
        // World = R · local, R row-major: local = Rᵀ (c − p).
        Ok(std::array::from_fn(|k| {
            (0..3).map(|i| r[3 * i + k] * (c[i] - p[i])).sum()
        }))
    }

    /// How far (m) a hand's site is from the colliding geoms of the hand's body and of every
    /// body below it (what moves with the hand and touches a box it pushes), by their
    /// world-aligned boxes (a mesh's around its vertices; never smaller than the geoms): 0
    /// inside one, infinite when there is none (a hand link whose URDF has no `<collision>`:
    /// the hand passes through what it pushes).
    pub fn hand_contact_gap(&self, hand: Hand) -> Result<f64, SimError> {
        let site = self.hand_site(&self.scene.layout().hand_sites, hand)?;
        let m = self.scene.model();
        let p = self.data.site_xpos()[site];
        Ok(self
            .hand_geoms(site)
            .map(|g| {
                let [lo, hi] = crate::geom_extent::geom_world_extent(m, &self.data, g);
                (0..3)
                    .map(|k| (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(f64::INFINITY, f64::min))
    }

    /// The colliding geoms (with the boxes: `contype` bit 2) of the body of hand site `site`
    /// and of every body below it.
    fn hand_geoms(&self, site: usize) -> impl Iterator<Item = usize> + '_ {
        let m = self.scene.model();
        let parents = m.body_parentid();
        let hand_body = m.site_bodyid()[site] as usize;
        let below = move |mut b: usize| loop {
            if b == hand_body {
                return true;
            }
            if b == 0 {
                return false;
            }
            b = parents[b] as usize;
        };
        let (bodies, contype) = (m.geom_bodyid(), m.geom_contype());
        (0..bodies.len()).filter(move |&g| contype[g] & 2 != 0 && below(bodies[g] as usize))
    }

    fn hand_site(&self, sites: &[usize], hand: Hand) -> Result<usize, SimError> {
        sites
            .get(hand.index())
            .copied()
            .ok_or_else(|| SimError::OutOfRange {
                what: "hand",
                value: hand.name().into(),
                allowed: format!(
                    "a hand the robot has: {}",
                    self.layout()
                        .hands()
                        .iter()
                        .map(|h| h.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
    }

    /// Pose of box `index` (0..3).
    pub fn box_pose(&self, index: usize) -> Result<BoxPose, SimError> {
        let b = self.box_index(index)?;
        let q = &self.data.qpos()[b.qpos..b.qpos + 7];
        Ok(BoxPose {
            pos: [q[0], q[1], q[2]],
            quat: [q[3], q[4], q[5], q[6]],
        })
    }

    /// Linear and angular velocity of box `index` (m/s, rad/s; world frame, as MuJoCo's free
    /// joint stores them).
    pub fn box_velocity(&self, index: usize) -> Result<[f64; 6], SimError> {
        let b = self.box_index(index)?;
        let v = &self.data.qvel()[b.dof..b.dof + 6];
        Ok(std::array::from_fn(|i| v[i]))
    }

    /// Places box `index` at `pose` (the quaternion is normalised) with zero velocity.
    pub fn set_box_pose(&mut self, index: usize, pose: &BoxPose) -> Result<(), SimError> {
        check_finite("box position", &pose.pos)?;
        check_finite("box quaternion", &pose.quat)?;
        let norm = pose.quat.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm < 1e-9 {
            return Err(SimError::OutOfRange {
                what: "box quaternion",
                value: format!("{:?}", pose.quat),
                allowed: "non-zero".into(),
            });
        }
        let b = self.box_index(index)?.clone();
        let qpos = self.data.qpos_mut();
        qpos[b.qpos..b.qpos + 3].copy_from_slice(&pose.pos);
        for k in 0..4 {
            qpos[b.qpos + 3 + k] = pose.quat[k] / norm;
        }
        self.data.qvel_mut()[b.dof..b.dof + 6].fill(0.0);
        self.data.forward();
        Ok(())
    }

    fn box_index(&self, index: usize) -> Result<&crate::layout::BoxIndex, SimError> {
        self.scene
            .layout()
            .boxes
            .get(index)
            .ok_or_else(|| SimError::OutOfRange {
                what: "box index",
                value: index.to_string(),
                allowed: format!("0..{N_BOXES}"),
            })
    }

    /// Which boxes sleep now: at rest, left out of the physics until something awake touches
    /// them (MuJoCo's sleeping islands, enabled in `mjcf/scene.xml`; a scene that does not
    /// enable them never sleeps).
    pub fn boxes_asleep(&self) -> [bool; N_BOXES] {
        let tree = self.scene.model().body_treeid();
        let asleep = self.data.tree_asleep();
        let boxes = &self.scene.layout().boxes;
        std::array::from_fn(|b| usize::try_from(tree[boxes[b].body]).is_ok_and(|t| asleep[t] >= 0))
    }

    /// Which hand touches which box now: `[hand][box]` (a hand the robot lacks touches none).
    pub fn hand_box_contacts(&self) -> [[bool; N_BOXES]; 2] {
        let roles = &self.scene.layout().geom_roles;
        let mut out = [[false; N_BOXES]; 2];
        for c in self.data.contact() {
            let (r1, r2) = (roles[c.geom1 as usize], roles[c.geom2 as usize]);
            for (bx, other) in [(r1.r#box, r2), (r2.r#box, r1)] {
                if let Some(b) = bx {
                    for (touching, in_arm) in out.iter_mut().zip(other.hand) {
                        touching[b] |= in_arm;
                    }
                }
            }
        }
        out
    }

    /// How many contacts the table has now with anything but the boxes: with the robot's
    /// moving links (static bodies never collide), so that a robot mounted into the table is
    /// seen.
    pub fn table_contacts(&self) -> usize {
        self.table_contacts_without(&[])
    }

    /// [`Simulation::table_contacts`] but those of the arms of `arms` (their geoms of
    /// [`crate::Layout::hand_geoms`]).
    pub fn table_contacts_without(&self, arms: &[Hand]) -> usize {
        let layout = self.scene.layout();
        let table = layout.table_geom;
        self.data
            .contact()
            .iter()
            .filter(|c| {
                let (g1, g2) = (c.geom1 as usize, c.geom2 as usize);
                let other = if g1 == table {
                    g2
                } else if g2 == table {
                    g1
                } else {
                    return false;
                };
                let role = &layout.geom_roles[other];
                role.r#box.is_none() && !arms.iter().any(|h| role.hand[h.index()])
            })
            .count()
    }

    /// Whether a geom of the robot that does not move (its base, welded to the world, as the
    /// table is) overlaps the table top, by their bounding boxes: MuJoCo never collides two
    /// static bodies, so [`Simulation::table_contacts`] cannot see a robot mounted with its
    /// base in the table. The robot's geoms are every geom (seen or colliding) but the
    /// world's (the floor), the table's and the boxes'.
    pub fn mounted_into_table(&self) -> bool {
        let m = self.scene.model();
        let layout = self.scene.layout();
        let table = layout.table_geom;
        let [lo, hi] = self.table_top_box();
        let (bodies, weld) = (m.geom_bodyid(), m.body_weldid());
        let table_body = bodies[table];
        (0..bodies.len()).any(|g| {
            let b = bodies[g];
            b != 0
                && b != table_body
                && layout.geom_roles[g].r#box.is_none()
                && weld[b as usize] == 0
                && {
                    let [a, b] = crate::geom_extent::geom_world_extent(m, &self.data, g);
                    (0..3).all(|i| a[i] < hi[i] && lo[i] < b[i])
                }
        })
    }

    /// The table top's world-aligned box (lowest corner, highest corner; m), from the scene's
    /// `table_top` geom.
    pub fn table_top_box(&self) -> [[f64; 3]; 2] {
        let table = self.scene.layout().table_geom;
        crate::geom_extent::geom_world_box(self.scene.model(), &self.data, table)
    }

    /// Starts recording the paper's observations from now on (see [`Recorder`]).
    pub fn start_recording(&mut self, recorder: Recorder) {
        let mut recorder = recorder;
        recorder.push(&self.frame());
        self.recorder = Some(recorder);
    }

    /// Stops recording and returns what was recorded, if recording.
    pub fn finish_recording(&mut self) -> Option<Recording> {
        self.recorder.take().map(Recorder::finish)
    }

    /// The current observation frame.
    pub fn frame(&self) -> Frame {
        Frame {
            t: self.steps as f64 * self.scene.timestep(),
            boxes: std::array::from_fn(|b| {
                let a = self.scene.layout().boxes[b].qpos;
                let q = self.data.qpos();
                [q[a], q[a + 1], q[a + 2]]
            }),
            joints: self.joint_positions(),
            hands: self.hand_positions(),
            contacts: {
                let all = self.hand_box_contacts();
                HandContacts::from_slice(&all[..self.scene.layout().hand_sites.len()])
            },
        }
    }

    /// Advances one control step ([`FRAME_SKIP`] physics steps) under `command`.
    ///
    /// A command of the wrong length or with a NaN/inf is an `Err` and nothing is simulated.
    /// Divergence is not an error: it is reported in the [`StepOutcome`] (MuJoCo has then reset
    /// the state), and the step stops there.
    pub fn step(&mut self, command: Command<'_>) -> Result<StepOutcome, SimError> {
        let n = self.n_joints();
        match command {
            Command::Track(r) => {
                check_vector("reference q", r.q, n)?;
                if let Some(qd) = r.qd {
                    check_vector("reference qd", qd, n)?;
                }
                if let Some(qdd) = r.qdd {
                    check_vector("reference qdd", qdd, n)?;
                }
            }
            Command::Torque(t) => check_vector("torque", t, n)?,
        }
        let dt = self.scene.timestep();
        let layout = self.scene.layout_arc();
        for k in 0..FRAME_SKIP {
            let started = Instant::now();
            self.data.step1();
            self.physics_time += started.elapsed();
            match command {
                Command::Track(r) => {
                    let s = k as f64 * dt;
                    for i in 0..n {
                        let (qd, qdd) = (r.qd.map_or(0.0, |v| v[i]), r.qdd.map_or(0.0, |v| v[i]));
                        self.q_ref[i] = r.q[i] + qd * s + 0.5 * qdd * s * s;
                        self.qd_ref[i] = qd + qdd * s;
                    }
                    let reference = JointReference {
                        q: &self.q_ref,
                        qd: Some(&self.qd_ref),
                        qdd: r.qdd,
                    };
                    self.tracker
                        .torques(&self.data, &layout, &reference, &mut self.tau);
                }
                Command::Torque(t) => {
                    for (i, j) in layout.joints.iter().enumerate() {
                        self.tau[i] = t[i].clamp(-j.torque_limit, j.torque_limit);
                    }
                }
            }
            let ctrl = self.data.ctrl_mut();
            for (j, &t) in layout.joints.iter().zip(&self.tau) {
                ctrl[j.actuator] = t;
            }
            let started = Instant::now();
            self.data.step2();
            self.physics_time += started.elapsed();
            self.steps += 1;
            if let Some(d) = self.check_divergence() {
                return Ok(StepOutcome { diverged: Some(d) });
            }
            if self.recorder.is_some() {
                let frame = self.frame();
                if let Some(r) = self.recorder.as_mut() {
                    r.push(&frame);
                }
            }
        }
        Ok(StepOutcome::default())
    }

    fn divergence_counts(&self) -> [i32; 4] {
        let w = self.data.warning();
        DIVERGENCE_WARNINGS.map(|(i, _)| w[i as usize].number)
    }

    fn check_divergence(&mut self) -> Option<Divergence> {
        let counts = self.divergence_counts();
        let fresh = DIVERGENCE_WARNINGS
            .iter()
            .zip(counts.iter().zip(self.warnings_seen))
            .find(|(_, (now, seen))| **now > *seen);
        self.warnings_seen = counts;
        if let Some(((_, what), _)) = fresh {
            // MuJoCo's reset after a bad acceleration sets that warning's count back to 1: the
            // counts start from 0 again, so that the next divergence is a new count too.
            let w = self.data.warning_mut();
            for (i, _) in DIVERGENCE_WARNINGS {
                w[i as usize].number = 0;
            }
            self.warnings_seen = [0; 4];
            return Some(Divergence::Warning(what));
        }
        let finite = self
            .data
            .qpos()
            .iter()
            .chain(self.data.qvel())
            .all(|v| v.is_finite());
        (!finite).then_some(Divergence::NonFinite)
    }

    /// The MuJoCo data, for the renderer to copy.
    #[cfg(feature = "render")]
    pub(crate) fn data(&self) -> &MjData<Arc<MjModel>> {
        &self.data
    }
}

impl Simulation {
    /// Advances `n` plain `mj_step`s with the controls as they are: no controller, no checks, no
    /// recording. For measuring the controller's overhead (`imitgym bench step`), not for use.
    #[cfg(feature = "testing")]
    pub fn raw_mj_steps(&mut self, n: usize) {
        for _ in 0..n {
            self.data.step();
        }
        self.steps += n as u64;
    }

    /// [`Simulation::raw_mj_steps`] with box `awake` kept from sleeping (its tree's awake
    /// count held at MuJoCo's most awake before every step), the other boxes left to sleep:
    /// the world of a push, one box in play, without the push. For the demonstrator's physics
    /// floor (`imitgym bench env`), not for use.
    #[cfg(feature = "testing")]
    pub fn raw_mj_steps_with_box_awake(&mut self, n: usize, awake: usize) {
        const MOST_AWAKE: i32 = -1 - mujoco_rs::mujoco_c::mjMINAWAKE as i32;
        let body = self.scene.layout().boxes[awake].body;
        let tree = usize::try_from(self.scene.model().body_treeid()[body]).ok();
        for _ in 0..n {
            if let Some(t) = tree {
                // SAFETY: `t` is a tree of this model; only an awake tree's count (negative) is
                // changed, to another awake value, which leaves the sleep cycles (the
                // non-negative entries) as they are.
                let asleep = unsafe { self.data.tree_asleep_mut() };
                if asleep[t] < 0 {
                    asleep[t] = MOST_AWAKE;
                }
            }
            self.data.step();
        }
        self.steps += n as u64;
    }
}

impl Simulation {
    /// Deepest penetration (m) among the current hand–box and box–table contacts; 0 when none
    /// overlap.
    pub fn max_penetration(&self) -> f64 {
        let layout = self.scene.layout();
        let watched = |g: usize| {
            layout.boxes.iter().any(|b| b.geom == g)
                || layout.hand_geoms.iter().any(|h| h.contains(&g))
                || g == layout.table_geom
        };
        self.data
            .contact()
            .iter()
            .filter(|c| watched(c.geom1 as usize) && watched(c.geom2 as usize))
            .map(|c| (-c.dist).max(0.0))
            .fold(0.0, f64::max)
    }
}

/// A saved point of a [`Simulation`]: the whole of its MuJoCo data (with the sleeping
/// islands' latent state, which [`SimState`] cannot hold: see [`Simulation::set_state`]), its
/// recording so far and its last torques, to try something and go back bit for bit.
#[derive(Clone)]
pub struct Checkpoint {
    data: MjData<Arc<MjModel>>,
    steps: u64,
    recorder: Option<Recorder>,
    tau: Vec<f64>,
}

impl std::fmt::Debug for Checkpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Checkpoint")
            .field("steps", &self.steps)
            .field("time", &self.data.time())
            .field("recording", &self.recorder.is_some())
            .finish_non_exhaustive()
    }
}

impl Simulation {
    /// Saves the state (all of MuJoCo's data: `mj_copyData`) and the recording so far.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            data: self.data.clone(),
            steps: self.steps,
            recorder: self.recorder.clone(),
            tau: self.tau.clone(),
        }
    }

    /// Returns to a checkpoint of this simulation (bit-identical: stepping on from here repeats
    /// what stepping on from the checkpoint did, sleeping islands included). A checkpoint of a
    /// simulation of another scene is a [`SimError::ModelMismatch`].
    pub fn restore(&mut self, checkpoint: &Checkpoint) -> Result<(), SimError> {
        self.take_data(&checkpoint.data, checkpoint.steps, "the checkpoint's")?;
        self.recorder = checkpoint.recorder.clone();
        self.tau.clone_from(&checkpoint.tau);
        Ok(())
    }
}
