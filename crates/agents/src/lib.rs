#![doc = include_str!("../README.md")]

mod error;
pub mod figures;
mod harness;
pub mod paper;
pub mod reference;
mod registry;
mod runner;
pub mod table1;

pub use error::HarnessError;
pub use harness::{
    AgentSummary, BenchmarkOptions, Cancel, Report, TaskReport, benchmark, episode_seed,
    write_atomically,
};
pub use registry::{
    AgentContext, AgentFactory, AgentSpec, BEST_PAPER_AGENT, RANDOM_AGENT_SEED, REFERENCE_AGENTS,
    reference_agent,
};
pub use runner::{AnyAgent, EpisodeRecord, Failure, run_episode};
pub use table1::{PAPER_TABLE_1, Table1, TableIk, run_table1, table1_agents, with_ik};
