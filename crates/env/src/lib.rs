#![doc = include_str!("../README.md")]

pub mod agent;
pub mod aim;
pub mod base_pose;
pub mod cache;
pub mod demonstrator;
pub mod direction;
mod env;
mod error;
pub mod events;
mod export;
pub mod gesture;
mod hand_ik;
mod imitator;
mod import;
pub mod invariant;
pub mod layout;
mod npz;
pub mod observed;
mod relocation;
pub mod score;
pub mod spaces;
pub mod task;
mod vec_env;

pub use agent::{
    Agent, AgentError, Discovery, PrivilegedAgent, Recognition, StrategyProbabilities,
};
pub use cache::{CacheInfo, CacheSetting, CacheStats, DemonstrationCache, DemonstrationSource};
pub use demonstrator::{Demonstration, Demonstrator, DemonstratorProfile, Nuisance, Push};
pub use direction::Direction;
pub use env::{
    DEMONSTRATION_CACHE, DEMONSTRATION_CACHE_WITH_DISK, Env, EnvConfig, Reproduction, ResetOptions,
    Step, StepInfo,
};
pub use error::{EnvError, panic_message};
pub use events::{Event, EventCounts};
pub use export::write_npz;
pub use hand_ik::{
    HAND_TARGET_MAX_JOINT_VELOCITY, HandTargetIk, TOOL_AXIS_MASS_OFFSET, TOOL_DOWN_WEIGHT,
    ToolOverhang, tool_overhangs,
};
pub use imitator::{ImitatorSetting, hands_that_cannot_push, task_applicable};
pub use import::{EVENT_COLUMNS, read_events_from, read_events_npz};
pub use invariant::Invariant;
pub use layout::BoxLayout;
pub use npz::{MAX_NPZ_ARRAY_BYTES, MAX_NPZ_ENTRIES, open_npz};
pub use observed::{
    DemonstrationTruth, EpisodeKind, GestureTruth, GroundTruth, ImitatorView, Observed,
    ObservedDemonstration,
};
pub use relocation::{
    DEMONSTRATION_ATTEMPTS, RESERVED_CEILING_FRACTION, RESERVED_DEMONSTRABLE_SHARE,
    RESERVED_LAYOUT_ATTEMPTS, RESERVED_ROOM, RESERVED_SHARE_LAYOUTS,
};
pub use score::Score;
pub use spaces::{
    Action, ActionMode, BoxSpace, DictSpace, HAND_TARGET_HIGH, HAND_TARGET_LOW, HandTargetBox,
    Observation,
};
pub use task::{MAX_HORIZON_S, MIN_HORIZON_S, ReproductionLayout, StrategyKind, TaskSpec};
pub use vec_env::{AUTORESET_ATTEMPTS, AutoReset, VecEnv, VecStep, sub_seed};

#[cfg(test)]
mod thread_model {
    fn send_sync<T: Send + Sync>() {}

    /// An env and a vector env can be moved to and shared with other threads.
    #[test]
    fn env_and_vec_env_are_send_and_sync() {
        send_sync::<crate::Env>();
        send_sync::<crate::VecEnv>();
        send_sync::<crate::Observed>();
        send_sync::<crate::GroundTruth>();
    }
}
