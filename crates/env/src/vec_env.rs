//! N environments stepped in parallel (rayon), with batched actions and auto-reset.

use rayon::prelude::*;

use crate::spaces::{Action, Observation};
use crate::{Env, EnvConfig, EnvError, Info, ResetOptions, Step};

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

/// What a sub-env reports from a batched step.
#[derive(Debug, Clone)]
pub struct VecStep {
    /// The step as the sub-env returned it (when the episode ended, its final observation).
    pub step: Step,
    /// When the episode ended: the first observation and info of the next episode, which the
    /// next action applies to.
    pub reset: Option<(Observation, Info)>,
}

/// A batch of environments of one task.
#[derive(Debug)]
pub struct VecEnv {
    envs: Vec<Env>,
    base: u64,
    episodes: Vec<u64>,
    options: ResetOptions,
}

impl VecEnv {
    /// `n` environments of `config` (n ≥ 1).
    pub fn new(config: &EnvConfig, n: usize) -> Result<Self, EnvError> {
        if n == 0 {
            return Err(EnvError::Option {
                name: "num_envs".into(),
                reason: "must be at least 1".into(),
            });
        }
        let envs = (0..n)
            .map(|_| Env::new(config))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(VecEnv {
            envs,
            base: 0,
            episodes: vec![0; n],
            options: ResetOptions::default(),
        })
    }

    /// Number of sub-envs.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false (there is at least one sub-env).
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The sub-envs.
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// Resets every sub-env: sub-env i starts episode 0 with [`sub_seed`]`(base, i, 0)`.
    pub fn reset(
        &mut self,
        base: u64,
        options: ResetOptions,
    ) -> Result<Vec<(Observation, Info)>, EnvError> {
        self.base = base;
        self.options = options;
        self.episodes.iter_mut().for_each(|e| *e = 0);
        self.envs
            .par_iter_mut()
            .enumerate()
            .map(|(i, env)| env.reset(Some(sub_seed(base, i, 0)), options))
            .collect()
    }

    /// Steps every sub-env with its action (in parallel). A sub-env whose episode ends is
    /// reset at once with its next seed.
    pub fn step(&mut self, actions: &[Action]) -> Result<Vec<VecStep>, EnvError> {
        if actions.len() != self.envs.len() {
            return Err(EnvError::Action {
                reason: format!("{} actions for {} envs", actions.len(), self.envs.len()),
            });
        }
        let (base, options) = (self.base, self.options);
        self.envs
            .par_iter_mut()
            .zip(self.episodes.par_iter_mut())
            .zip(actions.par_iter())
            .enumerate()
            .map(|(i, ((env, episode), action))| {
                let step = env.step(action)?;
                let reset = if step.terminated || step.truncated {
                    *episode += 1;
                    Some(env.reset(Some(sub_seed(base, i, *episode)), options)?)
                } else {
                    None
                };
                Ok(VecStep { step, reset })
            })
            .collect()
    }
}
