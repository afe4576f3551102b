#![doc = include_str!("../README.md")]

mod chain;
#[cfg(feature = "testing")]
pub mod db;
mod error;
mod kinematics;
pub mod limits;
mod pinv;
mod polish;
mod problem;
mod qp;
mod so3;
mod solve;
mod state;
pub mod tasks;
#[cfg(feature = "testing")]
pub mod testing;
#[cfg(feature = "testing")]
pub mod workload;

pub use chain::{ChainSite, RevoluteJoint, SerialChain};
pub use error::IkError;
pub use kinematics::{Kinematics, SiteFrame};
pub use limits::{JointPositionLimit, Limit, SiteHalfSpace, VelocityLimit};
pub use pinv::{PINV_DAMPING, PINV_NULLSPACE_GAIN, PseudoInverseIk, PseudoInverseOptions};
pub use polish::{FAST_PATH_MAX_ROUNDS, POLISH_MAX_ROUNDS, POLISH_TOLERANCE};
pub use problem::IkProblem;
pub use qp::{QP_ITERATIVE_REFINEMENT, QP_MAX_ITERATIONS, QpIk, QpIkOptions, UpdateMode};
pub use solve::{
    DEFAULT_DT, DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE, DifferentialIk, IkSolution, IkStatus,
    IkStep, StepStatus, limit_violation, solve_to,
};
pub use state::{Frames, State};
pub use tasks::{DampingTask, OrientationTask, PositionTask, PostureTask, Task, TaskTerms};
