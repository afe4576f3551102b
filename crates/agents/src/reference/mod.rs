//! The reference agents: the floor, the ceiling and the naive copiers every imitation agent is
//! compared with.
//!
//! | agent | kind | what it does |
//! | --- | --- | --- |
//! | [`OracleAgent`] | privileged | knows the invariant and rehearses it on a copy of the world |
//! | [`ReplayAgent`] | plain | replays one demonstration's recorded joints |
//! | [`ModalCopyAgent`] | plain | pushes the most frequent box, direction and hand (and order) |
//! | [`RandomAgent`] | plain | seeded random joint targets |
//! | [`DoNothingAgent`] | plain | holds the rest posture |
//!
//! Only the oracle reports a discovery; the others discover nothing, and so have a retrieval
//! error of 100 %.

mod do_nothing;
mod modal_copy;
mod oracle;
mod random;
mod replay;

pub use do_nothing::DoNothingAgent;
pub use modal_copy::ModalCopyAgent;
pub use oracle::OracleAgent;
pub use random::{RANDOM_HOLD_S, RandomAgent};
pub use replay::{REPLAY_APPROACH_S, ReplayAgent};

use imitgym_env::{Action, Observed};
use imitgym_sim::{N_JOINTS, REST_POSTURE};

/// Plays a list of joint targets, one per step, then holds the last one (a return to rest
/// would be one more motion).
#[derive(Debug, Clone, Default)]
pub(crate) struct TargetStream {
    targets: Vec<[f64; N_JOINTS]>,
    k: usize,
}

impl TargetStream {
    pub(crate) fn new(targets: Vec<[f64; N_JOINTS]>) -> Self {
        TargetStream { targets, k: 0 }
    }

    /// Whether every target has been sent (from now on the last one is held).
    pub(crate) fn finished(&self) -> bool {
        self.k >= self.targets.len()
    }

    /// How many targets have been sent: the index of the next one.
    pub(crate) fn sent(&self) -> usize {
        self.k
    }

    /// The target last sent (the first before any is sent; rest for an empty stream).
    pub(crate) fn last_sent(&self) -> [f64; N_JOINTS] {
        self.targets
            .get(self.k.saturating_sub(1))
            .or(self.targets.last())
            .copied()
            .unwrap_or(REST_POSTURE)
    }

    pub(crate) fn next(&mut self, observed: &Observed) -> Action {
        let q = self
            .targets
            .get(self.k)
            .or(self.targets.last())
            .copied()
            .unwrap_or(REST_POSTURE);
        self.k += 1;
        Action::JointPosition(observed.normalize_joint_position(&q))
    }
}
