//! The environment: one imitation trial of the paper per episode.

use std::sync::Arc;
use std::time::Instant;

use imitgym_sim::{Command, JointValues, N_BOXES, Recorder, Recording, Scene, Simulation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::EnvError;
use crate::cache::{CacheSetting, CacheStats, DemonstrationCache, DemonstrationSource, Lookup};
use crate::demonstrator::{Demonstrator, DemonstratorProfile, step_toward};
use crate::events::{Event, segment};
use crate::hand_ik::HandTargetIk;
use crate::imitator::{ImitatorBody, ImitatorSetting};
use crate::invariant::Invariant;
use crate::layout::BoxLayout;
use crate::observed::{
    DemonstrationTruth, EpisodeKind, GroundTruth, ImitatorView, Observed, ObservedDemonstration,
    denormalize_joint_position, normalize_joint_position,
};
use crate::relocation::{
    DEMONSTRATION_ATTEMPTS, RESERVED_LAYOUT_ATTEMPTS, relocated_layout, reserved_layout,
};
use crate::score::{Score, score_manipulation};
use crate::spaces::{Action, ActionMode, BoxSpace, DictSpace, HandTargetBox, Observation};
use crate::task::{ReproductionLayout, TaskSpec};
use crate::vec_env::sub_seed;

/// Demonstration sets kept in memory per env, by seed, when it has no on-disk cache
/// (resetting with a seed seen before skips the demonstrator); the oldest goes first.
pub const DEMONSTRATION_CACHE: usize = 32;

/// Demonstration sets kept in memory per env that are also on disk (read from it, or written
/// to it), since the on-disk cache serves them again in a few milliseconds: the last two (the
/// same seed again costs nothing), so that a run over many seeds does not keep 32 sets alive
/// (the three-box tasks' are 5.5 MB each: 176 MB an env), and the oldest set, dropped before
/// the next is read, leaves its memory to it. A set the disk could not take (a read-only or
/// full directory) stays within [`DEMONSTRATION_CACHE`].
pub const DEMONSTRATION_CACHE_WITH_DISK: usize = 2;
// At least one: the set just read or made is kept.
const _: () = assert!(DEMONSTRATION_CACHE_WITH_DISK >= 1 && DEMONSTRATION_CACHE >= 1);

/// How to make an [`Env`].
#[derive(Debug, Clone, PartialEq)]
pub struct EnvConfig {
    /// A built-in task id (`box-goal`, ...) or a path to a task TOML file.
    pub task: String,
    /// How the imitator acts.
    pub action_mode: ActionMode,
    /// Where demonstrations are kept between processes ([`crate::cache`]; `IMITGYM_CACHE` or
    /// the platform's cache directory by default; only for the built-in scene).
    pub cache: CacheSetting,
    /// The robot that reproduces: the DB humanoid by default, or a URDF robot.
    pub imitator: ImitatorSetting,
}

impl EnvConfig {
    /// The task with the default action mode (`joint_position`) and the default cache.
    pub fn new(task: &str) -> Self {
        EnvConfig {
            task: task.to_string(),
            action_mode: ActionMode::default(),
            cache: CacheSetting::default(),
            imitator: ImitatorSetting::default(),
        }
    }

    /// This configuration with another imitator.
    pub fn with_imitator(mut self, imitator: ImitatorSetting) -> Self {
        self.imitator = imitator;
        self
    }

    /// This configuration with another cache setting.
    pub fn with_cache(mut self, cache: CacheSetting) -> Self {
        self.cache = cache;
        self
    }
}

/// Options of one reset.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ResetOptions {
    /// Overrides the task's reproduction layout.
    pub layout: Option<ReproductionLayout>,
}

/// The reproduction's own dataset D′, handed back at the end of the episode: its recording
/// (boxes at 60 Hz, joints, hands and contacts at 100 Hz, with derivatives) and its event
/// segmentation, as the demonstrations were recorded, so that an agent or a harness can compute
/// the paper's metric J on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Reproduction {
    /// What the recorder saw from the reset to the last step.
    pub recording: Recording,
    /// Its event segmentation.
    pub events: Vec<Event>,
}

impl serde::Serialize for Reproduction {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        struct Rec<'a>(&'a Recording);
        impl serde::Serialize for Rec<'_> {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                crate::observed::serialize_recording(self.0, s)
            }
        }
        let mut s = serializer.serialize_struct("Reproduction", 2)?;
        s.serialize_field("recording", &Rec(&self.recording))?;
        s.serialize_field("events", &self.events)?;
        s.end()
    }
}

/// What `step` reports besides the observation and reward.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepInfo {
    /// The physics diverged (the episode is terminated and scores 100 %).
    pub diverged: bool,
    /// At the end of the episode, the score of the reproduction: the error and its named
    /// terms. The reward of that step is `1 − error / 100`, i.e. `1 − max(terms)` (see
    /// [`Score`] for why the maximum); before the end the reward is 0.
    pub score: Option<Score>,
    /// At the end of the episode, the reproduction's recording and events.
    pub reproduction: Option<Arc<Reproduction>>,
    /// A [`crate::VecEnv`] sub-env whose step panicked (a bug: please report it with the
    /// message): the episode is terminated there with reward 0 and no score, and the sub-env
    /// is made again; the other sub-envs are not affected.
    pub panicked: Option<String>,
}

/// The outcome of one step.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// The new observation.
    pub observation: Observation,
    /// The reward: 0 until the last step, then `1 − error / 100`.
    pub reward: f64,
    /// The episode ended: it reached its horizon, where it is scored (a terminal state of the
    /// task, not a time limit from outside it: the reward comes then, and the observation
    /// holds the time, so a learner must not bootstrap past it), or the physics diverged
    /// (`info.diverged`).
    pub terminated: bool,
    /// Never set by the env (no limit from outside the task cuts an episode short); a
    /// `TimeLimit` wrapper sets it in Python.
    pub truncated: bool,
    /// Details.
    pub info: StepInfo,
}

/// The demonstrations of one seed, kept so that resetting with it again skips the
/// demonstrator (in memory, and on disk through [`crate::cache`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Demonstrated {
    pub(crate) invariant: Invariant,
    pub(crate) observed: Arc<[ObservedDemonstration]>,
    pub(crate) truth: Arc<[DemonstrationTruth]>,
    /// The RNG as the demonstrator left it, so that what follows is the same.
    pub(crate) rng: ChaCha8Rng,
    /// The relocated reproduction layout of these demonstrations (drawn with a copy of `rng`,
    /// so a reset draws the same) and whether it is the reserved one.
    pub(crate) relocated: (BoxLayout, bool),
}

/// The state of the episode under way.
struct Episode {
    observed: Observed,
    truth: GroundTruth,
    step_count: usize,
    q_target: JointValues,
    box_start: [[f64; 2]; N_BOXES],
    done: bool,
}

/// The imitation environment.
///
/// `Send + Sync`: an env can be moved to, or shared with, another thread (one thread steps it
/// at a time: `step` takes `&mut self`).
pub struct Env {
    spec: TaskSpec,
    action_mode: ActionMode,
    /// The DB humanoid's scene, where the demonstrations are performed.
    scene: Scene,
    /// The demonstrator's simulation (of `scene`).
    demo_sim: Simulation,
    /// The reproduction's simulation, of the imitator's scene.
    sim: Simulation,
    /// The imitator, as an agent is told of it.
    imitator: ImitatorView,
    demonstrator: Demonstrator,
    /// Where the last computed demonstrations' time went, over every set tried.
    profile: DemonstratorProfile,
    hand_ik: Option<HandTargetIk>,
    /// What hand targets are clipped into (the `hand_targets` action space).
    hand_box: HandTargetBox,
    seed_source: ChaCha8Rng,
    /// The demonstrations of the last seeds, oldest first, and whether each is on disk too
    /// ([`DEMONSTRATION_CACHE`], [`DEMONSTRATION_CACHE_WITH_DISK`]).
    cache: Vec<(u64, Demonstrated, bool)>,
    disk: Option<DemonstrationCache>,
    disk_stats: CacheStats,
    cache_problem: Option<String>,
    last_source: Option<DemonstrationSource>,
    episode: Option<Episode>,
    horizon: usize,
    joint_ranges: Vec<[f64; 2]>,
    observation_space: DictSpace,
    /// Fault injection for tests: the steps left until a step panics.
    #[cfg(feature = "testing")]
    panic_in: Option<usize>,
    /// Fault injection for tests: seeds whose reset fails as a demonstrator error would.
    #[cfg(feature = "testing")]
    failing_seeds: Vec<u64>,
}

impl std::fmt::Debug for Env {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Env")
            .field("task", &self.spec.id)
            .field("mode", &self.action_mode)
            .field("running", &self.episode.as_ref().map(|e| !e.done))
            .finish()
    }
}

impl Env {
    /// An environment for `config.task` on the built-in scene.
    pub fn new(config: &EnvConfig) -> Result<Self, EnvError> {
        let spec = TaskSpec::load(&config.task)?;
        let mut env = Self::with_imitator(
            spec,
            config.action_mode,
            Scene::builtin()?,
            &config.imitator,
        )?;
        env.set_cache(&config.cache);
        Ok(env)
    }

    /// Uses the on-disk cache of `setting` from now on (none for a scene that is not the
    /// built-in one). [`Env::with_spec`] starts without one.
    pub fn set_cache(&mut self, setting: &CacheSetting) {
        self.use_disk_cache(DemonstrationCache::from_setting(setting));
    }

    /// Uses `cache` (with its own size bound) from now on; ignored (none) for a scene that is
    /// not the built-in one.
    pub fn use_disk_cache(&mut self, cache: Option<DemonstrationCache>) {
        self.disk = cache.filter(|_| self.scene.is_builtin());
    }

    /// The on-disk cache in use, if any.
    pub fn disk_cache(&self) -> Option<&DemonstrationCache> {
        self.disk.as_ref()
    }

    /// What the on-disk cache did so far.
    pub fn cache_stats(&self) -> CacheStats {
        self.disk_stats
    }

    /// The last thing the on-disk cache could not do: an entry it did not trust (and why: corrupt,
    /// truncated, stale), or a write that failed.
    pub fn cache_problem(&self) -> Option<&str> {
        self.cache_problem.as_deref()
    }

    /// Where the last reset's demonstrations came from.
    pub fn last_demonstration_source(&self) -> Option<DemonstrationSource> {
        self.last_source
    }

    /// An environment for a parsed task on a given scene (the DB humanoid's, which also
    /// reproduces).
    pub fn with_spec(
        spec: TaskSpec,
        action_mode: ActionMode,
        scene: Scene,
    ) -> Result<Self, EnvError> {
        Self::with_imitator(spec, action_mode, scene, &ImitatorSetting::Db)
    }

    /// An environment for a parsed task whose demonstrations are performed on `scene` (the DB
    /// humanoid's) and reproduced by `imitator`. A task the imitator cannot be scored on (a
    /// hand task with one hand) is an [`EnvError::NotApplicable`].
    pub fn with_imitator(
        spec: TaskSpec,
        action_mode: ActionMode,
        scene: Scene,
        imitator: &ImitatorSetting,
    ) -> Result<Self, EnvError> {
        spec.validate(&format!("task `{}`", spec.id))?;
        let imitator = ImitatorBody::make(imitator, &scene)?;
        imitator.check_task(&spec)?;
        let demo_sim = Simulation::new(&scene);
        let sim = Simulation::new(&imitator.scene);
        let demonstrator = Demonstrator::new(&scene)?;
        let hand_ik = if action_mode == ActionMode::HandTargets {
            Some(HandTargetIk::new(
                &imitator.scene,
                imitator.chains.as_deref(),
            )?)
        } else {
            None
        };
        let hand_box = HandTargetBox::at_rest(&sim)?;
        let horizon = (spec.horizon_s / sim.control_dt()).round() as usize;
        let layout = imitator.scene.layout();
        let joint_ranges: Vec<[f64; 2]> = layout.joints.iter().map(|j| j.range).collect();
        let hand_bounds = if imitator.is_db() {
            Observation::db_hand_bounds(&demonstrator.shoulders())
        } else {
            layout
                .hands()
                .iter()
                .map(|&h| {
                    let (anchor, reach) = sim.hand_reach(h)?;
                    Ok((anchor.map(|a| a - reach), anchor.map(|a| a + reach)))
                })
                .collect::<Result<_, EnvError>>()?
        };
        let observation_space = Observation::space(&joint_ranges, &hand_bounds, spec.horizon_s);
        let shoulders = layout
            .hands()
            .iter()
            .map(|&h| sim.shoulder_position(h))
            .collect::<Result<_, _>>()?;
        let imitator = ImitatorView {
            joint_names: layout.joints.iter().map(|j| j.name.clone()).collect(),
            shoulders,
            name: imitator.name,
            hand_chains: imitator.chains,
        };
        Ok(Env {
            spec,
            action_mode,
            demo_sim,
            sim,
            imitator,
            demonstrator,
            profile: DemonstratorProfile::default(),
            hand_ik,
            hand_box,
            seed_source: ChaCha8Rng::seed_from_u64(0),
            cache: Vec::new(),
            disk: None,
            disk_stats: CacheStats::default(),
            cache_problem: None,
            last_source: None,
            episode: None,
            horizon,
            joint_ranges,
            observation_space,
            scene,
            #[cfg(feature = "testing")]
            panic_in: None,
            #[cfg(feature = "testing")]
            failing_seeds: Vec::new(),
        })
    }

    /// Fault injection for tests (feature `testing`): the `n`-th [`Env::step`] from now
    /// (n ≥ 1) panics, as a bug in the env would. For the tests of what survives a panic.
    #[cfg(feature = "testing")]
    pub fn inject_panic(&mut self, n: usize) {
        self.panic_in = Some(n.max(1));
    }

    /// Fault injection for tests (feature `testing`): a reset with `seed` fails from now on,
    /// as one whose demonstrations cannot be made does.
    #[cfg(feature = "testing")]
    pub fn inject_reset_failure(&mut self, seed: u64) {
        self.failing_seeds.push(seed);
    }

    /// The task.
    pub fn spec(&self) -> &TaskSpec {
        &self.spec
    }

    /// The scene the imitator reproduces in (the built-in scene for the DB humanoid; the same
    /// world with its robot for an imitator from URDF).
    pub fn scene(&self) -> &Scene {
        self.sim.scene()
    }

    /// The scene the demonstrator performs in: the DB humanoid's.
    pub fn demonstrator_scene(&self) -> &Scene {
        &self.scene
    }

    /// The imitator, as an agent is told of it.
    pub fn imitator(&self) -> &ImitatorView {
        &self.imitator
    }

    /// The action mode.
    pub fn action_mode(&self) -> ActionMode {
        self.action_mode
    }

    /// The action space.
    pub fn action_space(&self) -> BoxSpace {
        self.action_mode
            .space(self.sim.n_joints(), self.imitator.hands(), &self.hand_box)
    }

    /// The observation space: a dict of named boxes ([`Observation::space`]); its
    /// [`flat`](DictSpace::flat) variant matches [`Observation::to_vec`].
    pub fn observation_space(&self) -> &DictSpace {
        &self.observation_space
    }

    /// Control steps per episode.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// Control period (s).
    pub fn dt(&self) -> f64 {
        self.sim.control_dt()
    }

    /// The current episode as an imitator may see it (`None` before the first reset).
    pub fn observed(&self) -> Option<&Observed> {
        self.episode.as_ref().map(|e| &e.observed)
    }

    /// Where the demonstrator's time went in the last reset that computed its demonstrations,
    /// summed over every set of five it tried (a set that finds no way around its reserved
    /// reproduction layout is tried again around another) and with the time spent checking
    /// those layouts (a reset served from a cache leaves it as it was; zero for gestures).
    pub fn demonstrator_profile(&self) -> &DemonstratorProfile {
        &self.profile
    }

    /// The truth of the current episode: the answer, for the harness and for privileged
    /// reference agents, never for an agent under evaluation.
    pub fn ground_truth(&self) -> Option<&GroundTruth> {
        self.episode.as_ref().map(|e| &e.truth)
    }

    /// The simulation (read-only): the world, for the harness and privileged agents.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// Renders the current state as an RGB frame from `camera` (OSMesa, headless).
    #[cfg(feature = "render")]
    pub fn render(
        &self,
        camera: &imitgym_sim::render::Camera,
        width: u32,
        height: u32,
    ) -> Result<image::RgbImage, EnvError> {
        self.render_with(
            camera,
            width,
            height,
            imitgym_sim::render::RenderProfile::Full,
        )
    }

    /// [`Env::render`] with a render profile (the rollout profile: shadows and reflections
    /// off, several times the frame rate).
    #[cfg(feature = "render")]
    pub fn render_with(
        &self,
        camera: &imitgym_sim::render::Camera,
        width: u32,
        height: u32,
        profile: imitgym_sim::render::RenderProfile,
    ) -> Result<image::RgbImage, EnvError> {
        Ok(imitgym_sim::render::render_rgb_with(
            &self.sim, camera, width, height, profile,
        )?)
    }

    /// The demonstrations of `seed`: from the in-memory cache, the on-disk cache, or performed
    /// now (and then stored in both).
    fn demonstrations(&mut self, seed: u64) -> Result<&Demonstrated, EnvError> {
        if let Some(i) = self.cache.iter().position(|(s, ..)| *s == seed) {
            self.last_source = Some(DemonstrationSource::Memory);
            return Ok(&self.cache[i].1);
        }
        // Room for the next set, made before it is read or made, so that it reuses the
        // memory: the oldest of those on disk beyond the last few, then the oldest of all.
        let mut on_disk = self.cache.iter().filter(|(.., d)| *d).count();
        while on_disk >= DEMONSTRATION_CACHE_WITH_DISK {
            let oldest = self.cache.iter().position(|(.., d)| *d);
            self.cache.remove(oldest.expect("counted"));
            on_disk -= 1;
        }
        let over = (self.cache.len() + 1).saturating_sub(DEMONSTRATION_CACHE);
        self.cache.drain(..over);
        let key = self
            .disk
            .as_ref()
            .map(|_| DemonstrationCache::key(&self.spec, seed));
        let mut found = None;
        if let (Some(disk), Some(key)) = (&self.disk, &key) {
            match disk.load(key) {
                Lookup::Hit(d) => found = Some(*d),
                Lookup::Miss => self.disk_stats.misses += 1,
                Lookup::Invalid(why) => {
                    self.disk_stats.invalid += 1;
                    self.cache_problem = Some(why);
                }
            }
        }
        let (demonstrated, on_disk) = match found {
            Some(d) => {
                self.disk_stats.hits += 1;
                self.last_source = Some(DemonstrationSource::Disk);
                (d, true)
            }
            None => {
                let d = self.perform_demonstrations(seed)?;
                let mut stored = false;
                if let (Some(disk), Some(key)) = (&self.disk, &key) {
                    match disk.store(key, &d) {
                        Ok(()) => stored = true,
                        Err(e) => {
                            self.disk_stats.write_errors += 1;
                            self.cache_problem =
                                Some(format!("writing {}: {e}", disk.dir().display()));
                        }
                    }
                }
                self.last_source = Some(DemonstrationSource::Computed);
                (d, stored)
            }
        };
        self.cache.push((seed, demonstrated, on_disk));
        Ok(&self.cache.last().expect("just pushed").1)
    }

    /// Runs the demonstrator for `seed`.
    fn perform_demonstrations(&mut self, seed: u64) -> Result<Demonstrated, EnvError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let invariant = Invariant::draw(self.spec.strategy, &mut rng);
        let dt = self.sim.control_dt();
        let mut attempt = 0;
        let mut profile = DemonstratorProfile::default();
        let (observed, truth, relocated) = loop {
            attempt += 1;
            // After RESERVED_LAYOUT_ATTEMPTS, demonstrations with nothing reserved (the
            // relocated layout is then drawn around them afterwards, if it can be).
            let checking = Instant::now();
            let reserved = if attempt <= RESERVED_LAYOUT_ATTEMPTS {
                reserved_layout(
                    &mut rng,
                    &invariant,
                    &self.scene,
                    dt,
                    self.spec.layout.jitter_m,
                    &mut self.demonstrator,
                )
                .map_err(|e| e.in_episode(&self.spec.id, seed))?
            } else {
                None
            };
            profile.layout_checks += checking.elapsed();
            let demos = match invariant {
                Invariant::Letter(letter) => Demonstrator::demonstrate_gesture(
                    &mut self.demo_sim,
                    letter,
                    self.spec.demonstrations,
                    &mut rng,
                ),
                _ => self.demonstrator.demonstrate(
                    &mut self.demo_sim,
                    &invariant,
                    self.spec.demonstrations,
                    self.spec.layout.jitter_m,
                    reserved.as_ref(),
                    &mut rng,
                ),
            };
            // This set's counts, added when it is known whether the set is kept.
            let set_profile = match invariant {
                Invariant::Letter(_) => None,
                _ => {
                    profile.demonstration_sets += 1;
                    Some(self.demonstrator.profile().clone())
                }
            };
            let discard = |profile: &mut DemonstratorProfile| {
                if let Some(p) = &set_profile {
                    profile.add(&p.discarded());
                }
            };
            let demos = match demos {
                Ok(d) => d,
                // Demonstrations that found no way around this reserved layout: a new
                // reserved layout, and new demonstrations around it.
                Err(EnvError::Demonstrator { what, .. }) if reserved.is_some() => {
                    profile
                        .discarded_sets
                        .push(format!("set {attempt}, around its reserved layout: {what}"));
                    discard(&mut profile);
                    continue;
                }
                Err(e) => return Err(e.in_episode(&self.spec.id, seed)),
            };
            // The relocated layout belongs to the demonstrations: demonstrations around
            // which none can be drawn are drawn again, so that every reset can relocate.
            let (observed, truth): (Vec<_>, Vec<_>) = demos.into_iter().map(|d| d.split()).unzip();
            let checking = Instant::now();
            let relocated = relocated_layout(
                &mut rng.clone(),
                reserved.as_ref(),
                &truth,
                &observed,
                &self.scene,
                &mut self.demonstrator,
            );
            profile.layout_checks += checking.elapsed();
            let (layout, kept) = relocated.map_err(|e| e.in_episode(&self.spec.id, seed))?;
            match layout {
                Some(layout) => {
                    if let Some(p) = &set_profile {
                        profile.add(p);
                    }
                    break (observed, truth, (layout, kept));
                }
                None if attempt < DEMONSTRATION_ATTEMPTS => {
                    profile
                        .discarded_sets
                        .push(format!("set {attempt}: {}", no_relocated_layout()));
                    discard(&mut profile);
                    continue;
                }
                None => {
                    return Err(EnvError::demonstrator(format!(
                        "{}, after {attempt} sets of demonstrations",
                        no_relocated_layout()
                    ))
                    .in_episode(&self.spec.id, seed));
                }
            }
        };
        if !matches!(invariant, Invariant::Letter(_)) {
            profile.reserved_layouts = attempt.min(RESERVED_LAYOUT_ATTEMPTS);
        }
        self.profile = profile;
        Ok(Demonstrated {
            invariant,
            observed: observed.into(),
            truth: truth.into(),
            rng,
            relocated,
        })
    }

    /// Starts an episode: runs (or reuses) the five demonstrations of `seed`, then sets up the
    /// reproduction scene. With `seed = None`, the next seed of the env's own sequence, which
    /// starts from 0 and is seeded anew by every `Some(seed)` (as gymnasium's `reset(seed=)`
    /// seeds its generator: the unseeded episodes after a seeded one follow from its seed).
    /// Returns the first observation and what the imitator may see of the episode.
    pub fn reset(
        &mut self,
        seed: Option<u64>,
        options: ResetOptions,
    ) -> Result<(Observation, Observed), EnvError> {
        let seed = match seed {
            Some(s) => {
                // Its own stream (the episode's seed itself is the demonstrations').
                self.seed_source = ChaCha8Rng::seed_from_u64(sub_seed(s, usize::MAX, 0));
                s
            }
            None => self.seed_source.random(),
        };
        #[cfg(feature = "testing")]
        if self.failing_seeds.contains(&seed) {
            self.episode = None;
            return Err(EnvError::demonstrator(format!(
                "a failure injected by the test (seed {seed})"
            )));
        }
        let jitter = self.spec.layout.jitter_m;
        let demonstrated = self.demonstrations(seed)?;
        let (invariant, relocated, observed_demos, truth_demos) = (
            demonstrated.invariant,
            demonstrated.relocated.clone(),
            Arc::clone(&demonstrated.observed),
            Arc::clone(&demonstrated.truth),
        );
        let mut rng = demonstrated.rng.clone();
        let layout_mode = options.layout.unwrap_or(self.spec.layout.reproduction);
        let first = &truth_demos[0].layout;
        let mut redrawn = false;
        let layout = match layout_mode {
            ReproductionLayout::Same => first.clone(),
            ReproductionLayout::Jittered => first.rejittered(&mut rng, jitter),
            ReproductionLayout::Shuffled => BoxLayout::shuffled(&mut rng, jitter),
            ReproductionLayout::Relocated => {
                let (layout, kept) = relocated;
                redrawn = !matches!(invariant, Invariant::Letter(_)) && !kept;
                layout
            }
        };
        self.sim.reset();
        layout.apply(&mut self.sim)?;
        // The IK of `hand_targets` starts each episode as a new env's does: an in-place
        // Clarabel solver keeps the scaling of the first problem it solved, so without this an
        // episode's last bits (and then its physics) depended on the episodes before it.
        if let Some(ik) = self.hand_ik.as_mut() {
            ik.reset();
        }
        self.sim.start_recording(Recorder::for_duration(
            self.horizon as f64 * self.sim.control_dt(),
        ));
        let box_start = std::array::from_fn(|b| {
            let p = self.sim.box_pose(b).map(|p| p.pos).unwrap_or([0.0; 3]);
            [p[0], p[1]]
        });
        let kind = if matches!(invariant, Invariant::Letter(_)) {
            EpisodeKind::Gesture
        } else {
            EpisodeKind::Manipulation
        };
        let observed = Observed {
            kind,
            demonstrations: observed_demos,
            shoulders: self.demonstrator.shoulders(),
            joint_ranges: self.joint_ranges.clone(),
            imitator: self.imitator.clone(),
            dt: self.sim.control_dt(),
            horizon: self.horizon,
            action_mode: self.action_mode,
            action_space: self.action_space(),
            observation_space: self.observation_space.clone(),
        };
        let truth = GroundTruth {
            task: self.spec.id.clone(),
            seed,
            invariant,
            demonstrations: truth_demos,
            reproduction_layout: layout,
            reproduction_layout_redrawn: redrawn,
        };
        self.episode = Some(Episode {
            observed: observed.clone(),
            truth,
            step_count: 0,
            q_target: JointValues::from_slice(&self.sim.layout().rest),
            box_start,
            done: false,
        });
        Ok((self.observe(), observed))
    }

    /// The current observation, clipped into the observation space.
    pub fn observe(&self) -> Observation {
        let sim = &self.sim;
        let steps = self.episode.as_ref().map_or(0, |e| e.step_count);
        Observation {
            time: steps as f64 * sim.control_dt(),
            joint_pos: sim.joint_positions(),
            joint_vel: sim.joint_velocities(),
            hand_pos: sim.hand_positions(),
            box_pose: std::array::from_fn(|b| {
                let p = sim.box_pose(b).unwrap_or(imitgym_sim::BoxPose {
                    pos: [0.0; 3],
                    quat: [1.0, 0.0, 0.0, 0.0],
                });
                [
                    p.pos[0], p.pos[1], p.pos[2], p.quat[0], p.quat[1], p.quat[2], p.quat[3],
                ]
            }),
            box_vel: std::array::from_fn(|b| sim.box_velocity(b).unwrap_or([0.0; 6])),
        }
        .clipped(&self.observation_space)
    }

    /// Maps a `joint_position` action in [−1, 1] to joint angles (values outside are clipped).
    pub fn denormalize_joint_position(&self, a: &[f64]) -> JointValues {
        denormalize_joint_position(&self.joint_ranges, a)
    }

    /// The inverse of [`Env::denormalize_joint_position`].
    pub fn normalize_joint_position(&self, q: &[f64]) -> Vec<f64> {
        normalize_joint_position(&self.joint_ranges, q)
    }

    /// Advances one control step (10 ms).
    ///
    /// # Errors
    /// [`EnvError::NotRunning`] before a reset or after the episode ended; for the action,
    /// [`EnvError::ActionMode`], [`EnvError::ActionLength`], [`EnvError::ActionNotFinite`]
    /// (the one check of an action's values: [`Action::from_flat`] leaves them to it).
    pub fn step(&mut self, action: &Action) -> Result<Step, EnvError> {
        if self.episode.as_ref().is_some_and(|e| !e.done) {
            self.check_action(action)?;
        }
        self.step_checked(action)
    }

    /// Checks that `action` is one this env can take: its action mode, the robot's length,
    /// every value finite (what [`Env::step`] checks, and `VecEnv` for a whole batch).
    ///
    /// # Errors
    /// [`EnvError::ActionMode`], [`EnvError::ActionLength`], [`EnvError::ActionNotFinite`].
    pub fn check_action(&self, action: &Action) -> Result<(), EnvError> {
        if action.mode() != self.action_mode {
            return Err(EnvError::ActionMode {
                expected: self.action_mode.name(),
                got: action.mode().name(),
            });
        }
        action.check(self.sim.n_joints(), self.imitator.hands())
    }

    /// [`Env::step`] of an action [`Env::check_action`] accepted (the vector env checks a
    /// whole batch before any sub-env steps).
    pub(crate) fn step_checked(&mut self, action: &Action) -> Result<Step, EnvError> {
        let Some(episode) = self.episode.as_mut() else {
            return Err(EnvError::NotRunning {
                when: "before reset",
            });
        };
        if episode.done {
            return Err(EnvError::NotRunning {
                when: "after the episode ended",
            });
        }
        #[cfg(feature = "testing")]
        if let Some(n) = self.panic_in.as_mut() {
            *n -= 1;
            if *n == 0 {
                self.panic_in = None;
                panic!("a panic injected by the test");
            }
        }
        let outcome = match action {
            Action::JointPosition(a) => {
                let target = denormalize_joint_position(&self.joint_ranges, a);
                let out = step_toward(&mut self.sim, &episode.q_target, &target)?;
                episode.q_target = target;
                out
            }
            Action::JointTorque(a) => {
                let joints = &self.sim.layout().joints;
                let mut tau = JointValues::with_len(joints.len());
                for ((t, a), j) in tau.iter_mut().zip(a).zip(joints) {
                    *t = a.clamp(-1.0, 1.0) * j.torque_limit;
                }
                self.sim.step(Command::Torque(&tau))?
            }
            Action::HandTargets(targets) => {
                let ik = self.hand_ik.as_mut().ok_or(EnvError::ActionMode {
                    expected: self.action_mode.name(),
                    got: ActionMode::HandTargets.name(),
                })?;
                let target = ik.tick(&episode.q_target, targets, self.sim.control_dt())?;
                let out = step_toward(&mut self.sim, &episode.q_target, &target)?;
                episode.q_target = target;
                out
            }
        };
        episode.step_count += 1;
        let diverged = outcome.diverged.is_some();
        let at_horizon = !diverged && episode.step_count >= self.horizon;
        let mut info = StepInfo {
            diverged,
            ..StepInfo::default()
        };
        let mut reward = 0.0;
        if diverged || at_horizon {
            episode.done = true;
            let (score, reproduction) = self.score_episode(diverged);
            reward = score.reward();
            info.score = Some(score);
            info.reproduction = reproduction.map(Arc::new);
        }
        Ok(Step {
            observation: self.observe(),
            reward,
            terminated: diverged || at_horizon,
            truncated: false,
            info,
        })
    }

    /// Scores the episode that just ended, from its own recording.
    fn score_episode(&mut self, diverged: bool) -> (Score, Option<Reproduction>) {
        let recording = self.sim.finish_recording();
        let Some(episode) = self.episode.as_ref() else {
            return (Score::diverged(), None);
        };
        let reproduction = recording.map(|recording| Reproduction {
            events: segment(&recording, &self.imitator.shoulders),
            recording,
        });
        if diverged {
            // MuJoCo reset the state when it diverged: what is in the scene now is not the
            // imitator's doing, so it is not scored.
            return (Score::diverged(), reproduction);
        }
        let Some(rep) = reproduction.as_ref() else {
            return (Score::diverged(), None);
        };
        let score = match episode.truth.invariant {
            Invariant::Letter(_) if !self.imitator.is_db() => {
                // Level 4 with another body: the shape of its first hand's path against the
                // demonstrator's right hand's, each coordinate's amplitude and the speed free,
                // over the whole motion (the same `gesture::gesture_terms` on T x 3 paths).
                let paths: Vec<_> = episode
                    .truth
                    .demonstrations
                    .iter()
                    .filter_map(|d| d.gesture.as_ref())
                    .map(|g| g.recording.hand_pos.index_axis(ndarray::Axis(1), 0))
                    .collect();
                let imitation = rep.recording.hand_pos.index_axis(ndarray::Axis(1), 0);
                let t = crate::gesture::gesture_terms(&paths, imitation);
                Score::from_terms(vec![("shape", t.shape), ("extra_motion", t.extra_motion)])
            }
            Invariant::Letter(_) => {
                // Level 4: the shape of the four recorded joints against the demonstrations',
                // amplitude and speed free, over the whole motion (see `gesture::gesture_terms`).
                let demos: Vec<_> = episode
                    .observed
                    .demonstrations
                    .iter()
                    .filter_map(|d| match d {
                        ObservedDemonstration::Gesture { joints, .. } => Some(joints.view()),
                        ObservedDemonstration::Manipulation { .. } => None,
                    })
                    .collect();
                let imitation = rep
                    .recording
                    .joint_pos
                    .select(ndarray::Axis(1), &crate::gesture::GESTURE_JOINT_INDICES);
                let t = crate::gesture::gesture_terms(&demos, imitation.view());
                Score::from_terms(vec![("shape", t.shape), ("extra_motion", t.extra_motion)])
            }
            ref invariant => {
                let disp: [[f64; 2]; N_BOXES] = std::array::from_fn(|b| {
                    let p = self.sim.box_pose(b).map(|p| p.pos).unwrap_or([0.0; 3]);
                    [
                        p[0] - episode.box_start[b][0],
                        p[1] - episode.box_start[b][1],
                    ]
                });
                score_manipulation(invariant, &rep.events, &disp)
            }
        };
        (score, reproduction)
    }
}

/// Why a set of demonstrations admits no relocated reproduction layout: the reason a set is
/// thrown away ([`DemonstratorProfile::discarded_sets`]) and, after the last set, the error.
fn no_relocated_layout() -> String {
    format!(
        "no relocated reproduction layout clear of the demonstrations' strokes and arms in {} \
         draws",
        crate::layout::RELOCATION_DRAWS
    )
}
