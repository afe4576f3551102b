#![doc = include_str!("../README.md")]

pub mod agent;
pub mod demonstrator;
pub mod direction;
mod env;
mod error;
pub mod events;
mod export;
pub mod gesture;
pub mod invariant;
pub mod layout;
pub mod score;
pub mod spaces;
pub mod task;
mod vec_env;

pub use agent::{
    Agent, DoNothingAgent, EpisodeResult, OracleAgent, ReplayAgent, run_episode, run_to_end,
};
pub use demonstrator::{Demonstration, Demonstrator, Push};
pub use direction::Direction;
pub use env::{Env, EnvConfig, Info, ResetOptions, Step, StepInfo};
pub use error::EnvError;
pub use events::{Event, EventCounts};
pub use export::write_npz;
pub use invariant::Invariant;
pub use layout::BoxLayout;
pub use score::Score;
pub use spaces::{Action, ActionMode, Observation, Space};
pub use task::{ReproductionLayout, StrategyKind, TaskSpec};
pub use vec_env::{VecEnv, VecStep, sub_seed};
