//! The harness: results independent of scheduling, failures recorded instead of aborting the
//! run, bad options as typed errors, the report's JSON shape, and what an episode hands back.

use imitgym_agents::{
    AgentSpec, AnyAgent, BenchmarkOptions, Failure, HarnessError, benchmark, reference_agent,
    run_episode,
};
use imitgym_env::{
    Action, Agent, AgentError, Discovery, Env, EnvConfig, Observation, Observed, ResetOptions,
};
use imitgym_sim::REST_POSTURE;

fn options(workers: usize) -> BenchmarkOptions {
    BenchmarkOptions {
        seed: 3,
        trials: 2,
        workers,
        progress: false,
        ..BenchmarkOptions::default()
    }
}

/// Everything of a report but its wall times.
fn without_times(report: &imitgym_agents::Report) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.remove("wall_time_s");
                m.remove("workers");
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v = serde_json::to_value(report).unwrap();
    strip(&mut v);
    v
}

#[test]
fn results_do_not_depend_on_the_number_of_workers_and_the_json_has_the_table_shape() {
    let agents: Vec<AgentSpec> = ["oracle", "random", "do-nothing"]
        .iter()
        .map(|n| reference_agent(n).unwrap())
        .collect();
    let tasks = vec!["box-goal".to_string(), "hand-closest".to_string()];
    let one = benchmark(&agents, &tasks, &options(1)).unwrap();
    let two = benchmark(&agents, &tasks, &options(2)).unwrap();
    assert_eq!(one.workers, 1);
    assert_eq!(two.workers, 2);
    assert_eq!(without_times(&one), without_times(&two));
    // A distributed run: each part one task and one trial, read back from JSON and merged,
    // is the same report.
    let mut parts = Vec::new();
    for task in &tasks {
        for first_trial in [1, 0] {
            let part = benchmark(
                &agents,
                std::slice::from_ref(task),
                &BenchmarkOptions {
                    trials: 1,
                    first_trial,
                    ..options(1)
                },
            )
            .unwrap();
            parts.push(imitgym_agents::Report::from_json(&part.to_json()).unwrap());
        }
    }
    let merged = imitgym_agents::Report::merge(parts.clone(), 2, 0.0).unwrap();
    assert_eq!(without_times(&merged), without_times(&one));
    parts.pop();
    assert!(matches!(
        imitgym_agents::Report::merge(parts, 2, 0.0),
        Err(HarnessError::Option { name: "parts", .. })
    ));
    assert!(matches!(
        imitgym_agents::Report::from_json("{\"seed\": 1}"),
        Err(HarnessError::Parse { .. })
    ));
    let json: serde_json::Value = serde_json::from_str(&two.to_json()).unwrap();
    assert_eq!(json["seed"], 3);
    assert_eq!(json["trials"], 2);
    let oracle = &json["tasks"]["box-goal"]["agents"]["oracle"];
    assert_eq!(json["tasks"]["box-goal"]["level"], 1);
    assert_eq!(oracle["privileged"], true);
    assert_eq!(oracle["retrieval_error_percent"], 0.0);
    for key in ["reproduction_error_percent", "success_rate", "episodes"] {
        assert!(!oracle[key].is_null(), "{key}");
    }
    let episode = &oracle["episodes"][0];
    for key in [
        "seed",
        "task",
        "level",
        "true_strategy",
        "discovery",
        "error_percent",
        "score",
        "steps",
        "diverged",
        "wall_time_s",
    ] {
        assert!(episode.get(key).is_some(), "episode record lacks {key}");
    }
    assert_eq!(
        json["tasks"]["box-goal"]["agents"]["random"]["privileged"],
        false
    );
    // Written atomically: the file and nothing else.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.json");
    two.write_json(&path).unwrap();
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    let back: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(back, json);
}

/// Sends a NaN at step 3.
struct NanAgent;

impl Agent for NanAgent {
    fn observe(&mut self, _: &Observed, _: &Observation) -> Result<(), AgentError> {
        Ok(())
    }
    fn act(&mut self, o: &Observation) -> Result<Action, AgentError> {
        let mut a = vec![0.0; 30];
        if o.time > 0.025 {
            a[4] = f64::NAN;
        }
        Ok(Action::JointPosition(a))
    }
    fn report(&self) -> Option<Discovery> {
        None
    }
}

/// Panics in `act`.
struct PanickingAgent;

impl Agent for PanickingAgent {
    fn observe(&mut self, _: &Observed, _: &Observation) -> Result<(), AgentError> {
        Ok(())
    }
    fn act(&mut self, _: &Observation) -> Result<Action, AgentError> {
        panic!("the agent's own bug")
    }
    fn report(&self) -> Option<Discovery> {
        None
    }
}

/// Returns a wrong-length action.
struct ShortAgent(Vec<f64>);

impl Agent for ShortAgent {
    fn observe(&mut self, o: &Observed, _: &Observation) -> Result<(), AgentError> {
        self.0 = o.normalize_joint_position(&REST_POSTURE);
        self.0.pop();
        Ok(())
    }
    fn act(&mut self, _: &Observation) -> Result<Action, AgentError> {
        Ok(Action::JointPosition(self.0.clone()))
    }
    fn report(&self) -> Option<Discovery> {
        None
    }
}

#[test]
fn agent_failures_are_recorded_with_the_agent_and_the_step() {
    let mut env = Env::new(&EnvConfig::new("box-goal")).unwrap();
    let cases: Vec<(&str, AnyAgent, &str)> = vec![
        ("nan", AnyAgent::Plain(Box::new(NanAgent)), "step 3"),
        (
            "short",
            AnyAgent::Plain(Box::new(ShortAgent(Vec::new()))),
            "step 0",
        ),
        (
            "panicky",
            AnyAgent::Plain(Box::new(PanickingAgent)),
            "the agent's own bug",
        ),
    ];
    for (name, mut agent, what) in cases {
        let r = run_episode(&mut env, &mut agent, name, 1, ResetOptions::default());
        match &r.failure {
            Some(Failure::Agent(m)) => {
                assert!(m.contains(&format!("`{name}`")), "{m}");
                assert!(m.contains(what), "{m}");
            }
            other => panic!("{name}: {other:?}"),
        }
        assert_eq!(r.error_percent, 100.0);
        assert!(!r.retrieved);
    }
    // The env is still usable after a panicking agent.
    let mut ok = AnyAgent::Plain(Box::new(
        imitgym_agents::reference::DoNothingAgent::default(),
    ));
    let r = run_episode(&mut env, &mut ok, "do-nothing", 1, ResetOptions::default());
    assert!(r.failure.is_none());
    assert!(r.score.is_some());
}

#[test]
fn an_env_that_panics_is_recorded_as_the_envs_failure_and_the_env_runs_on() {
    let mut env = Env::new(&EnvConfig::new("box-goal")).unwrap();
    let mut agent = AnyAgent::Plain(Box::new(
        imitgym_agents::reference::DoNothingAgent::default(),
    ));
    env.inject_panic(3);
    let r = run_episode(
        &mut env,
        &mut agent,
        "do-nothing",
        1,
        ResetOptions::default(),
    );
    match &r.failure {
        Some(Failure::Env(m)) => {
            assert!(m.starts_with("the env panicked at step 2"), "{m}");
            assert!(m.contains("injected") && m.contains("`do-nothing`"), "{m}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!((r.error_percent, r.retrieved, r.steps), (100.0, false, 2));
    // The next episode on the same env is whole.
    let r = run_episode(
        &mut env,
        &mut agent,
        "do-nothing",
        1,
        ResetOptions::default(),
    );
    assert!(r.failure.is_none() && r.score.is_some(), "{:?}", r.failure);
}

#[test]
fn bad_benchmark_options_are_typed_errors() {
    assert!(matches!(
        reference_agent("genius"),
        Err(HarnessError::UnknownAgent { .. })
    ));
    let agents = vec![reference_agent("do-nothing").unwrap()];
    let tasks = vec!["box-goal".to_string()];
    let zero = BenchmarkOptions {
        trials: 0,
        ..options(1)
    };
    assert!(matches!(
        benchmark(&agents, &tasks, &zero),
        Err(HarnessError::Option { name: "trials", .. })
    ));
    assert!(matches!(
        benchmark(&agents, &["no-such-task".to_string()], &options(1)),
        Err(HarnessError::Env(imitgym_env::EnvError::UnknownTask { .. }))
    ));
    assert!(matches!(
        benchmark(&[], &tasks, &options(1)),
        Err(HarnessError::Option { name: "agents", .. })
    ));
}

/// The last step hands back the score with its named terms (the reward is 1 − the largest)
/// and the reproduction's recording D′ with its events.
#[test]
fn the_last_step_hands_back_the_score_terms_and_the_reproduction() {
    let mut env = Env::new(&EnvConfig::new("box-goal")).unwrap();
    let (first, observed) = env.reset(Some(4), ResetOptions::default()).unwrap();
    let truth = env.ground_truth().unwrap().clone();
    let mut oracle = imitgym_agents::reference::OracleAgent::new(env.scene()).unwrap();
    use imitgym_env::PrivilegedAgent;
    oracle
        .observe(&observed, &truth, env.simulation(), &first)
        .unwrap();
    let mut obs = first;
    let mut rewards = Vec::new();
    let last = loop {
        let s = env.step(&oracle.act(&obs).unwrap()).unwrap();
        rewards.push(s.reward);
        obs = s.observation.clone();
        if s.truncated || s.terminated {
            break s;
        }
        assert!(s.info.score.is_none() && s.info.reproduction.is_none());
    };
    assert!(rewards[..rewards.len() - 1].iter().all(|r| *r == 0.0));
    let score = last.info.score.clone().unwrap();
    let names: Vec<&str> = score.terms.iter().map(|(k, _)| *k).collect();
    assert_eq!(names, ["miss", "spill"]);
    let worst = score.terms.iter().map(|(_, v)| *v).fold(0.0, f64::max);
    assert_eq!(last.reward, 1.0 - worst);
    assert_eq!(score.error_percent, 100.0 * worst);
    let rep = last.info.reproduction.unwrap();
    assert_eq!(rep.recording.joint_pos.nrows(), env.horizon() + 1);
    // The oracle pushed the true box once: D′'s events show it.
    let imitgym_env::Invariant::Box(b) = truth.invariant else {
        panic!("box-goal")
    };
    assert!(
        rep.events.iter().any(|e| e.box_index == b),
        "{:?}",
        rep.events
    );
    // And doing nothing: every box stayed, the miss term is (almost exactly) 1.
    let mut idle = AnyAgent::Plain(Box::new(
        imitgym_agents::reference::DoNothingAgent::default(),
    ));
    let r = run_episode(
        &mut env,
        &mut idle,
        "do-nothing",
        4,
        ResetOptions::default(),
    );
    let s = r.score.unwrap();
    assert!(s.terms[0].1 > 0.999 && s.terms[1].1 == 0.0, "{:?}", s.terms);
}

/// Asks for a joint target beyond the range (1.5 in [-1, 1]) for the first 10 steps.
struct OverreachingAgent(usize);

impl Agent for OverreachingAgent {
    fn observe(&mut self, _: &Observed, _: &Observation) -> Result<(), AgentError> {
        Ok(())
    }
    fn act(&mut self, _: &Observation) -> Result<Action, AgentError> {
        let mut a = vec![0.0; 30];
        if self.0 < 10 {
            a[0] = 1.5;
        }
        self.0 += 1;
        Ok(Action::JointPosition(a))
    }
    fn report(&self) -> Option<Discovery> {
        None
    }
}

#[test]
fn actions_clipped_into_the_action_space_are_counted() {
    let mut env = Env::new(&EnvConfig::new("box-goal")).unwrap();
    let mut agent = AnyAgent::Plain(Box::new(OverreachingAgent(0)));
    let r = run_episode(
        &mut env,
        &mut agent,
        "overreaching",
        1,
        ResetOptions::default(),
    );
    assert!(r.failure.is_none(), "{:?}", r.failure);
    assert_eq!(r.clipped_steps, 10);
    let mut still = AnyAgent::Plain(Box::new(
        imitgym_agents::reference::DoNothingAgent::default(),
    ));
    let r = run_episode(
        &mut env,
        &mut still,
        "do-nothing",
        1,
        ResetOptions::default(),
    );
    assert_eq!(r.clipped_steps, 0);
}

/// A run cancelled from elsewhere (here by the agent's factory, as a Python caller's Ctrl-C
/// would from its thread) takes no new episode and returns `Cancelled`, not a partial report;
/// a flag set before the run stops it before any episode.
#[test]
fn a_cancelled_run_stops_taking_episodes_and_is_an_error() {
    let cancel = imitgym_agents::Cancel::default();
    let inner = reference_agent("do-nothing").unwrap();
    let flag = cancel.clone();
    let cancels = AgentSpec::new("cancels", move |cx| {
        flag.cancel();
        (inner.factory)(cx)
    });
    let opts = BenchmarkOptions {
        trials: 3,
        workers: 1,
        cancel: cancel.clone(),
        ..options(1)
    };
    let err = benchmark(&[cancels], &["box-goal".to_string()], &opts).unwrap_err();
    assert!(
        matches!(err, HarnessError::Cancelled { done: 1, units: 3 }),
        "{err}"
    );
    let err = benchmark(
        &[reference_agent("do-nothing").unwrap()],
        &["box-goal".to_string()],
        &opts,
    )
    .unwrap_err();
    assert!(
        matches!(err, HarnessError::Cancelled { done: 0, units: 3 }),
        "{err}"
    );
}
