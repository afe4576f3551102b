#![doc = include_str!("../README.md")]

pub mod demonstrator;
pub mod direction;
mod error;
pub mod events;
mod gesture_shim;
pub mod invariant;
pub mod layout;
pub mod task;

pub use demonstrator::{Demonstration, Demonstrator, Push};
pub use direction::Direction;
pub use error::EnvError;
pub use events::{Event, EventCounts};
pub use invariant::Invariant;
pub use layout::BoxLayout;
pub use task::{ReproductionLayout, StrategyKind, TaskSpec};
