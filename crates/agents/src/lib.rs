#![doc = include_str!("../README.md")]

mod error;
mod harness;
pub mod paper;
pub mod reference;
mod registry;
mod runner;

pub use error::HarnessError;
pub use harness::{AgentSummary, BenchmarkOptions, Report, TaskReport, benchmark, episode_seed};
pub use registry::{
    AgentContext, AgentFactory, AgentSpec, RANDOM_AGENT_SEED, REFERENCE_AGENTS, reference_agent,
};
pub use runner::{AnyAgent, EpisodeRecord, Failure, run_episode};
