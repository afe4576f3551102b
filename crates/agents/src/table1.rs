//! Table 1 of the paper reproduced: the harness's [`Report`] pooled by the paper's level of
//! imitation, beside the paper's own numbers.
//!
//! Every scored episode counts at the level of its *true* strategy (a `discover` episode at
//! the level of the strategy drawn for it), so a level's row pools the task of that level and
//! the `discover` episodes that drew it. Reproduction error is the harness's normalised error
//! (the paper's "cost function averaged over the trials"); retrieval error is the share of
//! episodes whose reported strategy or invariant was wrong (the paper's "simulation
//! retrieval"). Privileged agents (the oracle) are marked: their row is a ceiling, not a
//! result.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use imitgym_env::{Env, EnvConfig};

use crate::harness::{Report, benchmark, means, write_atomically};
use crate::paper::gesture::GestureConfig;
use crate::paper::protocol::{GestureProtocol, gesture_protocol, held_out_seed};
use crate::runner::{EpisodeRecord, Failure};
use crate::{AgentSpec, BEST_PAPER_AGENT, BenchmarkOptions, HarnessError, REFERENCE_AGENTS};

/// One row of the paper's Table 1, "Imitation performance for the different levels of
/// imitation": the error (cost function averaged over the trials) in percent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperRow {
    /// The level of imitation (1–4).
    pub level: u8,
    /// "Robot learning (%)", as printed ("–" where the paper gives none, "5–30" a range).
    pub robot_learning_percent: &'static str,
    /// "Simulation retrieval (%)" (`None` where the paper prints "–").
    pub simulation_retrieval_percent: Option<f64>,
}

/// The paper's Table 1, as printed.
pub const PAPER_TABLE_1: [PaperRow; 4] = [
    PaperRow {
        level: 1,
        robot_learning_percent: "10",
        simulation_retrieval_percent: Some(0.0),
    },
    PaperRow {
        level: 2,
        robot_learning_percent: "–",
        simulation_retrieval_percent: Some(0.0),
    },
    PaperRow {
        level: 3,
        robot_learning_percent: "5–30",
        simulation_retrieval_percent: None,
    },
    PaperRow {
        level: 4,
        robot_learning_percent: "5",
        simulation_retrieval_percent: Some(0.0),
    },
];

/// The agents of `imitgym table1` by default: the paper's agent first, the same with the
/// best level-4 reproduction found ([`BEST_PAPER_AGENT`]), then the reference agents beside
/// them.
pub fn table1_agents() -> Vec<String> {
    ["paper", BEST_PAPER_AGENT]
        .into_iter()
        .chain(REFERENCE_AGENTS)
        .map(str::to_string)
        .collect()
}

/// Which IK the paper's agents of a Table 1 plan their reaches with (`imitgym table1 --ik`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TableIk {
    /// The QP (Clarabel), the default.
    #[default]
    Qp,
    /// The paper's pseudo-inverse with null-space optimisation (footnote 1).
    Pinv,
    /// Each paper's agent with both, side by side.
    Both,
}

/// `names` with each of the paper's agents (a name starting with `paper`) planning with `ik`:
/// a `-pinv` suffix added for [`TableIk::Pinv`], the agent followed by its `-pinv` twin for
/// [`TableIk::Both`]; a name that already has the suffix, and every other agent, unchanged;
/// each name once (the first time it comes).
pub fn with_ik(names: &[String], ik: TableIk) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(names.len() * 2);
    let mut push = |n: String| {
        if !out.contains(&n) {
            out.push(n);
        }
    };
    for n in names {
        let paper = n.starts_with("paper") && !n.ends_with("-pinv");
        match ik {
            TableIk::Pinv if paper => push(format!("{n}-pinv")),
            TableIk::Both if paper => {
                push(n.clone());
                push(format!("{n}-pinv"));
            }
            _ => push(n.clone()),
        }
    }
    out
}

/// Table 1 of `agents` on `tasks`: the [`benchmark`] pooled by level ([`Table1::from_report`])
/// and, when a task is at level 4, the paper's protocol beside it ([`gesture_protocol`] with
/// the paper's N = 7, M = 5, `options.trials` held-out performances per letter drawn from
/// [`held_out_seed`]`(options.seed)`, in that task's scene).
///
/// # Errors
/// As [`benchmark`]; [`HarnessError::Protocol`] when the protocol's performances or models
/// fail.
pub fn run_table1(
    agents: &[AgentSpec],
    tasks: &[String],
    options: &BenchmarkOptions,
) -> Result<Table1, HarnessError> {
    let table = Table1::from_report(benchmark(agents, tasks, options)?);
    let mut gesture_env = None;
    for task in tasks {
        let env = Env::new(&EnvConfig::new(task))?;
        if env.spec().strategy.level() == 4 {
            gesture_env = Some(env);
            break;
        }
    }
    let Some(env) = gesture_env else {
        return Ok(table);
    };
    let protocol = gesture_protocol(
        env.scene(),
        GestureConfig::default(),
        options.trials,
        held_out_seed(options.seed),
    )
    .map_err(|e| HarnessError::Protocol(e.to_string()))?;
    Ok(table.with_gesture_protocol(protocol))
}

/// One agent's episodes at one level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelSummary {
    /// The agent read the ground truth.
    pub privileged: bool,
    /// Mean reproduction error over the level's scored episodes (percent).
    pub reproduction_error_percent: Option<f64>,
    /// Share of the level's scored episodes retrieved wrongly or not at all (percent).
    pub retrieval_error_percent: Option<f64>,
    /// Share of the level's scored episodes with an error of at most 10 % (0..1).
    pub success_rate: Option<f64>,
    /// Scored episodes at this level.
    pub episodes: usize,
    /// Of those, episodes with an action clipped into the action space (a joint target
    /// beyond its range, ...).
    pub clipped_episodes: usize,
}

/// One level: the paper's numbers and every agent's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelRow {
    /// The paper's row.
    pub paper: PaperRow,
    /// Per agent, by name.
    pub agents: BTreeMap<String, LevelSummary>,
}

/// Table 1: the report it was pooled from (every episode, the `bench agents` JSON shape) and
/// the rows by level. Serialises as the report's JSON with `"levels"`, `"confusion"`, `"gesture_protocol"` and
/// `"paper"` keys added.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table1 {
    /// The harness's report.
    #[serde(flatten)]
    pub report: Report,
    /// Levels 1–4, in order.
    pub levels: Vec<LevelRow>,
    /// Per agent, the confusion matrix of the strategies: true strategy → reported strategy
    /// (`none` when nothing was reported) → episodes, over every scored episode.
    pub confusion: BTreeMap<String, BTreeMap<String, BTreeMap<String, usize>>>,
    /// Level 4 by the paper's protocol (held-out performances recognised one by one), when
    /// the run had a level-4 task ([`run_table1`]).
    pub gesture_protocol: Option<GestureProtocol>,
    /// The paper's own Table 1 ([`PAPER_TABLE_1`]), for a reader of the JSON alone.
    pub paper: &'static [PaperRow],
}

impl Table1 {
    /// Pools `report` by level (see the [module docs](self)). Episodes whose demonstrations
    /// or env failed are left out, as in the report's aggregates.
    pub fn from_report(report: Report) -> Self {
        let mut pooled: BTreeMap<(u8, String), (bool, Vec<&EpisodeRecord>)> = BTreeMap::new();
        let mut confusion: BTreeMap<String, BTreeMap<String, BTreeMap<String, usize>>> =
            BTreeMap::new();
        for task in report.tasks.values() {
            for (agent, s) in &task.agents {
                for e in &s.episodes {
                    if matches!(e.failure, Some(Failure::Demonstrator(_) | Failure::Env(_))) {
                        continue;
                    }
                    let slot = pooled
                        .entry((e.level, agent.clone()))
                        .or_insert((s.privileged, Vec::new()));
                    slot.0 |= s.privileged;
                    slot.1.push(e);
                    if let Some(truth) = e.true_strategy {
                        let reported = e
                            .discovery
                            .as_ref()
                            .and_then(|d| d.strategy)
                            .map_or("none", |s| s.name());
                        *confusion
                            .entry(agent.clone())
                            .or_default()
                            .entry(truth.name().to_string())
                            .or_default()
                            .entry(reported.to_string())
                            .or_default() += 1;
                    }
                }
            }
        }
        let levels = PAPER_TABLE_1
            .iter()
            .map(|paper| LevelRow {
                paper: *paper,
                agents: pooled
                    .iter()
                    .filter(|((level, _), _)| *level == paper.level)
                    .map(|((_, agent), (privileged, eps))| {
                        (agent.clone(), summarise(*privileged, eps))
                    })
                    .collect(),
            })
            .collect();
        Table1 {
            report,
            levels,
            confusion,
            gesture_protocol: None,
            paper: &PAPER_TABLE_1,
        }
    }

    /// This table with level 4 by the paper's protocol beside it.
    pub fn with_gesture_protocol(mut self, protocol: GestureProtocol) -> Self {
        self.gesture_protocol = Some(protocol);
        self
    }

    /// A Markdown table: per level, the paper's numbers, then each of `agents` as
    /// "reproduction / retrieval" error in percent (privileged agents marked).
    pub fn markdown(&self, agents: &[String]) -> String {
        let pct = |x: Option<f64>| x.map_or("–".to_string(), |v| format!("{v:.1}"));
        let mut out = String::from(
            "| level | Billard et al.: robot learning (%) | Billard et al.: simulation retrieval (%) |",
        );
        let privileged = |a: &str| {
            self.levels
                .iter()
                .any(|r| r.agents.get(a).is_some_and(|s| s.privileged))
        };
        for a in agents {
            let mark = if privileged(a) { " (privileged)" } else { "" };
            out += &format!(" {a}{mark}: reproduction / retrieval (%) |");
        }
        out += " episodes |\n|";
        out += &" --- |".repeat(agents.len() + 4);
        out.push('\n');
        for row in &self.levels {
            out += &format!(
                "| {} | {} | {} |",
                row.paper.level,
                row.paper.robot_learning_percent,
                pct(row.paper.simulation_retrieval_percent)
            );
            for a in agents {
                match row.agents.get(a) {
                    Some(s) => {
                        out += &format!(
                            " {} / {} |",
                            pct(s.reproduction_error_percent),
                            pct(s.retrieval_error_percent)
                        )
                    }
                    None => out += " – |",
                }
            }
            let n = agents
                .first()
                .and_then(|a| row.agents.get(a))
                .map_or(0, |s| s.episodes);
            out += &format!(" {n} |\n");
        }
        if let Some(p) = &self.gesture_protocol {
            out += &format!(
                "\nLevel 4 by the paper's protocol (N = {}, M = {}, threshold {}): the 16 models \
                 of the paper's agent (four performances of each letter) recognise {} held-out \
                 performances ({} per letter, seed {}) one by one: retrieval error {:.1} % ({} \
                 below the threshold, {} taken for another letter; the paper: 0).\n\n| letter |",
                p.config.intervals,
                p.config.symbols,
                p.config.threshold,
                p.performances,
                p.held_out_per_letter,
                p.held_out_seed,
                p.error_percent,
                p.new,
                p.wrong_letter
            );
            let said: std::collections::BTreeSet<&String> =
                p.confusion.values().flat_map(|r| r.keys()).collect();
            for r in &said {
                out += &format!(" {r} |");
            }
            out += "\n|";
            out += &" --- |".repeat(said.len() + 1);
            out.push('\n');
            for (letter, row) in &p.confusion {
                out += &format!("| {letter} |");
                for r in &said {
                    out += &format!(" {} |", row.get(*r).copied().unwrap_or(0));
                }
                out.push('\n');
            }
        }
        if let Some(first) = agents.first()
            && let Some(m) = self.confusion.get(first)
        {
            let reported: std::collections::BTreeSet<&String> =
                m.values().flat_map(|r| r.keys()).collect();
            out += &format!("\n{first}: true strategy (rows) against the reported one\n\n|  |");
            for r in &reported {
                out += &format!(" {r} |");
            }
            out += "\n|";
            out += &" --- |".repeat(reported.len() + 1);
            out.push('\n');
            for (truth, row) in m {
                out += &format!("| {truth} |");
                for r in &reported {
                    out += &format!(" {} |", row.get(*r).copied().unwrap_or(0));
                }
                out.push('\n');
            }
        }
        out += &format!(
            "\n{} trials per task, seed {}, {} workers, {:.1} s. Each level pools the episodes \
             whose true strategy is at that level (its task's and `discover`'s).\n",
            self.report.trials, self.report.seed, self.report.workers, self.report.wall_time_s
        );
        out
    }

    /// The table as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a table serialises")
    }

    /// Writes [`Table1::to_json`] to `path` atomically (a temporary file, then a rename).
    pub fn write_json(&self, path: &Path) -> Result<(), HarnessError> {
        write_atomically(path, self.to_json())
    }
}

fn summarise(privileged: bool, episodes: &[&EpisodeRecord]) -> LevelSummary {
    let (reproduction, retrieval, success) = means(episodes);
    LevelSummary {
        privileged,
        reproduction_error_percent: reproduction,
        retrieval_error_percent: retrieval,
        success_rate: success,
        episodes: episodes.len(),
        clipped_episodes: episodes.iter().filter(|e| e.clipped_steps > 0).count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::harness::{AgentSummary, TaskReport};
    use imitgym_env::StrategyKind;

    fn record(task: &str, level: u8, error: f64, retrieved: bool) -> EpisodeRecord {
        let mut e = EpisodeRecord::unscored(task, level, 1);
        e.error_percent = error;
        e.success = error <= 10.0;
        e.retrieved = retrieved;
        e
    }

    fn reported(mut e: EpisodeRecord, truth: StrategyKind, said: StrategyKind) -> EpisodeRecord {
        e.true_strategy = Some(truth);
        e.discovery = Some(imitgym_env::Discovery {
            strategy: Some(said),
            ..Default::default()
        });
        e
    }

    fn task(level: u8, agents: Vec<(&str, bool, Vec<EpisodeRecord>)>) -> TaskReport {
        TaskReport {
            level,
            agents: agents
                .into_iter()
                .map(|(a, p, eps)| (a.to_string(), AgentSummary::of(p, eps)))
                .collect(),
        }
    }

    #[test]
    fn the_ik_choice_renames_only_the_papers_agents() {
        let names: Vec<String> = ["paper", "paper-aligned-n20-m13", "oracle", "paper-pinv"]
            .map(String::from)
            .to_vec();
        assert_eq!(with_ik(&names, TableIk::Qp), names);
        assert_eq!(
            with_ik(&names, TableIk::Pinv),
            ["paper-pinv", "paper-aligned-n20-m13-pinv", "oracle"]
        );
        assert_eq!(
            with_ik(&names, TableIk::Both),
            [
                "paper",
                "paper-pinv",
                "paper-aligned-n20-m13",
                "paper-aligned-n20-m13-pinv",
                "oracle",
            ]
        );
    }

    #[test]
    fn levels_pool_every_episode_by_its_true_level() {
        let mut failed = record("box-goal", 1, 100.0, false);
        failed.failure = Some(Failure::Demonstrator("none".into()));
        let report = Report {
            seed: 0,
            trials: 2,
            first_trial: 0,
            workers: 1,
            wall_time_s: 1.0,
            tasks: [
                (
                    "box-goal".to_string(),
                    task(
                        1,
                        vec![
                            (
                                "paper",
                                false,
                                vec![
                                    reported(
                                        record("box-goal", 1, 0.0, true),
                                        StrategyKind::S11,
                                        StrategyKind::S11,
                                    ),
                                    failed,
                                ],
                            ),
                            ("oracle", true, vec![record("box-goal", 1, 2.0, true)]),
                        ],
                    ),
                ),
                (
                    "discover".to_string(),
                    task(
                        0,
                        vec![(
                            "paper",
                            false,
                            vec![
                                reported(
                                    record("discover", 1, 10.0, false),
                                    StrategyKind::S11,
                                    StrategyKind::S12,
                                ),
                                reported(
                                    record("discover", 3, 4.0, true),
                                    StrategyKind::S31,
                                    StrategyKind::S31,
                                ),
                            ],
                        )],
                    ),
                ),
            ]
            .into_iter()
            .collect(),
        };
        let t = Table1::from_report(report);
        assert_eq!(t.levels.len(), 4);
        let one = &t.levels[0].agents["paper"];
        // box-goal's scored episode and discover's level-1 episode; the failed one left out.
        assert_eq!(one.episodes, 2);
        assert_eq!(one.reproduction_error_percent, Some(5.0));
        assert_eq!(one.retrieval_error_percent, Some(50.0));
        assert_eq!(one.success_rate, Some(1.0));
        assert_eq!(t.levels[2].agents["paper"].episodes, 1);
        assert!(t.levels[1].agents.is_empty());
        assert!(t.levels[0].agents["oracle"].privileged);
        let md = t.markdown(&["paper".into(), "oracle".into()]);
        assert!(
            md.contains("| 1 | 10 | 0.0 | 5.0 / 50.0 | 2.0 / 0.0 | 2 |"),
            "{md}"
        );
        assert!(md.contains("| 3 | 5–30 | – | 4.0 / 0.0 | – | 1 |"), "{md}");
        assert!(md.contains("oracle (privileged)"), "{md}");
        // The paper agent's confusion matrix: rows true, columns reported.
        assert_eq!(t.confusion["paper"]["s11"]["s12"], 1);
        assert!(md.contains("|  | s11 | s12 | s31 |"), "{md}");
        assert!(md.contains("| s11 | 1 | 1 | 0 |"), "{md}");
        assert!(md.contains("| s31 | 0 | 0 | 1 |"), "{md}");
        let json: serde_json::Value = serde_json::from_str(&t.to_json()).unwrap();
        assert_eq!(json["tasks"]["box-goal"]["level"], 1);
        assert_eq!(json["levels"][0]["paper"]["robot_learning_percent"], "10");
        assert_eq!(
            json["levels"][0]["agents"]["paper"]["reproduction_error_percent"],
            5.0
        );
        assert!(json["gesture_protocol"].is_null());
        // Level 4 by the paper's protocol, beside the table.
        let protocol = GestureProtocol {
            config: GestureConfig::default(),
            training_per_letter: 4,
            held_out_per_letter: 2,
            held_out_seed: 9,
            performances: 4,
            right: 2,
            new: 1,
            wrong_letter: 1,
            error_percent: 50.0,
            confusion: [
                (
                    "A".to_string(),
                    [("A".to_string(), 2)].into_iter().collect(),
                ),
                (
                    "B".to_string(),
                    [("A".to_string(), 1), ("new".to_string(), 1)]
                        .into_iter()
                        .collect(),
                ),
            ]
            .into_iter()
            .collect(),
        };
        let t = t.with_gesture_protocol(protocol);
        let md = t.markdown(&["paper".into()]);
        assert!(
            md.contains(
                "retrieval error 50.0 % (1 below the threshold, 1 taken for another letter"
            ),
            "{md}"
        );
        assert!(md.contains("| letter | A | new |"), "{md}");
        assert!(md.contains("| B | 1 | 1 |"), "{md}");
        let json: serde_json::Value = serde_json::from_str(&t.to_json()).unwrap();
        assert_eq!(json["gesture_protocol"]["error_percent"], 50.0);
        assert_eq!(json["gesture_protocol"]["confusion"]["B"]["new"], 1);
    }
}
