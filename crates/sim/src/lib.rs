#![doc = include_str!("../README.md")]

mod atomic_file;
#[cfg(feature = "testing")]
pub mod bench;
mod clearance;
mod error;
mod geom_extent;
mod imitator;
mod inline_vec;
mod kinematics;
mod layout;
mod mujoco_log;
mod reach;
mod recorder;
#[cfg(feature = "render")]
pub mod render;
mod rest;
mod scene;
mod simulation;
mod state;
mod tracker;

pub use atomic_file::{
    AtomicFile, remove_temporary_files, remove_temporary_files_on_signals, sweep_stale_in,
    write_atomically,
};
pub use clearance::{Clearance, PlacedBoxes, Sweep};
pub use error::SimError;
#[cfg(feature = "render")]
pub use imitator::render_rest;
pub use imitator::{
    HOLD_PERTURBATION, HOLD_SETTLE_S, HoldReport, RestFooting, ServoedJoint, compile_world_with,
    hold_rest, rest_footing,
};
pub use inline_vec::{HandContacts, HandValues, InlineVec, JointValues, MAX_JOINTS};
pub use kinematics::{MjKinematics, TRUNK_JOINTS};
pub use layout::{
    ARM_JOINTS, BOX_NAMES, BoxIndex, GeomRole, Hand, JOINT_NAMES, JointIndex, Layout, N_BOXES,
    N_JOINTS, UNLIMITED_HINGE_RANGE,
};
pub use mujoco_log::{defer_to_host, init};
pub use reach::{
    IK_MAX_JOINT_VELOCITY, IkMethod, JointTrajectory, KNOT_MAX_ITERATIONS, KNOT_TOLERANCE,
    KNOTS_PER_SEGMENT, ReachError, ReachPlanner, minimum_jerk,
};
pub use recorder::{
    BOX_RATE_HZ, Frame, JOINT_RATE_HZ, Recorder, Recording, derivative, derivatives,
};
pub use rest::{REST_GRAVITY_SHARE, REST_LIMIT_MARGIN};
pub use scene::{BUILTIN_MJCF, REST_POSTURE, Scene};
pub use simulation::{
    BoxPose, Checkpoint, Command, Divergence, FRAME_SKIP, Simulation, StepOutcome,
};
pub use state::SimState;
pub use tracker::{FRICTION_BAND, JointReference, KD, KP, TrajectoryTracker};
