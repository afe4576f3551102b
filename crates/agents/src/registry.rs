//! Agents by name: how the harness makes a fresh agent for every episode.

use std::sync::Arc;

use imitgym_env::AgentError;
use imitgym_sim::{IkMethod, Scene};

use crate::HarnessError;
use crate::paper::gesture::{AngleMapping, GestureConfig, LetterModels};
use crate::paper::{LETTER_TRAINING_SEED, PAPER_AGENT_SEED, PaperAgent, PaperConfig};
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

/// An agent by name: `paper` (the paper's agent, [`PaperAgent`]; `paper-n<N>-m<M>` with
/// another level-4 discretisation, a `-symbols` suffix for the paper's symbol-to-angle
/// mapping, a `-pinv` suffix for the paper's pseudo-inverse IK) or a reference agent (see
/// [`REFERENCE_AGENTS`]).
pub fn reference_agent(name: &str) -> Result<AgentSpec, HarnessError> {
    let replay_index = match name {
        "replay" => Some(0),
        _ => name
            .strip_prefix("replay-")
            .and_then(|k| k.parse::<usize>().ok())
            .filter(|k| *k >= 1)
            .map(|k| k - 1),
    };
    if let Some((gesture, ik)) = paper_config(name)? {
        return Ok(paper_agent(name, gesture, ik));
    }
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
                known: format!(
                    "paper, {}, replay-1 ... replay-5",
                    REFERENCE_AGENTS.join(", ")
                ),
            });
        }
    })
}

/// The level-4 configuration of a paper's agent name: `paper` (the paper's N = 7, M = 5), or
/// `paper-n<N>-m<M>` for another N (intervals) and M (symbols), each with a `-symbols` suffix
/// for [`AngleMapping::Symbols`], and the IK (a `-pinv` suffix, last, for the pseudo-inverse);
/// `None` for another agent.
fn paper_config(name: &str) -> Result<Option<(GestureConfig, IkMethod)>, HarnessError> {
    let (base, ik) = match name.strip_suffix("-pinv") {
        Some(b) => (b, IkMethod::PseudoInverse),
        None => (name, IkMethod::Qp),
    };
    let (base, mapping) = match base.strip_suffix("-symbols") {
        Some(b) => (b, AngleMapping::Symbols),
        None => (base, AngleMapping::StateMeans),
    };
    if base == "paper" {
        return Ok(Some((
            GestureConfig {
                mapping,
                ..GestureConfig::default()
            },
            ik,
        )));
    }
    let Some(rest) = base.strip_prefix("paper-") else {
        return Ok(None);
    };
    let bad = || HarnessError::UnknownAgent {
        name: name.to_string(),
        known: "paper, paper-n<N>-m<M> (N >= 1 intervals, M >= 2 symbols, e.g. paper-n12-m9), \
                each with -symbols for the paper's symbol-to-angle mapping and/or -pinv for \
                the paper's pseudo-inverse IK (in that order)"
            .to_string(),
    };
    let (n, m) = rest.split_once("-m").ok_or_else(bad)?;
    let n: usize = n
        .strip_prefix('n')
        .and_then(|n| n.parse().ok())
        .ok_or_else(bad)?;
    let m: usize = m.parse().map_err(|_| bad())?;
    let config = GestureConfig {
        intervals: n,
        symbols: m,
        mapping,
        ..GestureConfig::default()
    };
    config.validate().map_err(|_| bad())?;
    Ok(Some((config, ik)))
}

/// The paper's agent called `name` with level-4 configuration `gesture`: one training session
/// of the letters' models for every episode of the spec, its own seed per trial.
fn paper_agent(name: &str, gesture: GestureConfig, ik: IkMethod) -> AgentSpec {
    let letters: Arc<std::sync::OnceLock<LetterModels>> = Arc::default();
    AgentSpec::new(name, move |cx| {
        let letters = letters
            .get_or_init(|| LetterModels::trained(cx.scene, gesture, LETTER_TRAINING_SEED))
            .clone();
        let config = PaperConfig {
            gesture,
            seed: PAPER_AGENT_SEED.wrapping_add(cx.trial as u64),
            ik,
        };
        Ok(AnyAgent::Plain(Box::new(PaperAgent::new(
            cx.scene, letters, config,
        )?)))
    })
}
