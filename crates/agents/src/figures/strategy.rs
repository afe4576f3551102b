//! The data of the paper's Fig. 7: one episode's event counters over its five demonstrations
//! and the distribution of probability over the strategies that could account for them, as
//! the paper's agent computed it (eq. 5–8) from what it observed.

use imitgym_env::{Agent, Env, EnvConfig, EventCounts, ResetOptions, StrategyKind};
use serde::Serialize;

use crate::paper::gesture::LetterModels;
use crate::paper::{LETTER_TRAINING_SEED, PaperAgent, PaperConfig};

/// Fig. 7 of one episode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrategyFigure {
    /// The task.
    pub task: String,
    /// The episode's seed.
    pub seed: u64,
    /// h(i): hits of each box over the five demonstrations.
    pub hits: Vec<usize>,
    /// d(i): hits in each compass direction (N, NE, ..., NW).
    pub directions: Vec<usize>,
    /// a(i): hits with the right and the left hand.
    pub arms: Vec<usize>,
    /// c(i): hits with the closer and the farther hand.
    pub close_far: Vec<usize>,
    /// P(s) per strategy, as the paper's agent computed it.
    pub probabilities: Vec<(StrategyKind, f64)>,
    /// The strategy it discovered.
    pub discovered: Option<StrategyKind>,
    /// The episode's hidden strategy (ground truth: shown in the caption, never to the agent).
    pub truth: StrategyKind,
}

/// Runs the paper's agent's observation process on the demonstrations of `task` at `seed`.
///
/// # Errors
/// An unknown task, a demonstrator failure, or the agent's error.
pub fn strategy_figure(task: &str, seed: u64) -> Result<StrategyFigure, imitgym_env::AgentError> {
    let mut env = Env::new(&EnvConfig::new(task))?;
    let (first, observed) = env.reset(Some(seed), ResetOptions::default())?;
    let config = PaperConfig::default();
    let letters = LetterModels::trained(env.scene(), config.gesture, LETTER_TRAINING_SEED);
    let mut agent = PaperAgent::new(env.scene(), letters, config)?;
    agent.observe(&observed, &first)?;
    let discovery = agent.report().ok_or("the paper's agent reported nothing")?;
    let probabilities = discovery
        .probabilities
        .ok_or("the paper's agent reported no probabilities")?;
    let counts = EventCounts::of(
        observed
            .demonstrations
            .iter()
            .flat_map(|d| d.events().iter()),
    );
    let truth = env
        .ground_truth()
        .ok_or("the env has no ground truth after a reset")?
        .strategy();
    Ok(StrategyFigure {
        task: task.to_string(),
        seed,
        hits: counts.hits.to_vec(),
        directions: counts.directions.to_vec(),
        arms: counts.arms.to_vec(),
        close_far: counts.close_far.to_vec(),
        probabilities: StrategyKind::ALL
            .into_iter()
            .map(|k| (k, probabilities.get(k)))
            .collect(),
        discovered: discovery.strategy,
        truth,
    })
}
