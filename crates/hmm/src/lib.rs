#![doc = include_str!("../README.md")]

mod baum_welch;
mod error;
mod forward_backward;
mod init;
mod kernels;
mod log_product;
mod model;
mod parallel_e_step;
mod sample;
pub mod score;
mod small_states;
mod topology;
mod viterbi;

pub use baum_welch::{
    BaumWelch, DEFAULT_EMISSION_PSEUDO_COUNT, DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE,
    DEFAULT_TRANSITION_PSEUDO_COUNT, FitReport,
};
pub use error::{HmmError, Parameter, Result};
pub use forward_backward::ForwardBackward;
pub use init::Init;
pub use kernels::use_portable_kernels;
pub use model::{DiscreteHmm, HmmParams, ROW_SUM_TOLERANCE};
pub use parallel_e_step::{PARALLEL_E_STEP_WORK, parallel_e_step_applies, use_sequential_e_step};
pub use sample::Generated;
pub use score::{PAPER_THRESHOLD, PaperScale};
pub use topology::Topology;
