//! Agents by name: how the harness makes a fresh agent for every episode.

use std::sync::Arc;

use imitgym_env::AgentError;
use imitgym_sim::{IkMethod, Scene};

use crate::HarnessError;
use crate::paper::discretise::{PAPER_INTERVALS, PAPER_SYMBOLS};
use crate::paper::gesture::{AngleMapping, GestureConfig, LetterModels, TimeAlignment};
use crate::paper::{LETTER_TRAINING_SEED, PAPER_AGENT_SEED, PaperAgent, PaperConfig};
use crate::reference::{DoNothingAgent, ModalCopyAgent, OracleAgent, RandomAgent, ReplayAgent};
use crate::runner::AnyAgent;

/// What a factory may know when it makes an agent for an episode: the robot's own scene (its
/// body and the table, for kinematics) and the trial's number. Not the episode's seed, task or
/// anything else of its truth; but the trial's number and a known benchmark seed give the
/// episode's seed ([`crate::episode_seed`]), so a benchmark of an agent one does not trust is
/// run with a seed drawn out of its sight (the README's fairness paragraph).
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

/// The paper's agent with the best level-4 reproduction found: the letters recognised by the
/// paper's N = 7, M = 5 models, and reproduced from models of N = 20 intervals and M = 13
/// symbols trained on the training session aligned in time ([`TimeAlignment::Barycentre`]).
/// Chosen by the sweep over gesture-letters seeds 0.. (50 trials, `imitgym bench agents
/// --tasks gesture-letters --trials 50 --seed 0`; the table is in the crate README): aligned,
/// the error falls with N until about N = 20 (1.6 %) and stays there to N = 40; without the
/// alignment no N, M went below 2.2 %. `tests/benchmark.rs` checks it at most 2 % on the
/// gestures and in Table 1's level 4.
pub const BEST_PAPER_AGENT: &str = "paper-aligned-n20-m13";

/// The seed of [`RandomAgent`] in trial `k` is this plus `k`: the agent's own, unrelated to the
/// episode's seed.
pub const RANDOM_AGENT_SEED: u64 = 0x05EE_D0FA_6E47;

/// An agent by name: `paper` (the paper's agent, [`PaperAgent`]; `paper-n<N>-m<M>` with
/// another level-4 discretisation, `paper-aligned[-n<N>-m<M>]` reproducing the letters from
/// time-aligned models ([`BEST_PAPER_AGENT`] the best found), a `-symbols` suffix for the
/// paper's symbol-to-angle mapping, a `-pinv` suffix for the paper's pseudo-inverse IK) or a
/// reference agent (see [`REFERENCE_AGENTS`]).
pub fn reference_agent(name: &str) -> Result<AgentSpec, HarnessError> {
    let replay_index = match name {
        "replay" => Some(0),
        _ => name
            .strip_prefix("replay-")
            .and_then(|k| k.parse::<usize>().ok())
            .filter(|k| *k >= 1)
            .map(|k| k - 1),
    };
    if let Some(config) = paper_config(name)? {
        return Ok(paper_agent(name, config));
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

/// The configuration of a paper's agent name, `paper[-aligned][-n<N>-m<M>][-symbols][-pinv]`
/// (`None` for another agent):
/// - `-n<N>-m<M>`: another level-4 discretisation, N intervals and M symbols (the paper's
///   N = 7, M = 5 without it);
/// - `-aligned`: the recognised letter is reproduced from models trained on the training
///   session aligned in time ([`TimeAlignment::Barycentre`]); the N, M and mapping of the name
///   are then the reproducing models', and the letters are recognised by the paper's
///   N = 7, M = 5 models;
/// - `-symbols`: the paper's symbol-to-angle mapping ([`AngleMapping::Symbols`]);
/// - `-pinv`: the paper's pseudo-inverse IK.
fn paper_config(name: &str) -> Result<Option<PaperConfig>, HarnessError> {
    let (base, ik) = match name.strip_suffix("-pinv") {
        Some(b) => (b, IkMethod::PseudoInverse),
        None => (name, IkMethod::Qp),
    };
    let (base, mapping) = match base.strip_suffix("-symbols") {
        Some(b) => (b, AngleMapping::Symbols),
        None => (base, AngleMapping::StateMeans),
    };
    let (rest, aligned) = match base.strip_prefix("paper-aligned") {
        Some(rest) => (rest, true),
        None => match base.strip_prefix("paper") {
            Some(rest) => (rest, false),
            None => return Ok(None),
        },
    };
    let bad = || HarnessError::UnknownAgent {
        name: name.to_string(),
        known: "paper, paper-n<N>-m<M> (N >= 1 intervals, M >= 2 symbols, e.g. paper-n12-m9), \
                paper-aligned or paper-aligned-n<N>-m<M> (reproduced from time-aligned models \
                of that N, M), each with -symbols for the paper's symbol-to-angle mapping \
                and/or -pinv for the paper's pseudo-inverse IK (in that order)"
            .to_string(),
    };
    let (intervals, symbols) = if rest.is_empty() {
        (PAPER_INTERVALS, PAPER_SYMBOLS)
    } else {
        let rest = rest.strip_prefix("-n").ok_or_else(bad)?;
        let (n, m) = rest.split_once("-m").ok_or_else(bad)?;
        (n.parse().map_err(|_| bad())?, m.parse().map_err(|_| bad())?)
    };
    let config = GestureConfig {
        intervals,
        symbols,
        mapping,
        alignment: if aligned {
            TimeAlignment::Barycentre
        } else {
            TimeAlignment::Intervals
        },
        ..GestureConfig::default()
    };
    config.validate().map_err(|_| bad())?;
    let (gesture, reproduction) = if aligned {
        (GestureConfig::default(), Some(config))
    } else {
        (config, None)
    };
    Ok(Some(PaperConfig {
        gesture,
        reproduction,
        ik,
        ..PaperConfig::default()
    }))
}

/// The paper's agent called `name` with configuration `config`: one training session of the
/// letters' models for every episode of the spec, its own seed per trial.
fn paper_agent(name: &str, config: PaperConfig) -> AgentSpec {
    let letters: Arc<std::sync::OnceLock<LetterModels>> = Arc::default();
    AgentSpec::new(name, move |cx| {
        let letters = letters
            .get_or_init(|| {
                // The training session's performer is the demonstrator, the DB humanoid, whatever
                // robot reproduces.
                let performer = if cx.scene.layout().is_db_humanoid() {
                    cx.scene.clone()
                } else {
                    imitgym_sim::Scene::builtin().unwrap_or_else(|_| cx.scene.clone())
                };
                LetterModels::trained_for(
                    &performer,
                    config.gesture,
                    config.reproduction.unwrap_or(config.gesture),
                    LETTER_TRAINING_SEED,
                )
            })
            .clone();
        let config = PaperConfig {
            seed: PAPER_AGENT_SEED.wrapping_add(cx.trial as u64),
            ..config
        };
        Ok(AnyAgent::Plain(Box::new(PaperAgent::new(
            cx.scene, letters, config,
        )?)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_names_set_recognition_and_reproduction() {
        let plain = paper_config("paper").unwrap().unwrap();
        assert_eq!(plain.gesture, GestureConfig::default());
        assert_eq!(plain.reproduction, None);
        assert_eq!(plain.ik, IkMethod::Qp);

        let finer = paper_config("paper-n12-m9-pinv").unwrap().unwrap();
        assert_eq!((finer.gesture.intervals, finer.gesture.symbols), (12, 9));
        assert_eq!(finer.gesture.alignment, TimeAlignment::Intervals);
        assert_eq!(finer.reproduction, None);
        assert_eq!(finer.ik, IkMethod::PseudoInverse);

        // Aligned: recognised by the paper's models, reproduced from the named ones.
        let best = paper_config(BEST_PAPER_AGENT).unwrap().unwrap();
        assert_eq!(best.gesture, GestureConfig::default());
        let r = best.reproduction.unwrap();
        assert_eq!((r.intervals, r.symbols), (20, 13));
        assert_eq!(r.alignment, TimeAlignment::Barycentre);
        assert_eq!(r.mapping, AngleMapping::StateMeans);
        let aligned = paper_config("paper-aligned-symbols").unwrap().unwrap();
        let r = aligned.reproduction.unwrap();
        assert_eq!((r.intervals, r.symbols), (PAPER_INTERVALS, PAPER_SYMBOLS));
        assert_eq!(r.mapping, AngleMapping::Symbols);

        assert!(paper_config("oracle").unwrap().is_none());
        for bad in [
            "paper-aligned-n0-m5",
            "paper-n7",
            "paper-alignedx",
            "paper-n7-m1",
        ] {
            let e = paper_config(bad).err().unwrap();
            assert!(e.to_string().contains(bad), "{bad}: {e}");
        }
    }
}
