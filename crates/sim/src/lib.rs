#![doc = include_str!("../README.md")]

#[cfg(feature = "testing")]
pub mod bench;
mod clearance;
mod error;
mod kinematics;
mod layout;
mod mujoco_log;
mod reach;
mod recorder;
#[cfg(feature = "render")]
pub mod render;
mod scene;
mod simulation;
mod state;
mod tracker;

pub use clearance::{Clearance, Sweep};
pub use error::SimError;
pub use kinematics::{MjKinematics, TRUNK_JOINTS};
pub use layout::{
    ARM_JOINTS, BOX_NAMES, BoxIndex, Hand, JOINT_NAMES, JointIndex, Layout, N_BOXES, N_JOINTS,
};
pub use mujoco_log::{defer_to_host, init};
pub use reach::{
    IK_MAX_JOINT_VELOCITY, IkMethod, JointTrajectory, KNOT_MAX_ITERATIONS, KNOT_TOLERANCE,
    KNOTS_PER_SEGMENT, ReachError, ReachPlanner, minimum_jerk,
};
pub use recorder::{BOX_RATE_HZ, Frame, JOINT_RATE_HZ, Recorder, Recording, derivative};
pub use scene::{BUILTIN_MJCF, REST_POSTURE, Scene};
pub use simulation::{
    BoxPose, Checkpoint, Command, Divergence, FRAME_SKIP, Simulation, StepOutcome,
};
pub use state::SimState;
pub use tracker::{JointReference, KD, KP, TrajectoryTracker};
