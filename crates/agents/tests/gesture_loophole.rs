//! Gestures are scored on the whole motion: drawing the right letter and then another one, or
//! all four, is not a reproduction of the right letter.

use imitgym_agents::{AnyAgent, run_episode};
use imitgym_env::gesture::{GestureVariation, Letter, plan_gesture};
use imitgym_env::{
    Action, AgentError, Discovery, Env, EnvConfig, GroundTruth, Invariant, Observation, Observed,
    PrivilegedAgent, ResetOptions,
};
use imitgym_sim::{N_JOINTS, REST_POSTURE, Simulation};

/// Draws the true letter, then the letters `then(true letter)`, each planned from where the
/// previous one ended.
struct Scribbler {
    then: fn(Letter) -> Vec<Letter>,
    targets: Vec<[f64; N_JOINTS]>,
    k: usize,
    observed: Option<Observed>,
}

impl PrivilegedAgent for Scribbler {
    fn observe(
        &mut self,
        observed: &Observed,
        truth: &GroundTruth,
        world: &Simulation,
        _: &Observation,
    ) -> Result<(), AgentError> {
        let Invariant::Letter(letter) = truth.invariant else {
            return Err("not a gesture".into());
        };
        let mut start = REST_POSTURE;
        self.targets.clear();
        for l in std::iter::once(letter).chain((self.then)(letter)) {
            let traj = plan_gesture(world.scene(), l, &GestureVariation::NOMINAL, &start)?;
            let steps = (traj.duration() / observed.dt).ceil() as usize;
            self.targets
                .extend((1..=steps).map(|k| traj.sample(k as f64 * observed.dt).0));
            start = *self.targets.last().unwrap();
        }
        self.observed = Some(observed.clone());
        Ok(())
    }

    fn act(&mut self, _: &Observation) -> Result<Action, AgentError> {
        let q = self
            .targets
            .get(self.k)
            .or(self.targets.last())
            .copied()
            .unwrap_or(REST_POSTURE);
        self.k += 1;
        Ok(Action::JointPosition(
            self.observed.as_ref().unwrap().normalize_joint_position(&q),
        ))
    }

    fn report(&self) -> Option<Discovery> {
        None
    }
}

fn run(then: fn(Letter) -> Vec<Letter>, seeds: std::ops::Range<u64>) -> Vec<f64> {
    // Long enough for four letters (about 4 × 4 s).
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long-letters.toml");
    std::fs::write(
        &path,
        "id = \"long-letters\"\nstrategy = \"s4\"\nlevel = 4\ndescription = \"d\"\nhorizon_s = 20.0\n",
    )
    .unwrap();
    let mut env = Env::new(&EnvConfig::new(path.to_str().unwrap())).unwrap();
    seeds
        .map(|seed| {
            let mut agent = AnyAgent::Privileged(Box::new(Scribbler {
                then,
                targets: Vec::new(),
                k: 0,
                observed: None,
            }));
            let r = run_episode(
                &mut env,
                &mut agent,
                "scribbler",
                seed,
                ResetOptions::default(),
            );
            assert!(r.failure.is_none(), "{:?}", r.failure);
            println!(
                "seed {seed}: {:.1} % {:?}",
                r.error_percent,
                r.score.unwrap().terms
            );
            r.error_percent
        })
        .collect()
}

#[test]
fn the_right_letter_alone_passes() {
    let e = run(|_| Vec::new(), 0..4);
    assert!(e.iter().all(|e| *e <= 5.0), "{e:?}");
}

#[test]
fn the_right_letter_then_another_fails() {
    let next = |l: Letter| vec![Letter::ALL[(l.index() + 1) % 4]];
    let e = run(next, 0..4);
    assert!(e.iter().all(|e| *e > 10.0), "{e:?}");
}

#[test]
fn all_four_letters_fail() {
    let rest = |l: Letter| Letter::ALL.iter().copied().filter(|x| *x != l).collect();
    let e = run(rest, 0..4);
    assert!(e.iter().all(|e| *e > 10.0), "{e:?}");
}
