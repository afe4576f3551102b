//! The ceiling: an agent that knows the invariant.

use imitgym_env::demonstrator::{Tracking, candidate_pushes, pushes_per_demonstration};
use imitgym_env::gesture::{GestureVariation, plan_gesture};
use imitgym_env::{
    Action, AgentError, Demonstrator, Discovery, GroundTruth, Invariant, Observation, Observed,
    PrivilegedAgent, Push,
};
use imitgym_sim::{N_BOXES, REST_POSTURE, Scene, Simulation};

use super::TargetStream;

/// Knows the invariant (from the [`GroundTruth`]) and performs it in the reproduction scene
/// with the demonstrator's own motions, rehearsed on a copy of the world: the ceiling of every
/// task. Privileged, and labelled so in every report. Reports the true invariant.
pub struct OracleAgent {
    demonstrator: Demonstrator,
    scratch: Simulation,
    stream: TargetStream,
    observed: Option<Observed>,
    invariant: Option<Invariant>,
}

impl std::fmt::Debug for OracleAgent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OracleAgent")
            .field("invariant", &self.invariant)
            .finish()
    }
}

impl OracleAgent {
    /// An oracle for `scene` (the env's).
    pub fn new(scene: &Scene) -> Result<Self, AgentError> {
        Ok(OracleAgent {
            demonstrator: Demonstrator::new(scene)?,
            scratch: Simulation::new(scene),
            stream: TargetStream::default(),
            observed: None,
            invariant: None,
        })
    }
}

impl PrivilegedAgent for OracleAgent {
    /// Rehearses the invariant on a copy of the reproduction scene (the same state, bit for
    /// bit), with the demonstrator's verified pushes sent as joint targets, exactly as it will
    /// act; then replays those targets. For a letter: the demonstrations' mean amplitude and
    /// speed, unwarped and noise-free, from rest.
    fn observe(
        &mut self,
        observed: &Observed,
        truth: &GroundTruth,
        world: &Simulation,
        _: &Observation,
    ) -> Result<(), AgentError> {
        let invariant = truth.invariant;
        self.invariant = Some(invariant);
        self.observed = Some(observed.clone());
        if let Invariant::Letter(letter) = invariant {
            let vars: Vec<GestureVariation> = truth
                .demonstrations
                .iter()
                .filter_map(|d| d.gesture.as_ref().map(|g| g.variation))
                .collect();
            let mut v = GestureVariation::NOMINAL;
            if !vars.is_empty() {
                let n = vars.len() as f64;
                v.amplitude = vars.iter().map(|x| x.amplitude).sum::<f64>() / n;
                v.speed = vars.iter().map(|x| x.speed).sum::<f64>() / n;
            }
            let traj = plan_gesture(world.scene(), letter, &v, &REST_POSTURE)?;
            let dt = observed.dt;
            let steps = (traj.duration() / dt).ceil() as usize;
            self.stream =
                TargetStream::new((1..=steps).map(|k| traj.sample(k as f64 * dt).0).collect());
            return Ok(());
        }
        self.scratch.copy_from(world)?;
        let shoulders = observed.shoulders;
        // One push shows every invariant but the sequence, which needs all three.
        let n = if matches!(invariant, Invariant::Sequence(_)) {
            pushes_per_demonstration(&invariant)
        } else {
            1
        };
        // Every candidate twice: a push that went astray teaches the demonstrator its drift
        // (`imitgym_env::demonstrator::MAX_AIM`), and the second try aims against it.
        let mut choose = |k: usize, boxes: &[[f64; 3]; N_BOXES], done: &[Push]| {
            let once = candidate_pushes(&invariant, k, boxes, &shoulders, done);
            [once.clone(), once].concat()
        };
        // Its rehearsal depends on this episode only, not on the episodes it played before.
        self.demonstrator.forget();
        let (_, targets) = self
            .demonstrator
            .execute_pushes(&mut self.scratch, n, &mut choose, Tracking::Hold)?
            .ok_or_else(|| {
                format!(
                    "the oracle found no clear, reachable push for `{invariant}` ({})",
                    self.demonstrator.profile().rejections()
                )
            })?;
        self.stream = TargetStream::new(targets);
        Ok(())
    }

    fn act(&mut self, _: &Observation) -> Result<Action, AgentError> {
        let observed = self.observed.as_ref().ok_or("act called before observe")?;
        Ok(self.stream.next(observed))
    }

    fn report(&self) -> Option<Discovery> {
        self.invariant.map(Discovery::of)
    }
}
