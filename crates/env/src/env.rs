//! The environment: one imitation trial of the paper per episode.

use std::collections::HashMap;
use std::sync::Arc;

use imitgym_ik::{
    DampingTask, IkProblem, JointPositionLimit, PositionTask, PostureTask, QpIk, QpIkOptions,
    SiteHalfSpace, VelocityLimit,
};
use imitgym_sim::{
    Command, Hand, MjKinematics, N_BOXES, N_JOINTS, REST_POSTURE, Recorder, Scene, Simulation,
};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::EnvError;
use crate::demonstrator::{Demonstration, Demonstrator, step_toward};
use crate::events::segment;
use crate::invariant::Invariant;
use crate::layout::BoxLayout;
use crate::score::{Score, score_manipulation};
use crate::spaces::{Action, ActionMode, HAND_TARGET_HIGH, HAND_TARGET_LOW, Observation, Space};
use crate::task::{ReproductionLayout, TaskSpec};

/// Joint speed limit (rad/s) of the `hand_targets` mode's IK tick: a brisk human arm, and slow
/// enough for the tracker to follow within a control step.
pub const HAND_TARGET_MAX_JOINT_VELOCITY: f64 = 2.0;
/// Demonstration sets kept per env, by seed (resetting with a seed seen before skips the
/// demonstrator).
pub const DEMONSTRATION_CACHE: usize = 32;

/// How to make an [`Env`].
#[derive(Debug, Clone, PartialEq)]
pub struct EnvConfig {
    /// A built-in task id (`box-goal`, ...) or a path to a task TOML file.
    pub task: String,
    /// How the imitator acts.
    pub action_mode: ActionMode,
}

impl EnvConfig {
    /// The task with the default action mode (`joint_position`).
    pub fn new(task: &str) -> Self {
        EnvConfig {
            task: task.to_string(),
            action_mode: ActionMode::default(),
        }
    }
}

/// Options of one reset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ResetOptions {
    /// Overrides the task's reproduction layout.
    pub layout: Option<ReproductionLayout>,
}

/// What `reset` tells the imitator besides the first observation.
#[derive(Debug, Clone)]
pub struct Info {
    /// The task id.
    pub task: String,
    /// The seed of this episode.
    pub seed: u64,
    /// The demonstrations (shared, cheap to clone).
    pub demonstrations: Arc<Vec<Demonstration>>,
    /// Shoulder positions at rest (right, left), the reference of close-far.
    pub shoulders: [[f64; 3]; 2],
    /// Control period (s).
    pub dt: f64,
    /// Control steps in the episode.
    pub horizon: usize,
}

/// What `step` reports besides the observation and reward.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepInfo {
    /// The physics diverged (the episode is terminated).
    pub diverged: bool,
    /// The reward's terms by name; the reward is their sum.
    pub reward_terms: Vec<(&'static str, f64)>,
    /// At the end of the episode, the score of the reproduction.
    pub score: Option<Score>,
    /// At the end of a manipulation episode, the event segmentation of the reproduction.
    pub events: Vec<crate::events::Event>,
}

/// The outcome of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// The new observation.
    pub observation: Observation,
    /// The reward: 0 until the last step, then `1 − error / 100`.
    pub reward: f64,
    /// The episode ended for a reason other than time (divergence).
    pub terminated: bool,
    /// The episode reached its horizon.
    pub truncated: bool,
    /// Details.
    pub info: StepInfo,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Fresh,
    Running,
    Done,
}

struct HandIk {
    kin: MjKinematics,
    qp: QpIk,
}

/// The imitation environment.
pub struct Env {
    spec: TaskSpec,
    action_mode: ActionMode,
    scene: Scene,
    sim: Simulation,
    demonstrator: Demonstrator,
    hand_ik: Option<HandIk>,
    seed_source: ChaCha8Rng,
    cache: HashMap<u64, (Invariant, Arc<Vec<Demonstration>>, ChaCha8Rng)>,
    invariant: Option<Invariant>,
    seed: u64,
    info: Option<Info>,
    phase: Phase,
    step_count: usize,
    horizon: usize,
    q_target: [f64; N_JOINTS],
    box_start: [[f64; 2]; N_BOXES],
}

impl std::fmt::Debug for Env {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Env")
            .field("task", &self.spec.id)
            .field("mode", &self.action_mode)
            .field("phase", &self.phase)
            .finish()
    }
}

impl Env {
    /// An environment for `config.task` on the built-in scene.
    pub fn new(config: &EnvConfig) -> Result<Self, EnvError> {
        let spec = TaskSpec::load(&config.task)?;
        Self::with_spec(spec, config.action_mode, Scene::builtin()?)
    }

    /// An environment for a parsed task on a given scene.
    pub fn with_spec(
        spec: TaskSpec,
        action_mode: ActionMode,
        scene: Scene,
    ) -> Result<Self, EnvError> {
        let sim = Simulation::new(&scene);
        let demonstrator = Demonstrator::new(&scene)?;
        let hand_ik = if action_mode == ActionMode::HandTargets {
            Some(Self::make_hand_ik(&scene)?)
        } else {
            None
        };
        let horizon = (spec.horizon_s / sim.control_dt()).round() as usize;
        Ok(Env {
            spec,
            action_mode,
            sim,
            demonstrator,
            hand_ik,
            seed_source: ChaCha8Rng::seed_from_u64(0),
            cache: HashMap::new(),
            invariant: None,
            seed: 0,
            info: None,
            phase: Phase::Fresh,
            step_count: 0,
            horizon,
            q_target: REST_POSTURE,
            box_start: [[0.0; 2]; N_BOXES],
            scene,
        })
    }

    fn make_hand_ik(scene: &Scene) -> Result<HandIk, EnvError> {
        let mut kin = MjKinematics::both_arms_and_trunk(scene)?;
        let rest = kin.chain_q(&REST_POSTURE);
        let dof = rest.len();
        let table = scene.layout().table_height;
        let problem = IkProblem {
            positions: vec![PositionTask::new(0), PositionTask::new(1)],
            posture: Some(PostureTask::new(rest)),
            damping: Some(DampingTask::default()),
            joint_limits: Some(JointPositionLimit::default()),
            velocity_limits: Some(VelocityLimit::uniform(dof, HAND_TARGET_MAX_JOINT_VELOCITY)),
            half_spaces: vec![
                SiteHalfSpace::above(0, table),
                SiteHalfSpace::above(1, table),
            ],
            ..IkProblem::default()
        };
        let qp = QpIk::new(&mut kin, problem, QpIkOptions::default())?;
        Ok(HandIk { kin, qp })
    }

    /// The task.
    pub fn spec(&self) -> &TaskSpec {
        &self.spec
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The action mode.
    pub fn action_mode(&self) -> ActionMode {
        self.action_mode
    }

    /// The action space.
    pub fn action_space(&self) -> Space {
        self.action_mode.space()
    }

    /// The observation space.
    pub fn observation_space(&self) -> Space {
        Observation::space()
    }

    /// Control steps per episode.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Control period (s).
    pub fn dt(&self) -> f64 {
        self.sim.control_dt()
    }

    /// The true invariant of the current episode. This is the answer: for oracles, tests and
    /// reports, not for agents under evaluation.
    pub fn ground_truth(&self) -> Option<Invariant> {
        self.invariant
    }

    /// The simulation (read-only), e.g. for rendering a copy of the state.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The simulation, mutable: for rendering (which reads the state) only.
    pub fn simulation_mut(&mut self) -> &mut Simulation {
        &mut self.sim
    }

    /// Starts an episode: runs (or reuses) the five demonstrations of `seed`, then sets up the
    /// reproduction scene. With `seed = None`, the next seed of the env's own sequence.
    pub fn reset(
        &mut self,
        seed: Option<u64>,
        options: ResetOptions,
    ) -> Result<(Observation, Info), EnvError> {
        let seed = seed.unwrap_or_else(|| self.seed_source.random());
        let (invariant, demos, mut rng) = match self.cache.get(&seed) {
            // The RNG is kept as the demonstrator left it, so that what follows is the same.
            Some((inv, demos, rng)) => (*inv, Arc::clone(demos), rng.clone()),
            None => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let invariant = Invariant::draw(self.spec.strategy, &mut rng);
                let demos = match invariant {
                    Invariant::Letter(letter) => Demonstrator::demonstrate_gesture(
                        &mut self.sim,
                        letter,
                        self.spec.demonstrations,
                        &mut rng,
                    )?,
                    _ => self.demonstrator.demonstrate(
                        &mut self.sim,
                        &invariant,
                        self.spec.demonstrations,
                        self.spec.layout.jitter_m,
                        &mut rng,
                    )?,
                };
                let demos = Arc::new(demos);
                if self.cache.len() >= DEMONSTRATION_CACHE {
                    self.cache.clear();
                }
                self.cache
                    .insert(seed, (invariant, Arc::clone(&demos), rng.clone()));
                (invariant, demos, rng)
            }
        };
        let layout_mode = options.layout.unwrap_or(self.spec.layout.reproduction);
        let first = &demos[0].layout;
        let layout = match layout_mode {
            ReproductionLayout::Same => first.clone(),
            ReproductionLayout::Jittered => first.rejittered(&mut rng, self.spec.layout.jitter_m),
            ReproductionLayout::Shuffled => {
                BoxLayout::shuffled(&mut rng, self.spec.layout.jitter_m)
            }
        };
        self.sim.reset();
        layout.apply(&mut self.sim)?;
        self.sim.start_recording(Recorder::new());
        self.box_start = std::array::from_fn(|b| {
            let p = self.sim.box_pose(b).map(|p| p.pos).unwrap_or([0.0; 3]);
            [p[0], p[1]]
        });
        self.invariant = Some(invariant);
        self.seed = seed;
        self.phase = Phase::Running;
        self.step_count = 0;
        self.q_target = REST_POSTURE;
        let info = Info {
            task: self.spec.id.clone(),
            seed,
            demonstrations: demos,
            shoulders: self.demonstrator.shoulders(),
            dt: self.sim.control_dt(),
            horizon: self.horizon,
        };
        self.info = Some(info.clone());
        Ok((self.observe(), info))
    }

    /// The current observation.
    pub fn observe(&self) -> Observation {
        let sim = &self.sim;
        Observation {
            time: self.step_count as f64 * sim.control_dt(),
            joint_pos: sim.joint_positions(),
            joint_vel: sim.joint_velocities(),
            hand_pos: [
                sim.hand_position(Hand::Right),
                sim.hand_position(Hand::Left),
            ],
            box_pose: std::array::from_fn(|b| {
                let p = sim.box_pose(b).expect("three boxes");
                [
                    p.pos[0], p.pos[1], p.pos[2], p.quat[0], p.quat[1], p.quat[2], p.quat[3],
                ]
            }),
            box_vel: std::array::from_fn(|b| sim.box_velocity(b).expect("three boxes")),
        }
    }

    /// Maps a `joint_position` action in [−1, 1] to joint angles (values outside are clipped).
    pub fn denormalize_joint_position(&self, a: &[f64]) -> [f64; N_JOINTS] {
        let joints = &self.scene.layout().joints;
        std::array::from_fn(|i| {
            let [lo, hi] = joints[i].range;
            lo + (a[i].clamp(-1.0, 1.0) + 1.0) * 0.5 * (hi - lo)
        })
    }

    /// The inverse of [`Env::denormalize_joint_position`].
    pub fn normalize_joint_position(&self, q: &[f64; N_JOINTS]) -> Vec<f64> {
        let joints = &self.scene.layout().joints;
        (0..N_JOINTS)
            .map(|i| {
                let [lo, hi] = joints[i].range;
                (2.0 * (q[i] - lo) / (hi - lo) - 1.0).clamp(-1.0, 1.0)
            })
            .collect()
    }

    /// Advances one control step (10 ms).
    pub fn step(&mut self, action: &Action) -> Result<Step, EnvError> {
        match self.phase {
            Phase::Fresh => {
                return Err(EnvError::NotRunning {
                    when: "before reset",
                });
            }
            Phase::Done => {
                return Err(EnvError::NotRunning {
                    when: "after the episode ended",
                });
            }
            Phase::Running => {}
        }
        if action.mode() != self.action_mode {
            return Err(EnvError::Action {
                reason: format!(
                    "a {} action sent to an env in {} mode",
                    action.mode().name(),
                    self.action_mode.name()
                ),
            });
        }
        let flat: Vec<f64> = match action {
            Action::JointPosition(v) | Action::JointTorque(v) => v.clone(),
            Action::HandTargets(h) => h.iter().flatten().copied().collect(),
        };
        let want = self.action_mode.space().shape[0];
        if flat.len() != want {
            return Err(EnvError::Action {
                reason: format!(
                    "{} action has length {}, expected {want}",
                    self.action_mode.name(),
                    flat.len()
                ),
            });
        }
        if let Some(i) = flat.iter().position(|v| !v.is_finite()) {
            return Err(EnvError::Action {
                reason: format!("action[{i}] is {}", flat[i]),
            });
        }
        let outcome = match action {
            Action::JointPosition(a) => {
                let target = self.denormalize_joint_position(a);
                let out = step_toward(&mut self.sim, &self.q_target, &target)?;
                self.q_target = target;
                out
            }
            Action::JointTorque(a) => {
                let joints = &self.scene.layout().joints;
                let tau: Vec<f64> = a
                    .iter()
                    .zip(joints)
                    .map(|(v, j)| v.clamp(-1.0, 1.0) * j.torque_limit)
                    .collect();
                self.sim.step(Command::Torque(&tau))?
            }
            Action::HandTargets(targets) => {
                let ik = self.hand_ik.as_mut().expect("made with the mode");
                let q_now = self.q_target;
                let chain_q = ik.kin.chain_q(&q_now);
                ik.kin.set_base_configuration(&q_now)?;
                let t: Vec<Vector3<f64>> = targets
                    .iter()
                    .map(|p| {
                        Vector3::from(std::array::from_fn::<f64, 3, _>(|k| {
                            p[k].clamp(HAND_TARGET_LOW[k], HAND_TARGET_HIGH[k])
                        }))
                    })
                    .collect();
                let tick = ik
                    .qp
                    .step(&mut ik.kin, &chain_q, &t, self.sim.control_dt())?;
                let next: Vec<f64> = chain_q.iter().zip(&tick.dq).map(|(q, d)| q + d).collect();
                let mut target = self.q_target;
                ik.kin.write_chain_q(&next, &mut target);
                let out = step_toward(&mut self.sim, &self.q_target, &target)?;
                self.q_target = target;
                out
            }
        };
        self.step_count += 1;
        let diverged = outcome.diverged.is_some();
        let truncated = !diverged && self.step_count >= self.horizon;
        let mut info = StepInfo {
            diverged,
            ..StepInfo::default()
        };
        let mut reward = 0.0;
        if diverged || truncated {
            self.phase = Phase::Done;
            let (score, events) = self.score_episode()?;
            info.events = events;
            reward = score.reward();
            info.reward_terms.push(("invariant", reward));
            info.score = Some(score);
        } else {
            info.reward_terms.push(("invariant", 0.0));
        }
        Ok(Step {
            observation: self.observe(),
            reward,
            terminated: diverged,
            truncated,
            info,
        })
    }

    fn score_episode(&mut self) -> Result<(Score, Vec<crate::events::Event>), EnvError> {
        let rec = self.sim.finish_recording().expect("recording since reset");
        let invariant = self.invariant.expect("set at reset");
        let events = segment(&rec, &self.demonstrator.shoulders());
        let disp: [[f64; 2]; N_BOXES] = std::array::from_fn(|b| {
            let p = self.sim.box_pose(b).map(|p| p.pos).unwrap_or([0.0; 3]);
            [p[0] - self.box_start[b][0], p[1] - self.box_start[b][1]]
        });
        if let Invariant::Letter(_) = invariant {
            // Level 4: the shape of the four recorded joints against the demonstrations', with
            // amplitude and speed free (see `gesture::gesture_error_percent`).
            let info = self.info.as_ref().expect("set at reset");
            let demos: Vec<_> = info
                .demonstrations
                .iter()
                .filter_map(|d| d.gesture.as_ref().map(|g| g.joints.view()))
                .collect();
            let imitation = rec
                .joint_pos
                .select(ndarray::Axis(1), &crate::gesture::GESTURE_JOINT_INDICES);
            let e = crate::gesture::gesture_error_percent(&demos, imitation.view());
            return Ok((Score::from_terms(vec![("shape", e / 100.0)]), events));
        }
        Ok((score_manipulation(&invariant, &events, &disp), events))
    }
}
