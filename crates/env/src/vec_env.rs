//! N environments stepped in parallel, with batched actions and auto-reset.
//!
//! A control step of one env takes about 0.1 ms, so the cost of handing work to another thread
//! matters: with rayon, waking a sleeping worker for every step ate the whole gain on this
//! 2-vCPU machine (1.0–1.1× at N = 2, while two threads stepping their own envs reached 1.9×,
//! `imitgym bench env`). The envs are therefore split into shards, one per worker thread, each
//! shard owned by its thread for the VecEnv's lifetime; the caller's thread steps shard 0
//! itself, and the workers wait for the next step spinning briefly before they sleep.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use crate::spaces::{Action, Observation};
use crate::{Env, EnvConfig, EnvError, Observed, ResetOptions, Step, StepInfo, panic_message};

/// How long an idle worker spins for the next step before it sleeps (s): a few control steps,
/// so that a training loop that steps continuously never pays a thread wake-up.
pub const WORKER_SPIN_S: f64 = 0.002;

/// The seed of sub-env `index`'s episode number `episode` (0, 1, ...) under `base`: every
/// sub-env and episode gets its own seed, independent of timing and thread scheduling.
pub fn sub_seed(base: u64, index: usize, episode: u64) -> u64 {
    // SplitMix64 of the triple: distinct inputs give well-spread, distinct seeds.
    let mut z = base
        ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ episode.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// When a sub-env whose episode ended starts its next one (gymnasium's autoreset modes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AutoReset {
    /// In the step that ends the episode: the step's entry carries the final step and the next
    /// episode's first observation, which the next action applies to.
    #[default]
    SameStep,
    /// In the step after: the step that ends the episode returns only the final step; the next
    /// [`VecEnv::step`] ignores that sub-env's action, resets it, and its entry is the reset
    /// (gymnasium's `AutoresetMode.NEXT_STEP`).
    NextStep,
}

/// What a sub-env reports from a batched step.
#[derive(Debug, Clone)]
pub struct VecStep {
    /// The step as the sub-env returned it (when the episode ended, its final observation).
    /// For an entry that is a [`AutoReset::NextStep`] reset: the new episode's first
    /// observation, reward 0, neither terminated nor truncated, an empty info.
    pub step: Step,
    /// [`AutoReset::SameStep`]: when the episode ended, the first observation and the observed
    /// view of the next episode, which the next action applies to. [`AutoReset::NextStep`]:
    /// set when this entry is the reset of a sub-env whose episode ended in the previous step
    /// (its action was ignored).
    pub reset: Option<(Observation, Observed)>,
    /// Episodes of this sub-env that could not be reset (their demonstrations could not be
    /// made) while it reset itself, each `(seed, error)`: it went on to its next episode's
    /// seed, up to [`AUTORESET_ATTEMPTS`] in all. Empty nearly always.
    pub skipped: Vec<(u64, String)>,
}

/// The most episodes a sub-env tries when it resets itself after an episode: a seed whose
/// demonstrations cannot be made (a demonstrator error, which the harness records as a failed
/// episode) is skipped for the next one, so that one bad seed does not stop the vector env
/// (it stopped every sub-env until the next `reset`, the others' steps lost); three failures
/// in a row are the error. Tested by `vec_env_skips_a_seed_whose_reset_fails`.
pub const AUTORESET_ATTEMPTS: u64 = 3;

/// Some of the envs, with their global indices and episode counters.
struct Shard {
    /// What every env of the shard is made from (again, after a panic).
    config: EnvConfig,
    envs: Vec<Env>,
    indices: Vec<usize>,
    episodes: Vec<u64>,
    /// Each env's latest observation: the final observation of an episode cut by a panic.
    last: Vec<Option<Observation>>,
    /// [`AutoReset::NextStep`]: the sub-envs whose episode ended in the last step.
    pending: Vec<bool>,
    autoreset: AutoReset,
    base: u64,
    options: ResetOptions,
}

enum Job {
    Reset(u64, ResetOptions),
    Step(Arc<Vec<Action>>),
    #[cfg(feature = "testing")]
    InjectPanic(usize, usize),
    #[cfg(feature = "testing")]
    InjectResetFailure(usize, u64),
    Stop,
}

enum Done {
    Reset(Vec<(usize, (Observation, Observed))>),
    Step(Vec<(usize, VecStep)>),
}

impl Shard {
    fn new(config: &EnvConfig, autoreset: AutoReset) -> Self {
        Shard {
            config: config.clone(),
            envs: Vec::new(),
            indices: Vec::new(),
            episodes: Vec::new(),
            last: Vec::new(),
            pending: Vec::new(),
            autoreset,
            base: 0,
            options: ResetOptions::default(),
        }
    }

    fn push(&mut self, index: usize) -> Result<(), EnvError> {
        self.envs.push(Env::new(&self.config)?);
        self.indices.push(index);
        self.episodes.push(0);
        self.last.push(None);
        self.pending.push(false);
        Ok(())
    }

    /// Resets env `k` (local position) into its episode `episode`, a panic caught: the env is
    /// made again from the config and reset once more; a second panic is an error.
    fn reset_one(&mut self, k: usize) -> Result<(Observation, Observed), EnvError> {
        let seed = sub_seed(self.base, self.indices[k], self.episodes[k]);
        let options = self.options;
        let attempt = |env: &mut Env| {
            catch_unwind(AssertUnwindSafe(|| env.reset(Some(seed), options)))
                .map_err(|p| panic_message(p.as_ref()))
        };
        let out = match attempt(&mut self.envs[k]) {
            Ok(r) => r?,
            Err(_) => {
                self.envs[k] = Env::new(&self.config)?;
                attempt(&mut self.envs[k]).map_err(|message| EnvError::SubEnvPanicked {
                    index: self.indices[k],
                    message,
                })??
            }
        };
        self.last[k] = Some(out.0.clone());
        Ok(out)
    }

    /// Steps env `k` with `action`, a panic caught: the episode ends there (terminated, its
    /// last observation as the final one, the message in [`StepInfo::panicked`]) and the env
    /// is made again from the config, to be reset like any env whose episode ended.
    fn step_one(&mut self, k: usize, action: &Action) -> Result<Step, EnvError> {
        let env = &mut self.envs[k];
        // The batch was checked before any sub-env stepped (`VecEnv::step_owned`).
        let stepped = catch_unwind(AssertUnwindSafe(|| env.step_checked(action)));
        match stepped {
            Ok(step) => {
                let step = step?;
                self.last[k] = Some(step.observation.clone());
                Ok(step)
            }
            Err(p) => {
                let message = panic_message(p.as_ref());
                self.envs[k] = Env::new(&self.config)?;
                let observation = self.last[k]
                    .clone()
                    .ok_or_else(|| EnvError::SubEnvPanicked {
                        index: self.indices[k],
                        message: message.clone(),
                    })?;
                Ok(Step {
                    observation,
                    reward: 0.0,
                    terminated: true,
                    truncated: false,
                    info: StepInfo {
                        panicked: Some(message),
                        ..StepInfo::default()
                    },
                })
            }
        }
    }

    /// Resets env `k` into its next episode, as an autoreset does: a seed whose reset fails
    /// (not a panic: [`Shard::reset_one`] makes the env again for that) is skipped for the next,
    /// up to [`AUTORESET_ATTEMPTS`]; the skipped seeds and why go into `skipped`.
    fn autoreset_one(
        &mut self,
        k: usize,
        skipped: &mut Vec<(u64, String)>,
    ) -> Result<(Observation, Observed), EnvError> {
        let mut attempt = 1;
        loop {
            self.episodes[k] += 1;
            match self.reset_one(k) {
                Ok(r) => return Ok(r),
                Err(e)
                    if attempt < AUTORESET_ATTEMPTS
                        && !matches!(e, EnvError::SubEnvPanicked { .. }) =>
                {
                    let seed = sub_seed(self.base, self.indices[k], self.episodes[k]);
                    skipped.push((seed, e.to_string()));
                    attempt += 1;
                }
                Err(e) => return Err(e),
            }
        }
    }

    fn run(&mut self, job: &Job) -> Result<Done, EnvError> {
        match job {
            Job::Reset(base, options) => {
                self.base = *base;
                self.options = *options;
                self.episodes.iter_mut().for_each(|e| *e = 0);
                self.pending.iter_mut().for_each(|p| *p = false);
                let mut out = Vec::with_capacity(self.envs.len());
                for k in 0..self.envs.len() {
                    out.push((self.indices[k], self.reset_one(k)?));
                }
                Ok(Done::Reset(out))
            }
            Job::Step(actions) => {
                let mut out = Vec::with_capacity(self.envs.len());
                for k in 0..self.envs.len() {
                    let i = self.indices[k];
                    let mut skipped = Vec::new();
                    if self.pending[k] {
                        self.pending[k] = false;
                        let (first, observed) = self.autoreset_one(k, &mut skipped)?;
                        let step = Step {
                            observation: first.clone(),
                            reward: 0.0,
                            terminated: false,
                            truncated: false,
                            info: StepInfo::default(),
                        };
                        out.push((
                            i,
                            VecStep {
                                step,
                                reset: Some((first, observed)),
                                skipped,
                            },
                        ));
                        continue;
                    }
                    let step = self.step_one(k, &actions[i])?;
                    let ended = step.terminated || step.truncated;
                    let reset = match self.autoreset {
                        AutoReset::SameStep if ended => Some(self.autoreset_one(k, &mut skipped)?),
                        AutoReset::NextStep if ended => {
                            self.pending[k] = true;
                            None
                        }
                        _ => None,
                    };
                    out.push((
                        i,
                        VecStep {
                            step,
                            reset,
                            skipped,
                        },
                    ));
                }
                Ok(Done::Step(out))
            }
            #[cfg(feature = "testing")]
            Job::InjectPanic(index, at) => {
                if let Some(k) = self.indices.iter().position(|i| i == index) {
                    self.envs[k].inject_panic(*at);
                }
                Ok(Done::Step(Vec::new()))
            }
            #[cfg(feature = "testing")]
            Job::InjectResetFailure(index, seed) => {
                if let Some(k) = self.indices.iter().position(|i| i == index) {
                    self.envs[k].inject_reset_failure(*seed);
                }
                Ok(Done::Step(Vec::new()))
            }
            Job::Stop => Ok(Done::Step(Vec::new())),
        }
    }
}

/// The mailbox between the caller and one worker.
struct Mailbox {
    /// Incremented by the caller for every job posted.
    posted: AtomicU64,
    /// Set by the worker to the number of the job it finished.
    finished: AtomicU64,
    job: Mutex<Option<Job>>,
    result: Mutex<Option<Result<Done, EnvError>>>,
}

struct Worker {
    mailbox: Arc<Mailbox>,
    handle: Option<JoinHandle<()>>,
}

fn worker_loop(worker: usize, mut shard: Shard, mailbox: Arc<Mailbox>) {
    let mut seen = 0;
    loop {
        // Wait for the next job: spin, then sleep until the caller unparks this thread (it
        // does after posting; a post between the check and `park` leaves the token, so
        // `park` returns at once). An idle worker that woke every millisecond to look cost
        // its neighbours: a VecEnv of N = 2 beside one or two idle ones ran 1.80-1.82x the
        // single env instead of 1.88x alone (medians of 7 paired windows, 2 cores).
        let start = Instant::now();
        while mailbox.posted.load(Ordering::Acquire) == seen {
            if start.elapsed().as_secs_f64() < WORKER_SPIN_S {
                std::hint::spin_loop();
            } else {
                std::thread::park();
            }
        }
        seen = mailbox.posted.load(Ordering::Acquire);
        let job = mailbox.job.lock().map(|mut j| j.take()).unwrap_or(None);
        let Some(job) = job else { continue };
        let stop = matches!(job, Job::Stop);
        let result = catch_unwind(AssertUnwindSafe(|| shard.run(&job))).unwrap_or_else(|p| {
            Err(EnvError::WorkerPanicked {
                worker,
                message: panic_message(p.as_ref()),
            })
        });
        if let Ok(mut r) = mailbox.result.lock() {
            *r = Some(result);
        }
        mailbox.finished.store(seen, Ordering::Release);
        if stop {
            return;
        }
    }
}

/// A batch of environments of one task.
pub struct VecEnv {
    local: Shard,
    workers: Vec<Worker>,
    n: usize,
    /// The sub-envs whose next action is ignored (their episode ended in the last step and
    /// they reset in the next, [`AutoReset::NextStep`]): their actions are not checked.
    ignored: Vec<bool>,
}

impl std::fmt::Debug for VecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv")
            .field("num_envs", &self.n)
            .field("threads", &(self.workers.len() + 1))
            .finish()
    }
}

impl VecEnv {
    /// `n` environments of `config` (n ≥ 1), on as many threads as the machine has cores (at
    /// most n).
    pub fn new(config: &EnvConfig, n: usize) -> Result<Self, EnvError> {
        let threads = std::thread::available_parallelism().map_or(1, |p| p.get());
        Self::with_threads(config, n, threads)
    }

    /// `n` environments on `threads` threads (the caller's included), resetting in the step
    /// that ends an episode ([`AutoReset::SameStep`]).
    pub fn with_threads(config: &EnvConfig, n: usize, threads: usize) -> Result<Self, EnvError> {
        Self::with_autoreset(config, n, threads, AutoReset::SameStep)
    }

    /// `n` environments on `threads` threads (the caller's included), with `autoreset`.
    pub fn with_autoreset(
        config: &EnvConfig,
        n: usize,
        threads: usize,
        autoreset: AutoReset,
    ) -> Result<Self, EnvError> {
        if n == 0 {
            return Err(EnvError::Option {
                name: "num_envs",
                value: n.to_string(),
                allowed: "at least 1".into(),
            });
        }
        let threads = threads.clamp(1, n);
        let mut shards: Vec<Shard> = (0..threads)
            .map(|_| Shard::new(config, autoreset))
            .collect();
        for i in 0..n {
            shards[i % threads].push(i)?;
        }
        let local = shards.remove(0);
        let mut workers = Vec::with_capacity(shards.len());
        for (w, shard) in shards.into_iter().enumerate() {
            let mailbox = Arc::new(Mailbox {
                posted: AtomicU64::new(0),
                finished: AtomicU64::new(0),
                job: Mutex::new(None),
                result: Mutex::new(None),
            });
            let mb = Arc::clone(&mailbox);
            let handle = std::thread::Builder::new()
                .name(format!("imitgym-vecenv-{}", w + 1))
                .spawn(move || worker_loop(w + 1, shard, mb))
                .map_err(|e| EnvError::WorkerPanicked {
                    worker: w + 1,
                    message: format!("the thread could not be started: {e}"),
                })?;
            workers.push(Worker {
                mailbox,
                handle: Some(handle),
            });
        }
        Ok(VecEnv {
            local,
            workers,
            n,
            ignored: vec![false; n],
        })
    }

    /// Number of sub-envs.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false (there is at least one sub-env).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Posts `job` to every worker, runs it on the local shard, and gathers the results.
    fn run(&mut self, job: impl Fn() -> Job) -> Result<Vec<Done>, EnvError> {
        for w in &self.workers {
            if let Ok(mut slot) = w.mailbox.job.lock() {
                *slot = Some(job());
            }
            w.mailbox.posted.fetch_add(1, Ordering::AcqRel);
            if let Some(h) = &w.handle {
                h.thread().unpark();
            }
        }
        let local = &mut self.local;
        let mut done = vec![
            catch_unwind(AssertUnwindSafe(|| local.run(&job()))).unwrap_or_else(|p| {
                Err(EnvError::WorkerPanicked {
                    worker: 0,
                    message: panic_message(p.as_ref()),
                })
            }),
        ];
        for (k, w) in self.workers.iter().enumerate() {
            let want = w.mailbox.posted.load(Ordering::Acquire);
            let start = Instant::now();
            while w.mailbox.finished.load(Ordering::Acquire) != want {
                if start.elapsed().as_secs_f64() < WORKER_SPIN_S {
                    std::hint::spin_loop();
                } else {
                    std::thread::yield_now();
                }
            }
            let r = w
                .mailbox
                .result
                .lock()
                .ok()
                .and_then(|mut r| r.take())
                .unwrap_or_else(|| {
                    Err(EnvError::WorkerPanicked {
                        worker: k + 1,
                        message: "the worker returned no result".into(),
                    })
                });
            done.push(r);
        }
        done.into_iter().collect()
    }

    /// Resets every sub-env: sub-env i starts episode 0 with [`sub_seed`]`(base, i, 0)`.
    pub fn reset(
        &mut self,
        base: u64,
        options: ResetOptions,
    ) -> Result<Vec<(Observation, Observed)>, EnvError> {
        let mut all: Vec<(usize, (Observation, Observed))> = Vec::with_capacity(self.n);
        self.ignored.fill(false);
        for d in self.run(|| Job::Reset(base, options))? {
            if let Done::Reset(v) = d {
                all.extend(v);
            }
        }
        all.sort_by_key(|(i, _)| *i);
        Ok(all.into_iter().map(|(_, r)| r).collect())
    }

    /// Steps every sub-env with its action, in parallel. A sub-env whose episode ends is reset
    /// with its next seed: at once (same-step autoreset) or in the step after (next-step, see
    /// [`AutoReset`]). The actions are checked first ([`Env::check_action`]): one
    /// that is not accepted is an error, and no sub-env has stepped.
    pub fn step(&mut self, actions: &[Action]) -> Result<Vec<VecStep>, EnvError> {
        self.step_owned(actions.to_vec())
    }

    /// [`VecEnv::step`] with the batch handed over, so that it is not copied for the workers.
    pub fn step_owned(&mut self, actions: Vec<Action>) -> Result<Vec<VecStep>, EnvError> {
        if actions.len() != self.n {
            return Err(EnvError::BatchSize {
                expected: self.n,
                got: actions.len(),
            });
        }
        // Every action is checked here, once, before any sub-env steps: a bad action in the
        // batch is an error and no sub-env moves (the sub-envs share one config, so the local
        // shard's first env checks for all).
        if let Some(env) = self.local.envs.first() {
            for (a, &ignored) in actions.iter().zip(&self.ignored) {
                if !ignored {
                    env.check_action(a)?;
                }
            }
        }
        let actions = Arc::new(actions);
        let mut all: Vec<(usize, VecStep)> = Vec::with_capacity(self.n);
        // Until the step is through, every action counts as applied (checked next time).
        self.ignored.fill(false);
        for d in self.run(|| Job::Step(Arc::clone(&actions)))? {
            if let Done::Step(v) = d {
                all.extend(v);
            }
        }
        all.sort_by_key(|(i, _)| *i);
        let next_step = self.local.autoreset == AutoReset::NextStep;
        for (ignored, (_, s)) in self.ignored.iter_mut().zip(&all) {
            *ignored = next_step && s.reset.is_none() && (s.step.terminated || s.step.truncated);
        }
        Ok(all.into_iter().map(|(_, r)| r).collect())
    }
}

#[cfg(feature = "testing")]
impl VecEnv {
    /// Fault injection for tests: sub-env `index` panics in its `at`-th step from now (see
    /// [`Env::inject_panic`]).
    pub fn inject_panic(&mut self, index: usize, at: usize) -> Result<(), EnvError> {
        self.run(|| Job::InjectPanic(index, at)).map(|_| ())
    }

    /// Fault injection for tests: sub-env `index`'s resets with `seed` fail (see
    /// [`Env::inject_reset_failure`]).
    pub fn inject_reset_failure(&mut self, index: usize, seed: u64) -> Result<(), EnvError> {
        self.run(|| Job::InjectResetFailure(index, seed))
            .map(|_| ())
    }
}

impl Drop for VecEnv {
    fn drop(&mut self) {
        for w in &mut self.workers {
            if let Ok(mut slot) = w.mailbox.job.lock() {
                *slot = Some(Job::Stop);
            }
            w.mailbox.posted.fetch_add(1, Ordering::AcqRel);
            if let Some(h) = w.handle.take() {
                h.thread().unpark();
                let _ = h.join();
            }
        }
    }
}
