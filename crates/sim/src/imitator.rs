//! Other imitators than the built-in DB humanoid: the imitgym world (table, boxes, cameras,
//! lights) with another robot's MJCF in the humanoid's place, as `imitgym-robot` writes it
//! from a URDF.

use std::sync::Arc;

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_auxiliary::MjVfs;

use crate::scene::{SCENE_XML, model_error};
use crate::tracker::{JointReference, Servo, TrajectoryTracker};
use crate::{Scene, SimError};

/// Compiles the imitgym world with `robot` (a `<mujoco>` document, included where the scene
/// includes `db_humanoid.xml`).
pub fn compile_world_with(robot: &str) -> Result<MjModel, SimError> {
    crate::init();
    let mut vfs = MjVfs::new();
    for (name, text) in [("scene.xml", SCENE_XML), ("db_humanoid.xml", robot)] {
        vfs.add_from_buffer(name, text.as_bytes())
            .map_err(|e| SimError::ModelCompile {
                path: None,
                message: format!("virtual file {name}: {e}"),
            })?;
    }
    MjModel::from_xml_vfs("scene.xml", &vfs).map_err(|e| SimError::ModelCompile {
        path: None,
        message: model_error(e),
    })
}

impl Scene {
    /// The imitgym world with `robot` in the DB humanoid's place. The robot must have what
    /// the DB humanoid has (its 30 SL joints and motors, the hand and shoulder sites): the
    /// DB humanoid's own URDF does (`mjcf/db_humanoid.urdf`); robots of other shapes are
    /// checked with [`hold_rest`].
    pub fn with_robot(robot: &str) -> Result<Self, SimError> {
        Self::from_compiled(compile_world_with(robot)?)
    }

    /// The imitgym world with `robot`, any imitator, in the DB humanoid's place, its layout
    /// resolved by [`Layout::resolve_imitator`](crate::Layout::resolve_imitator): what the env
    /// reproduces in when the imitator is not the DB humanoid.
    pub fn imitator(robot: &str) -> Result<Self, SimError> {
        Self::from_imitator(compile_world_with(robot)?)
    }
}

/// An actuated joint of a compiled robot.
#[derive(Debug, Clone, PartialEq)]
pub struct ServoedJoint {
    /// Joint (and motor) name.
    pub name: String,
    /// Range, if limited.
    pub range: Option<[f64; 2]>,
    /// The motor's limit (N m or N).
    pub torque_limit: f64,
}

/// How far [`hold_rest`] pushes each joint from the rest posture before it lets the tracker
/// bring it back (rad or m, alternating in sign, kept in range): a start exactly at rest with
/// exact gravity compensation would never move, and so would prove nothing.
pub const HOLD_PERTURBATION: f64 = 0.05;

/// Time the tracker is given to bring the perturbed joints back before the errors count (s):
/// critically damped at ω_n = 30 rad/s ([`crate::KP`]), 0.05 rad decays below 1e-5 in 0.5 s.
pub const HOLD_SETTLE_S: f64 = 0.5;

/// How well a robot holds its rest posture under the computed-torque tracker.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldReport {
    /// The actuated joints, in actuator order.
    pub joints: Vec<ServoedJoint>,
    /// The posture held: the rest of the env's layout (every joint at 0, kept off its limits,
    /// and moved where its motors could not hold it against gravity).
    pub rest: Vec<f64>,
    /// Largest |q − rest| of each joint after [`HOLD_SETTLE_S`] (rad or m).
    pub max_error: Vec<f64>,
    /// Simulated time (s).
    pub seconds: f64,
    /// Set when MuJoCo reported a diverging state (then the errors are up to that step).
    pub diverged: bool,
    /// Wall time of the stepping alone (s), for `imitgym bench robot`.
    pub stepping_s: f64,
}

/// Compiles the world with `robot`, starts it [`HOLD_PERTURBATION`] away from its rest
/// posture, and tracks the rest posture for `seconds` with the tracker imitgym drives every
/// robot with (its gains, torques clipped to the motors, contacts with the table and boxes,
/// mimic constraints). Weak motors, a robot resting on the table or an unstable model show
/// as errors that do not vanish.
pub fn hold_rest(robot: &str, seconds: f64) -> Result<HoldReport, SimError> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(SimError::OutOfRange {
            what: "hold time",
            value: seconds.to_string(),
            allowed: "finite and positive (s)".into(),
        });
    }
    let model = Arc::new(compile_world_with(robot)?);
    let nu = model.ffi().nu as usize;
    let (servos, joints) = servoed_joints(&model);
    let rest = rest_posture(&model, &servos, &joints);
    let mut data = MjData::new(Arc::clone(&model));
    for (k, (s, (&q, j))) in servos.iter().zip(rest.iter().zip(&joints)).enumerate() {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        let mut start = q + sign * HOLD_PERTURBATION;
        if let Some([lo, hi]) = j.range {
            if !(lo..=hi).contains(&start) {
                start = q - sign * HOLD_PERTURBATION;
            }
            start = start.clamp(lo, hi);
        }
        data.qpos_mut()[s.qpos] = start;
    }
    data.forward();
    let mut tracker = TrajectoryTracker::new(model.ffi().nv as usize);
    let mut tau = vec![0.0; nu];
    let mut max_error = vec![0.0f64; nu];
    let dt = model.opt().timestep;
    let steps = (seconds / dt).ceil() as usize;
    let settled = (HOLD_SETTLE_S / dt).ceil() as usize;
    let reference = JointReference {
        q: &rest,
        qd: None,
        qdd: None,
    };
    let mut diverged = false;
    let clock = std::time::Instant::now();
    for step in 0..steps {
        data.step1();
        tracker.torques_of(&data, servos.iter().copied(), &reference, &mut tau);
        data.ctrl_mut().copy_from_slice(&tau);
        data.step2();
        let w = data.warning();
        if [
            MjtWarning::mjWARN_BADQACC,
            MjtWarning::mjWARN_BADQPOS,
            MjtWarning::mjWARN_BADQVEL,
        ]
        .iter()
        .any(|&k| w[k as usize].number > 0)
        {
            diverged = true;
            break;
        }
        if step < settled {
            continue;
        }
        let qpos = data.qpos();
        for ((e, s), &q) in max_error.iter_mut().zip(&servos).zip(&rest) {
            *e = e.max((qpos[s.qpos] - q).abs());
        }
    }
    let stepping_s = clock.elapsed().as_secs_f64();
    Ok(HoldReport {
        joints,
        rest,
        max_error,
        seconds,
        diverged,
        stepping_s,
    })
}

/// The actuated joints of `model`, in actuator order.
fn servoed_joints(model: &MjModel) -> (Vec<Servo>, Vec<ServoedJoint>) {
    let trnid = crate::layout::actuator_joints(model);
    let nu = trnid.len();
    let (qposadr, dofadr) = (model.jnt_qposadr(), model.jnt_dofadr());
    let (limited, ranges, ctrlrange) = (
        model.jnt_limited(),
        model.jnt_range(),
        model.actuator_ctrlrange(),
    );
    let mut servos = Vec::with_capacity(nu);
    let mut joints = Vec::with_capacity(nu);
    for (a, &j) in trnid.iter().enumerate() {
        let name = model
            .id_to_name(MjtObjBase::mjOBJ_JOINT, j)
            .unwrap_or_default()
            .to_string();
        let range = limited[j].then_some(ranges[j]);
        let torque_limit = ctrlrange[a][1];
        servos.push(Servo {
            qpos: qposadr[j] as usize,
            dof: dofadr[j] as usize,
            torque_limit,
        });
        joints.push(ServoedJoint {
            name,
            range,
            torque_limit,
        });
    }
    (servos, joints)
}

/// What a robot stands on at rest (see [`rest_footing`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestFooting {
    /// The height of its lowest point with its root at the origin (m; negative below it): the
    /// bottom of its geoms' bounding boxes. A robot mounted this much lower than the floor's
    /// height is on the floor, nothing of it in it (`imitgym_env::base_pose`). No geom: 0.
    pub lowest: f64,
    /// Whether the lowest point off the hands' chains is on a link a joint moves (a foot, a
    /// wheel) rather than on the robot's base, welded to its root: a robot on legs or wheels
    /// stands on the floor, an arm's base may stand on a pedestal.
    pub on_joints: bool,
}

/// What `robot`, at its rest posture with its root at the origin, stands on: its lowest
/// point, and whether its lowest point off the links the joints `leave_out` move (the hands'
/// chains: what a robot stands on is its feet, its wheels or its base, not its hands, which
/// may hang as low) is on a moving link.
pub fn rest_footing(robot: &str, leave_out: &[String]) -> Result<RestFooting, SimError> {
    crate::init();
    let model = Arc::new(
        MjModel::from_xml_string(robot).map_err(|e| SimError::ModelCompile {
            path: None,
            message: model_error(e),
        })?,
    );
    let (servos, joints) = servoed_joints(&model);
    let mut data = MjData::new(Arc::clone(&model));
    for (s, q) in servos.iter().zip(rest_posture(&model, &servos, &joints)) {
        data.qpos_mut()[s.qpos] = q;
    }
    data.forward();
    // Bodies are numbered parents first: a body is left out with its parent, or for a joint
    // of its own that is left out.
    let (parents, jntadr, jntnum) = (
        model.body_parentid(),
        model.body_jntadr(),
        model.body_jntnum(),
    );
    let mut moved = vec![false; parents.len()];
    for b in 1..parents.len() {
        let own = (0..jntnum[b].max(0) as usize).any(|k| {
            let name = model.id_to_name(MjtObjBase::mjOBJ_JOINT, jntadr[b] as usize + k);
            name.is_some_and(|n| leave_out.iter().any(|l| l == n))
        });
        moved[b] = moved[parents[b] as usize] || own;
    }
    let (bodies, weld) = (model.geom_bodyid(), model.body_weldid());
    let mut lowest = f64::INFINITY;
    let mut footing_z = f64::INFINITY;
    let mut on_joints = false;
    for g in 0..bodies.len() {
        let z = crate::geom_extent::geom_world_extent(&model, &data, g)[0][2];
        lowest = lowest.min(z);
        if !moved[bodies[g] as usize] && z < footing_z {
            footing_z = z;
            // Welded to the world (the root is fixed in the robot's own model) or not.
            on_joints = weld[bodies[g] as usize] != 0;
        }
    }
    Ok(RestFooting {
        lowest: if lowest.is_finite() { lowest } else { 0.0 },
        on_joints,
    })
}

/// The rest posture of the robot (`crate::rest::imitator_rest`), as the env's layout has it.
fn rest_posture(model: &MjModel, servos: &[Servo], joints: &[ServoedJoint]) -> Vec<f64> {
    let jnt_type = model.jnt_type();
    let trnid = crate::layout::actuator_joints(model);
    let rest: Vec<crate::rest::RestJoint> = servos
        .iter()
        .zip(joints)
        .zip(&trnid)
        .map(|((s, j), &id)| crate::rest::RestJoint {
            qpos: s.qpos,
            dof: s.dof,
            range: j.range,
            slide: jnt_type[id] == MjtJoint::mjJNT_SLIDE,
            torque_limit: s.torque_limit,
        })
        .collect();
    crate::rest::imitator_rest(model, &rest)
}

/// The imitgym world with `robot` at its rest posture, rendered from `camera` (OSMesa).
#[cfg(feature = "render")]
pub fn render_rest(
    robot: &str,
    camera: &crate::render::Camera,
    width: u32,
    height: u32,
) -> Result<image::RgbImage, SimError> {
    let model = Arc::new(compile_world_with(robot)?);
    let (servos, joints) = servoed_joints(&model);
    let mut data = MjData::new(Arc::clone(&model));
    for (s, q) in servos.iter().zip(rest_posture(&model, &servos, &joints)) {
        data.qpos_mut()[s.qpos] = q;
    }
    data.forward();
    crate::render::Renderer::for_model(model, width, height)?.render_data(&data, camera)
}
