//! The harness's error type.

use imitgym_env::EnvError;

/// What can go wrong in setting up a benchmark (a failing episode is not an error: it is
/// recorded in its [`EpisodeRecord`](crate::EpisodeRecord)).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HarnessError {
    /// No reference agent has this name.
    #[error("unknown agent `{name}` (reference agents: {known})")]
    UnknownAgent {
        /// What was asked for.
        name: String,
        /// The reference agents' names, comma-separated.
        known: String,
    },
    /// A benchmark option is out of range.
    #[error("bad benchmark option `{name}` = {value}: {allowed}")]
    Option {
        /// The option.
        name: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// An env could not be made (unknown task, unreadable task file, ...).
    #[error(transparent)]
    Env(#[from] EnvError),
    /// Table 1's level-4 protocol (held-out performances of the letters) could not run.
    #[error("Table 1's level-4 protocol: {0}")]
    Protocol(String),
    /// A report (or an agent's) read from JSON is malformed.
    #[error("cannot read {what}: {reason}")]
    Parse {
        /// What was read.
        what: &'static str,
        /// serde's message: what is wrong, and where.
        reason: String,
    },
    /// The run was cancelled ([`crate::Cancel`]) before every episode ran: no report.
    #[error("the benchmark was cancelled after {done} of {units} episodes")]
    Cancelled {
        /// Units (task, trial) whose episodes had run.
        done: usize,
        /// Units of the whole run.
        units: usize,
    },
    /// Writing the report failed; nothing half-written is left at `path`.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The destination.
        path: std::path::PathBuf,
        /// What failed.
        reason: String,
    },
}
