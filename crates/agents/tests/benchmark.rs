//! One harness run of every task, shared by every assertion that needs many episodes (CI
//! time): the demonstrations of each (task, seed) are computed once and every
//! agent, the inspector below included, runs on them.
//!
//! - Demonstrations: the event segmentation recovers exactly what the demonstrator did; every
//!   push shows the invariant; in every episode every nuisance takes at least two values, so
//!   that the invariant is the unique maximum of eq. 5–8 (and of the sequence frequency).
//! - Retrieval error from reports: oracle 0 %, the paper's agent 0 % (every episode, with
//!   either IK: `paper` plans its reaches with the QP, `paper-pinv` with the paper's
//!   pseudo-inverse, which runs every task), every non-reporting agent 100 %.
//! - The paper's agent's mean reproduction error is at most 2 % on levels 1-2 (box-goal,
//!   box-sequence, box-direction) and at most 5 % on level 3, on `discover` and on gestures;
//!   the same agent with the best level-4 reproduction found ([`BEST_PAPER_AGENT`]) at most 2 %
//!   on gestures. Table 1 (every episode at its true strategy's level, `discover`'s
//!   included): at most 2 % on levels 1–2, 5 % on levels 3–4 (2 % for [`BEST_PAPER_AGENT`]),
//!   retrieval 0 %, and a diagonal strategy confusion matrix.
//! - The oracle's mean error is at most 5 % on every manipulation task and at most 2 % on
//!   gestures; doing nothing scores 100 %.
//! - The default (relocated) reproduction layout keeps clear of every stroke of the
//!   demonstrations, and replaying any of the five demonstrations succeeds in at most 10 % of
//!   the episodes of every manipulation task.
//!
//! `IMITGYM_BENCHMARK_TRIALS=50` runs the same assertions over 50 seeds per task (`make
//! test-50`, a release build on 2 cores: about 45 minutes, 21 with the demonstrations already
//! in the on-disk cache); `IMITGYM_BENCHMARK_JSON=path` also writes the report.

use std::sync::{Arc, Mutex};

use imitgym_agents::paper::strategy::determine;
use imitgym_agents::{
    AgentSpec, AnyAgent, BEST_PAPER_AGENT, BenchmarkOptions, REFERENCE_AGENTS, Report, Table1,
    benchmark, reference_agent,
};
use imitgym_env::layout::Stroke;
use imitgym_env::{
    Action, AgentError, Discovery, GroundTruth, Invariant, Nuisance, Observation, Observed,
    PrivilegedAgent, StrategyKind, TaskSpec,
};
use imitgym_sim::{REST_POSTURE, Simulation};

/// Trials per task in CI: 3 (the demonstrations of s12, s21, s31 and s32 push three boxes
/// each, about 5 s per reset); `IMITGYM_BENCHMARK_TRIALS` overrides it. The 50-seed table in
/// the crate README is this test's table with 50.
const TRIALS: usize = 3;
const SEED: u64 = 0;
/// The replay agents: every demonstration copied.
const REPLAYS: [&str; 5] = ["replay", "replay-2", "replay-3", "replay-4", "replay-5"];

fn trials() -> usize {
    match std::env::var("IMITGYM_BENCHMARK_TRIALS") {
        Ok(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("IMITGYM_BENCHMARK_TRIALS={v} is not a count")),
        Err(_) => TRIALS,
    }
}

type Findings = Arc<Mutex<Vec<(String, u64, Vec<String>)>>>;

/// Checks an episode's demonstrations in `observe`, then holds still. Its findings go into
/// the shared list, with the task and seed.
struct Inspector {
    findings: Findings,
    hold: Vec<f64>,
}

fn inspect(observed: &Observed, truth: &GroundTruth) -> Vec<String> {
    let mut problems = Vec::new();
    let inv = truth.invariant;
    if matches!(inv, Invariant::Letter(_)) {
        return problems;
    }
    for (i, (d, t)) in observed
        .demonstrations
        .iter()
        .zip(truth.demonstrations.iter())
        .enumerate()
    {
        let seen: Vec<_> = d
            .events()
            .iter()
            .map(|e| (e.box_index, e.direction, e.hand, e.closer))
            .collect();
        let did: Vec<_> = t
            .pushes
            .iter()
            .map(|p| (p.box_index, p.direction, p.hand, p.closer))
            .collect();
        if seen != did {
            problems.push(format!("demo {i}: events {seen:?} but pushes {did:?}"));
        }
        for p in &t.pushes {
            let ok = match inv {
                Invariant::Box(b) => p.box_index == b,
                Invariant::Direction(dir) => p.direction == dir,
                Invariant::Hand(h) => p.hand == h,
                Invariant::ClosestHand => p.closer,
                Invariant::Sequence(_) | Invariant::Letter(_) => true,
            };
            if !ok {
                problems.push(format!("demo {i}: push {p:?} does not show {inv}"));
            }
        }
        if let Invariant::Sequence(order) = inv {
            let boxes: Vec<usize> = t.pushes.iter().map(|p| p.box_index).collect();
            if boxes != order.to_vec() {
                problems.push(format!("demo {i}: order {boxes:?}, not {order:?}"));
            }
        }
    }
    let unvaried = Nuisance::unvaried(
        &inv,
        truth.demonstrations.iter().map(|d| d.pushes.as_slice()),
    );
    if !unvaried.is_empty() {
        problems.push(format!("nuisances {unvaried:?} took a single value"));
    }
    // The relocated reproduction layout (the default) stands clear of every stroke.
    for (i, t) in truth.demonstrations.iter().enumerate() {
        for p in &t.pushes {
            let stroke = Stroke::of_push(t.layout.positions[p.box_index], p.direction);
            for (b, at) in truth.reproduction_layout.positions.iter().enumerate() {
                if !stroke.passes(*at) {
                    problems.push(format!(
                        "reproduction box {b} at {at:?} is in the stroke of demo {i}'s {p:?}"
                    ));
                }
            }
        }
    }
    // The paper's eq. 5-8 and the agent's P(s12), as the paper's agent computes them.
    let probs = determine(observed).probabilities;
    for s in StrategyKind::MANIPULATION {
        let p = probs.get(s);
        let is_true = s == inv.strategy();
        if (is_true && p < 1.0) || (!is_true && p >= 1.0) {
            problems.push(format!(
                "P({}) = {p} in a {} episode: {probs:?}",
                s.name(),
                inv.strategy().name()
            ));
        }
    }
    problems
}

impl PrivilegedAgent for Inspector {
    fn observe(
        &mut self,
        observed: &Observed,
        truth: &GroundTruth,
        _: &Simulation,
        _: &Observation,
    ) -> Result<(), AgentError> {
        let problems = inspect(observed, truth);
        self.findings
            .lock()
            .unwrap()
            .push((truth.task.clone(), truth.seed, problems));
        self.hold = observed.normalize_joint_position(&REST_POSTURE);
        Ok(())
    }

    fn act(&mut self, _: &Observation) -> Result<Action, AgentError> {
        Ok(Action::JointPosition(self.hold.clone()))
    }

    fn report(&self) -> Option<Discovery> {
        None
    }
}

#[test]
fn one_harness_run_of_every_task() {
    let trials = trials();
    let findings: Findings = Arc::new(Mutex::new(Vec::new()));
    let f = Arc::clone(&findings);
    let mut agents: Vec<AgentSpec> = ["paper", BEST_PAPER_AGENT, "paper-pinv"]
        .iter()
        .chain(&REFERENCE_AGENTS)
        .chain(&REPLAYS[1..])
        .map(|n| reference_agent(n).unwrap())
        .collect();
    agents.push(AgentSpec::new("inspector", move |_| {
        Ok(AnyAgent::Privileged(Box::new(Inspector {
            findings: Arc::clone(&f),
            hold: Vec::new(),
        })))
    }));
    let tasks: Vec<String> = TaskSpec::builtin_ids()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let report = benchmark(
        &agents,
        &tasks,
        &BenchmarkOptions {
            seed: SEED,
            trials,
            progress: false,
            ..BenchmarkOptions::default()
        },
    )
    .unwrap();
    let names: Vec<String> = agents.iter().map(|a| a.name.clone()).collect();
    println!(
        "{} trials, {:.0} s of wall time on {} workers\n{}",
        trials,
        report.wall_time_s,
        report.workers,
        table(&report, &tasks, &names)
    );
    if let Ok(path) = std::env::var("IMITGYM_BENCHMARK_JSON") {
        report.write_json(std::path::Path::new(&path)).unwrap();
    }

    // Every assertion is checked and every failure listed, so that one long run (50 seeds)
    // gives every verdict.
    let mut failed: Vec<String> = Vec::new();
    let mut check = |ok: bool, what: String| {
        if !ok {
            failed.push(what);
        }
    };

    // Demonstrations, per episode.
    let findings = findings.lock().unwrap();
    // An episode whose demonstrations failed is not inspected; its failure is checked below.
    let failures: usize = tasks
        .iter()
        .map(|t| {
            report
                .summary(t, "inspector")
                .unwrap()
                .demonstrator_failures
        })
        .sum();
    check(
        findings.len() + failures == tasks.len() * trials,
        format!(
            "every demonstrated episode inspected: {} inspected, {failures} demonstrator \
             failures, {} episodes",
            findings.len(),
            tasks.len() * trials
        ),
    );
    let bad: Vec<_> = findings.iter().filter(|(_, _, p)| !p.is_empty()).collect();
    check(
        bad.is_empty(),
        format!("{} episodes with problems: {bad:#?}", bad.len()),
    );

    for task in &tasks {
        let manipulation = task != "gesture-letters";
        for agent in &names {
            let s = report.summary(task, agent).unwrap();
            let why = s.episodes.iter().find_map(|e| e.failure.clone());
            check(
                s.demonstrator_failures == 0,
                format!(
                    "{task} {agent}: {} demonstrator failures: {why:?}",
                    s.demonstrator_failures
                ),
            );
            check(
                s.agent_failures == 0,
                format!(
                    "{task} {agent}: {} agent failures: {why:?}",
                    s.agent_failures
                ),
            );
            let retrieval = s.retrieval_error_percent.unwrap_or(100.0);
            let e = s.reproduction_error_percent.unwrap_or(100.0);
            if agent == "oracle" {
                check(s.privileged, format!("{task}: the oracle is privileged"));
                check(
                    retrieval == 0.0,
                    format!("{task}: the oracle reports the truth, retrieval {retrieval} %"),
                );
                let bound = if manipulation { 5.0 } else { 2.0 };
                check(e <= bound, format!("{task}: oracle {e:.2} % > {bound} %"));
            } else if agent == "paper" || agent == BEST_PAPER_AGENT {
                check(!s.privileged, format!("{task}: {agent} is not privileged"));
                let wrong: Vec<_> = s
                    .episodes
                    .iter()
                    .filter(|e| !e.retrieved)
                    .map(|e| (e.seed, &e.true_invariant, &e.discovery))
                    .collect();
                check(
                    wrong.is_empty(),
                    format!("{task}: {agent} retrieved wrongly: {wrong:#?}"),
                );
                // The paper's robot reached 10 % on levels 1-2, 5-30 % on level 3 and 5 % on
                // gestures; the best discretisation found reproduces the letters within 2 %.
                let bound = match task.as_str() {
                    "box-goal" | "box-sequence" | "box-direction" => 2.0,
                    "gesture-letters" if agent == BEST_PAPER_AGENT => 2.0,
                    _ => 5.0,
                };
                let worst: Vec<_> = s
                    .episodes
                    .iter()
                    .filter(|e| e.error_percent > 10.0)
                    .map(|e| (e.seed, e.error_percent))
                    .collect();
                check(
                    e <= bound,
                    format!("{task}: {agent} {e:.2} % > {bound} % (over 10 %: {worst:?})"),
                );
            } else if agent == "paper-pinv" {
                // The same observation process; the reaches by the paper's pseudo-inverse,
                // which keeps no joint limit (its table is in the crate README).
                check(
                    retrieval == 0.0,
                    format!("{task}: paper-pinv retrieval {retrieval} %"),
                );
            } else if agent != "inspector" {
                check(!s.privileged, format!("{task}: {agent} is not privileged"));
                check(
                    retrieval == 100.0,
                    format!("{task} {agent} reports nothing, retrieval {retrieval} %"),
                );
            }
            if manipulation && REPLAYS.contains(&agent.as_str()) {
                // A relocated layout is clear of every arm and stroke of the demonstrations.
                let passed = s.episodes.iter().filter(|e| e.success).count();
                check(
                    passed as f64 <= 0.1 * s.scored_episodes as f64,
                    format!(
                        "{task}: {agent} passed {passed} of {} episodes",
                        s.scored_episodes
                    ),
                );
            }
            if agent == "do-nothing" {
                // The boxes settle by a fraction of a millimetre: 100 % to within 0.01.
                check(e > 99.99, format!("{task}: doing nothing scored {e} %"));
            }
        }
    }
    // Table 1: every episode at the level of its true strategy, `discover`'s included.
    let table1 = Table1::from_report(report);
    for row in &table1.levels {
        for agent in ["paper", BEST_PAPER_AGENT] {
            let Some(l) = row.agents.get(agent) else {
                check(
                    false,
                    format!("Table 1 level {}: no {agent}", row.paper.level),
                );
                continue;
            };
            let e = l.reproduction_error_percent.unwrap_or(100.0);
            let bound = match (row.paper.level, agent) {
                (1 | 2, _) => 2.0,
                (4, BEST_PAPER_AGENT) => 2.0,
                _ => 5.0,
            };
            check(
                e <= bound,
                format!(
                    "Table 1 level {}: {agent} {e:.2} % > {bound} % ({} episodes)",
                    row.paper.level, l.episodes
                ),
            );
            check(
                l.retrieval_error_percent == Some(0.0),
                format!(
                    "Table 1 level {}: {agent} retrieval {:?} %",
                    row.paper.level, l.retrieval_error_percent
                ),
            );
        }
    }
    // The confusion matrix of the strategies is diagonal.
    for agent in ["paper", BEST_PAPER_AGENT] {
        let off: Vec<_> = table1
            .confusion
            .get(agent)
            .into_iter()
            .flatten()
            .flat_map(|(truth, row)| {
                row.iter()
                    .filter(move |(reported, _)| *reported != truth)
                    .map(move |(reported, n)| (truth.clone(), reported.clone(), *n))
            })
            .collect();
        check(
            off.is_empty() && table1.confusion.contains_key(agent),
            format!("{agent}'s strategy confusion off the diagonal: {off:?}"),
        );
    }

    assert!(
        failed.is_empty(),
        "{} checks failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
}

fn table(report: &Report, tasks: &[String], agents: &[String]) -> String {
    let mut out = String::from(
        "| task | agent | reproduction error (%) | retrieval error (%) | success | failures |\n\
         | --- | --- | --- | --- | --- | --- |\n",
    );
    for t in tasks {
        for a in agents {
            let s = report.summary(t, a).unwrap();
            let max = s
                .episodes
                .iter()
                .map(|e| e.error_percent)
                .fold(0.0, f64::max);
            out += &format!(
                "| {t} | {a}{} | {:.1} (max {max:.1}) | {:.0} | {:.0} % | {} |\n",
                if s.privileged { " (privileged)" } else { "" },
                s.reproduction_error_percent.unwrap_or(f64::NAN),
                s.retrieval_error_percent.unwrap_or(f64::NAN),
                100.0 * s.success_rate.unwrap_or(f64::NAN),
                s.agent_failures + s.demonstrator_failures,
            );
        }
    }
    out
}
