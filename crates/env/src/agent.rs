//! The `Agent` trait, an episode runner, and reference agents: an oracle that knows the
//! invariant (an upper bound), one that does nothing, and one that replays a demonstration.

use imitgym_sim::{N_BOXES, N_JOINTS, REST_POSTURE, Simulation};

use crate::demonstrator::{Demonstrator, Tracking, candidate_pushes};
use crate::invariant::Invariant;
use crate::score::Score;
use crate::spaces::{Action, Observation};
use crate::{Env, EnvError, Info, ResetOptions};

/// An imitator: watches the demonstrations, then acts at every control step.
pub trait Agent {
    /// Called once per episode, after reset, with the demonstrations.
    fn observe(&mut self, env: &Env, info: &Info, first: &Observation) -> Result<(), EnvError>;
    /// The action for this observation.
    fn act(&mut self, env: &Env, observation: &Observation) -> Result<Action, EnvError>;
}

/// The result of one episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeResult {
    /// The episode's seed.
    pub seed: u64,
    /// The final score.
    pub score: Score,
    /// Control steps taken.
    pub steps: usize,
    /// Whether the physics diverged.
    pub diverged: bool,
    /// Sum of rewards.
    pub total_reward: f64,
    /// The event segmentation of the reproduction (manipulation tasks).
    pub events: Vec<crate::events::Event>,
}

/// Resets `env` with `seed` and runs `agent` until the episode ends.
pub fn run_episode(
    env: &mut Env,
    agent: &mut dyn Agent,
    seed: u64,
    options: ResetOptions,
) -> Result<EpisodeResult, EnvError> {
    let (obs, info) = env.reset(Some(seed), options)?;
    agent.observe(env, &info, &obs)?;
    run_to_end(env, agent, seed, obs)
}

/// Runs an episode that has just been reset (and observed) to its end.
pub fn run_to_end(
    env: &mut Env,
    agent: &mut dyn Agent,
    seed: u64,
    first: Observation,
) -> Result<EpisodeResult, EnvError> {
    let mut obs = first;
    let mut steps = 0;
    let mut total_reward = 0.0;
    loop {
        let action = agent.act(env, &obs)?;
        let step = env.step(&action)?;
        steps += 1;
        total_reward += step.reward;
        obs = step.observation;
        if step.terminated || step.truncated {
            let score = step.info.score.expect("the last step is scored");
            let events = step.info.events;
            return Ok(EpisodeResult {
                seed,
                score,
                steps,
                diverged: step.info.diverged,
                total_reward,
                events,
            });
        }
    }
}

/// Holds the rest posture: the floor of every task.
#[derive(Debug, Default)]
pub struct DoNothingAgent {
    hold: Vec<f64>,
}

impl Agent for DoNothingAgent {
    fn observe(&mut self, env: &Env, _: &Info, _: &Observation) -> Result<(), EnvError> {
        self.hold = env.normalize_joint_position(&REST_POSTURE);
        Ok(())
    }

    fn act(&mut self, _: &Env, _: &Observation) -> Result<Action, EnvError> {
        Ok(Action::JointPosition(self.hold.clone()))
    }
}

/// Replays the joint trajectory of one demonstration (by default the first), sample by sample:
/// the naive imitator that copies the whole demonstration instead of its invariant.
#[derive(Debug, Default)]
pub struct ReplayAgent {
    /// Which demonstration to replay.
    pub demonstration: usize,
    frames: Vec<[f64; N_JOINTS]>,
    k: usize,
}

impl Agent for ReplayAgent {
    fn observe(&mut self, _: &Env, info: &Info, _: &Observation) -> Result<(), EnvError> {
        let d = info
            .demonstrations
            .get(self.demonstration)
            .ok_or_else(|| EnvError::Option {
                name: "demonstration".into(),
                reason: format!("{} of {}", self.demonstration, info.demonstrations.len()),
            })?;
        let q = &d.recording.joint_pos;
        self.frames = (0..q.nrows())
            .map(|t| std::array::from_fn(|j| q[[t, j]]))
            .collect();
        self.k = 1; // sample 0 is the start, at t = 0; the first action aims at t = 10 ms
        Ok(())
    }

    fn act(&mut self, env: &Env, _: &Observation) -> Result<Action, EnvError> {
        let q = self
            .frames
            .get(self.k)
            .or(self.frames.last())
            .copied()
            .unwrap_or(REST_POSTURE);
        self.k += 1;
        Ok(Action::JointPosition(env.normalize_joint_position(&q)))
    }
}

/// Knows the invariant (from [`Env::ground_truth`]) and performs it in the reproduction scene
/// with the demonstrator's own motions: the ceiling of every manipulation task.
pub struct OracleAgent {
    demonstrator: Demonstrator,
    scratch: Simulation,
    targets: Vec<[f64; N_JOINTS]>,
    k: usize,
}

impl std::fmt::Debug for OracleAgent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OracleAgent")
            .field("targets", &self.targets.len())
            .finish()
    }
}

impl OracleAgent {
    /// An oracle for `env`'s scene.
    pub fn new(env: &Env) -> Result<Self, EnvError> {
        Ok(OracleAgent {
            demonstrator: Demonstrator::new(env.scene())?,
            scratch: Simulation::new(env.scene()),
            targets: Vec::new(),
            k: 0,
        })
    }
}

impl Agent for OracleAgent {
    /// Rehearses the invariant on a copy of the reproduction scene (the same state, bit for
    /// bit), with the demonstrator's verified pushes sent as joint targets, exactly as it will
    /// act; then replays those targets.
    fn observe(&mut self, env: &Env, info: &Info, _: &Observation) -> Result<(), EnvError> {
        let invariant = env.ground_truth().ok_or(EnvError::NotRunning {
            when: "before reset",
        })?;
        self.k = 0;
        if let Invariant::Letter(letter) = invariant {
            // The letter at the demonstrations' mean amplitude and speed (a generalisation over
            // them, as the paper's Fig. 9), unwarped and noise-free, from rest.
            let vars: Vec<_> = info
                .demonstrations
                .iter()
                .filter_map(|d| d.gesture.as_ref().map(|g| g.variation))
                .collect();
            let mut v = crate::gesture::GestureVariation::NOMINAL;
            if !vars.is_empty() {
                let n = vars.len() as f64;
                v.amplitude = vars.iter().map(|x| x.amplitude).sum::<f64>() / n;
                v.speed = vars.iter().map(|x| x.speed).sum::<f64>() / n;
            }
            let traj = crate::gesture::plan_gesture(env.scene(), letter, &v, &REST_POSTURE)?;
            let steps = (traj.duration() / env.dt()).ceil() as usize;
            self.targets = (1..=steps)
                .map(|k| traj.sample(k as f64 * env.dt()).0)
                .collect();
            return Ok(());
        }
        self.scratch.set_state(&env.simulation().state())?;
        let shoulders = info.shoulders;
        let n = if matches!(invariant, Invariant::Sequence(_)) {
            N_BOXES
        } else {
            1
        };
        let mut choose = |k: usize, boxes: &[[f64; 3]; N_BOXES]| {
            candidate_pushes(&invariant, k, boxes, &shoulders)
        };
        let (_, targets) = self
            .demonstrator
            .execute_pushes(&mut self.scratch, n, &mut choose, Tracking::Hold)?
            .ok_or_else(|| EnvError::Demonstrator {
                what: format!("the oracle's {invariant:?}"),
                reason: "no clear, reachable push in this layout".into(),
            })?;
        self.targets = targets;
        self.k = 0;
        Ok(())
    }

    fn act(&mut self, env: &Env, _: &Observation) -> Result<Action, EnvError> {
        // After the plan, hold its last target (a return to rest would be one more motion).
        let q = self
            .targets
            .get(self.k)
            .or(self.targets.last())
            .copied()
            .unwrap_or(REST_POSTURE);
        self.k += 1;
        Ok(Action::JointPosition(env.normalize_joint_position(&q)))
    }
}
