//! Agents by name: how the harness makes a fresh agent for every episode.

use std::sync::Arc;

use imitgym_env::AgentError;
use imitgym_sim::Scene;

use crate::HarnessError;
use crate::reference::{DoNothingAgent, ModalCopyAgent, OracleAgent, RandomAgent, ReplayAgent};
use crate::runner::AnyAgent;

/// What a factory may know when it makes an agent for an episode: the robot's own scene (its
/// body and the table, for kinematics) and the trial's number. Not the episode's seed, task or
/// anything else of its truth.
#[derive(Debug, Clone, Copy)]
pub struct AgentContext<'a> {
    /// The scene the episode runs in.
    pub scene: &'a Scene,
    /// The trial (0-based), e.g. to seed an agent's own random choices.
    pub trial: usize,
}

/// Makes a fresh agent for each episode.
pub type AgentFactory =
    Arc<dyn Fn(&AgentContext<'_>) -> Result<AnyAgent, AgentError> + Send + Sync>;

/// A named agent for the harness.
#[derive(Clone)]
pub struct AgentSpec {
    /// The name it is reported under.
    pub name: String,
    /// Makes it.
    pub factory: AgentFactory,
}

impl std::fmt::Debug for AgentSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AgentSpec")
            .field("name", &self.name)
            .finish()
    }
}

impl AgentSpec {
    /// An agent called `name`, made by `factory`.
    pub fn new(
        name: &str,
        factory: impl Fn(&AgentContext<'_>) -> Result<AnyAgent, AgentError> + Send + Sync + 'static,
    ) -> Self {
        AgentSpec {
            name: name.to_string(),
            factory: Arc::new(factory),
        }
    }
}

/// The reference agents' names, as the reports use them. `replay` replays demonstration 1;
/// `replay-2` ... `replay-5` are also known to [`reference_agent`].
pub const REFERENCE_AGENTS: [&str; 5] = ["oracle", "replay", "modal-copy", "random", "do-nothing"];

/// The seed of [`RandomAgent`] in trial `k` is this plus `k`: the agent's own, unrelated to the
/// episode's seed.
pub const RANDOM_AGENT_SEED: u64 = 0x05EE_D0FA_6E47;

/// A reference agent by name (see [`REFERENCE_AGENTS`]).
pub fn reference_agent(name: &str) -> Result<AgentSpec, HarnessError> {
    let replay_index = match name {
        "replay" => Some(0),
        _ => name
            .strip_prefix("replay-")
            .and_then(|k| k.parse::<usize>().ok())
            .filter(|k| *k >= 1)
            .map(|k| k - 1),
    };
    if let Some(k) = replay_index {
        return Ok(AgentSpec::new(name, move |_| {
            Ok(AnyAgent::Plain(Box::new(ReplayAgent::new(k))))
        }));
    }
    Ok(match name {
        "oracle" => AgentSpec::new(name, |cx| {
            Ok(AnyAgent::Privileged(Box::new(OracleAgent::new(cx.scene)?)))
        }),
        "modal-copy" => AgentSpec::new(name, |cx| {
            Ok(AnyAgent::Plain(Box::new(ModalCopyAgent::new(cx.scene)?)))
        }),
        "random" => AgentSpec::new(name, |cx| {
            Ok(AnyAgent::Plain(Box::new(RandomAgent::new(
                RANDOM_AGENT_SEED.wrapping_add(cx.trial as u64),
            ))))
        }),
        "do-nothing" => AgentSpec::new(name, |_| {
            Ok(AnyAgent::Plain(Box::new(DoNothingAgent::default())))
        }),
        _ => {
            return Err(HarnessError::UnknownAgent {
                name: name.to_string(),
                known: format!("{}, replay-1 ... replay-5", REFERENCE_AGENTS.join(", ")),
            });
        }
    })
}
