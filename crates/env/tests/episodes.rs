//! Whole episodes: the oracle reproduces every invariant, doing nothing fails every task, and
//! replaying a demonstration under the shuffled layout fails the box tasks most of the time.

use imitgym_env::{
    Agent, DoNothingAgent, Env, EnvConfig, OracleAgent, ReplayAgent, ResetOptions, run_episode,
    run_to_end,
};

const TASKS: [&str; 7] = [
    "box-goal",
    "box-sequence",
    "box-direction",
    "hand-choice",
    "hand-closest",
    "gesture-letters",
    "discover",
];
/// Seeds per task for the oracle and the do-nothing agent.
const SEEDS: u64 = 4;

#[test]
fn oracle_scores_at_most_5_percent_and_doing_nothing_at_least_90() {
    for task in TASKS {
        let mut env = Env::new(&EnvConfig::new(task)).unwrap();
        let mut oracle = OracleAgent::new(&env).unwrap();
        let mut idle = DoNothingAgent::default();
        for seed in 0..SEEDS {
            let r = run_episode(&mut env, &mut oracle, seed, ResetOptions::default()).unwrap();
            eprintln!(
                "{task} seed {seed}: oracle {:.1} % {:?} {:?}",
                r.score.error_percent,
                r.score.terms,
                r.events
                    .iter()
                    .map(|e| (e.box_index, e.direction.number(), e.hand))
                    .collect::<Vec<_>>()
            );
            assert!(
                r.score.error_percent <= 5.0,
                "{task} seed {seed}: oracle error {} % {:?} ({:?})",
                r.score.error_percent,
                r.score.terms,
                env.ground_truth()
            );
            assert!(r.score.success);
            assert!((r.total_reward - r.score.reward()).abs() < 1e-12);
            let r = run_episode(&mut env, &mut idle, seed, ResetOptions::default()).unwrap();
            assert!(
                r.score.error_percent >= 90.0,
                "{task} seed {seed}: idle error {} %",
                r.score.error_percent
            );
            assert!(!r.score.success);
        }
    }
}

#[test]
fn replaying_demonstration_one_under_the_shuffled_layout_mostly_fails() {
    let mut failures = 0;
    let mut total = 0;
    for task in ["box-goal", "box-sequence", "box-direction"] {
        let mut env = Env::new(&EnvConfig::new(task)).unwrap();
        let mut replay = ReplayAgent::default();
        for seed in 0..SEEDS {
            let r = run_episode(&mut env, &mut replay, seed, ResetOptions::default()).unwrap();
            total += 1;
            failures += usize::from(!r.score.success);
            eprintln!("{task} seed {seed}: replay {:.1} %", r.score.error_percent);
        }
    }
    eprintln!("replay under the shuffled layout failed {failures} of {total} box-task episodes");
    assert!(
        2 * failures > total,
        "replay failed only {failures} of {total}"
    );
}

#[test]
fn reward_is_the_sum_of_its_terms_and_only_the_last_step_pays() {
    let mut env = Env::new(&EnvConfig::new("box-goal")).unwrap();
    let (obs, info) = env.reset(Some(3), ResetOptions::default()).unwrap();
    let mut agent = OracleAgent::new(&env).unwrap();
    agent.observe(&env, &info, &obs).unwrap();
    let mut o = obs;
    for k in 0..env.horizon() {
        let a = agent.act(&env, &o).unwrap();
        let s = env.step(&a).unwrap();
        let sum: f64 = s.info.reward_terms.iter().map(|(_, v)| v).sum();
        assert_eq!(s.reward, sum);
        assert_eq!(s.truncated, k + 1 == env.horizon());
        if !s.truncated {
            assert_eq!(s.reward, 0.0);
        }
        o = s.observation;
    }
    let _ = run_to_end;
}
