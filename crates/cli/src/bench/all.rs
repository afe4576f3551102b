//! `imitgym bench all`: every benchmark in one run (`step`, `env`, `ik`, `hmm`, `robot`, and
//! the Python front's `python -m imitgym.bench` when `$IMITGYM_PYTHON` imports `imitgym`), and
//! one summary of the performance goals, each read off those figures: what it asks, the
//! figure, the bound, and whether it is met (`null` when the figure could not be measured
//! here, with the reason).

use std::process::Command;

use anyhow::Result;
use serde_json::{Value, json};

/// One goal read off the benchmarks' JSON.
struct Goal {
    issue: &'static str,
    goal: &'static str,
    /// Where in the combined JSON the figure is (a JSON pointer, or a description).
    figure: String,
    measured: Option<f64>,
    bound: f64,
    /// `true`: met when `measured <= bound`; `false`: when `measured >= bound`.
    at_most: bool,
    /// Why `measured` is missing, if it is.
    reason: Option<String>,
}

impl Goal {
    fn to_json(&self) -> Value {
        let met = self.measured.map(|m| {
            if self.at_most {
                m <= self.bound
            } else {
                m >= self.bound
            }
        });
        json!({
            "issue": self.issue,
            "goal": self.goal,
            "figure": self.figure,
            "measured": self.measured,
            "bound": self.bound,
            "met_when": if self.at_most { "measured <= bound" } else { "measured >= bound" },
            "met": met,
            "reason": if self.measured.is_none() { self.reason.clone() } else { None },
        })
    }
}

/// The largest of the numbers at `key` of every task of `env.resets`, and the task it is of.
fn worst_task(env: &Value, key: &str) -> (Option<f64>, String) {
    let mut worst: Option<(f64, &str)> = None;
    for (task, r) in env["resets"].as_object().into_iter().flatten() {
        if let Some(v) = r[key].as_f64()
            && worst.is_none_or(|(w, _)| v > w)
        {
            worst = Some((v, task));
        }
    }
    match worst {
        Some((v, task)) => (
            Some(v),
            format!("/env/resets/{task}/{key} (the worst task)"),
        ),
        None => (None, format!("/env/resets/*/{key}")),
    }
}

fn chain(ik: &Value, dof: u64) -> &Value {
    ik["chains"]
        .as_array()
        .and_then(|c| c.iter().find(|c| c["dof"].as_u64() == Some(dof)))
        .unwrap_or(&Value::Null)
}

fn hmm_case<'a>(hmm: &'a Value, name: &str) -> &'a Value {
    hmm["cases"]
        .as_array()
        .and_then(|c| c.iter().find(|c| c["name"] == name))
        .unwrap_or(&Value::Null)
}

/// The goals of the performance issue (#13) and of the Python issue (#10).
fn goals(all: &Value) -> Vec<Goal> {
    let (env, ik, hmm, step, py) = (
        &all["env"],
        &all["ik"],
        &all["hmm"],
        &all["step"],
        &all["python"],
    );
    let mink_reason = ik["mink_reason"].as_str().map(String::from);
    let hmmlearn_reason = hmm["hmmlearn_reason"].as_str().map(String::from);
    let python_reason = all["python_reason"].as_str().map(String::from);
    let mut goals = Vec::new();
    let (over_floor, at) = worst_task(env, "reset_over_floor");
    goals.push(Goal {
        issue: "#13.1",
        goal: "a reset with demonstrations at most 1.5x the physics of its kept pushes, every task",
        figure: at,
        measured: over_floor,
        bound: 1.5,
        at_most: true,
        reason: None,
    });
    let (worst_reset, at) = worst_task(env, "worst_reset_s");
    goals.push(Goal {
        issue: "#13.1",
        goal: "no task's reset above 1 s (s)",
        figure: at,
        measured: worst_reset,
        bound: 1.0,
        at_most: true,
        reason: None,
    });
    let (cached, at) = worst_task(env, "worst_disk_cache_reset_s");
    goals.push(Goal {
        issue: "#13.2",
        goal: "a reset served from the on-disk cache at most 5 ms (s)",
        figure: at,
        measured: cached,
        bound: 0.005,
        at_most: true,
        reason: None,
    });
    goals.push(Goal {
        issue: "#13.3",
        goal: "7-DOF QP IK tick median at least 10x mink+DAQP's, same ticks",
        figure: "/ik/mink/solvers/daqp/speedup".into(),
        measured: ik["mink"]["solvers"]["daqp"]["speedup"].as_f64(),
        bound: 10.0,
        at_most: false,
        reason: mink_reason,
    });
    goals.push(Goal {
        issue: "#13.3",
        goal: "17-DOF two-hand QP IK tick median at most 40 us",
        figure: "/ik/chains[dof=17]/tick_us/qp/median".into(),
        measured: chain(ik, 17)["tick_us"]["qp"]["median"].as_f64(),
        bound: 40.0,
        at_most: true,
        reason: None,
    });
    for dof in [7, 10, 17] {
        goals.push(Goal {
            issue: "#13.3",
            goal: "fast-path steps equal Clarabel's to 1e-8 (max |dq difference|)",
            figure: format!(
                "/ik/chains[dof={dof}]/paths/fast_path_dq_max_abs_difference_from_polished_clarabel"
            ),
            measured:
                chain(ik, dof)["paths"]["fast_path_dq_max_abs_difference_from_polished_clarabel"]
                    .as_f64(),
            bound: 1e-8,
            at_most: true,
            reason: None,
        });
    }
    for mode in ["joint_position", "joint_torque", "hand_targets"] {
        goals.push(Goal {
            issue: "#13.4",
            goal: "no allocation in an env step in steady state (the most in one step after the first)",
            figure: format!("/env/allocations_per_step/{mode}/per_step_max_after_first"),
            measured: env["allocations_per_step"][mode]["per_step_max_after_first"].as_f64(),
            bound: 0.0,
            at_most: true,
            reason: None,
        });
    }
    for (case, bound) in [("paper_baum_welch", 50.0), ("large_baum_welch", 10.0)] {
        goals.push(Goal {
            issue: "#13.5",
            goal: if case == "paper_baum_welch" {
                "Baum-Welch at the paper's size at least 50x hmmlearn's, same run"
            } else {
                "Baum-Welch, the large case, at least 10x hmmlearn's, same run"
            },
            figure: format!("/hmm/cases[name={case}]/speedup"),
            measured: hmm_case(hmm, case)["speedup"].as_f64(),
            bound,
            at_most: false,
            reason: hmmlearn_reason.clone(),
        });
    }
    goals.push(Goal {
        issue: "#13.6",
        goal: "OSMesa rendering at least 1.5x MuJoCo's Python Renderer, same scene and size",
        figure: "/step/render/speedup_over_python_renderer".into(),
        measured: step["render"]["speedup_over_python_renderer"].as_f64(),
        bound: 1.5,
        at_most: false,
        reason: step["render"]["python_renderer_reason"]
            .as_str()
            .map(String::from),
    });
    let py_single = &py["single"];
    let overhead = py_single["imitgym"]["overhead_us"]
        .as_f64()
        .zip(py_single["pure_python_mujoco_env"]["overhead_us"].as_f64())
        .map(|(ours, theirs)| ours / theirs);
    goals.push(Goal {
        issue: "#10",
        goal: "Python env.step overhead over physics at most the pure-Python MujocoEnv's (ratio)",
        figure: "/python/single/imitgym/overhead_us over /python/single/pure_python_mujoco_env/overhead_us".into(),
        measured: overhead,
        bound: 1.0,
        at_most: true,
        reason: python_reason.clone(),
    });
    goals.push(Goal {
        issue: "#10",
        goal: "the vector env at N = 2 at least 1.8x the single env (round by round)",
        figure: "/python/vector/2/ratio_to_single_paired".into(),
        measured: py["vector"]["2"]["ratio_to_single_paired"].as_f64(),
        bound: 1.8,
        at_most: false,
        reason: python_reason.clone(),
    });
    goals.push(Goal {
        issue: "#10",
        goal: "the vector env at N = 2 at least 1.5x gymnasium's AsyncVectorEnv",
        figure: "/python/vector/2/ratio_to_async".into(),
        measured: py["vector"]["2"]["ratio_to_async"].as_f64(),
        bound: 1.5,
        at_most: false,
        reason: python_reason,
    });
    goals
}

/// `python -m imitgym.bench --json` under `$IMITGYM_PYTHON`; `Err(reason)` if it cannot run.
fn python_front() -> std::result::Result<Value, String> {
    let python = super::python();
    let out = Command::new(&python)
        .args(["-m", "imitgym.bench", "--json"])
        .output()
        .map_err(|e| format!("{python} could not be started: {e}"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(format!(
            "{python} -m imitgym.bench failed (pip install ./python \"gymnasium[mujoco]\", or set \
             IMITGYM_PYTHON to an interpreter that has them): {}",
            err.lines().last().unwrap_or("").trim()
        ));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| format!("parsing its JSON: {e}"))
}

/// Runs every benchmark, then reads the goals off them. `progress`: a line on stderr as each
/// benchmark starts; `reset_seeds`: the seeds of `env`'s per-task resets, which the reset
/// goals are read from.
pub fn run(progress: bool, reset_seeds: std::ops::Range<u64>) -> Result<Value> {
    let say = |what: &str| {
        if progress {
            eprintln!("imitgym bench all: {what}");
        }
    };
    let mut all = serde_json::Map::new();
    say("step (physics, rendering against the Python renderer)");
    all.insert("step".into(), super::step::run()?);
    say("env (resets of every task, steps, allocations, vector env)");
    all.insert("env".into(), super::env::run(reset_seeds)?);
    say("ik (against mink)");
    all.insert("ik".into(), super::ik::run()?);
    say("hmm (against hmmlearn)");
    all.insert("hmm".into(), super::hmm::run()?);
    say("robot (URDF imitators)");
    all.insert("robot".into(), super::robot::run()?);
    say("the Python front (python -m imitgym.bench)");
    let (python, reason) = match python_front() {
        Ok(v) => (v, Value::Null),
        Err(why) => (Value::Null, Value::String(why)),
    };
    all.insert("python".into(), python);
    all.insert("python_reason".into(), reason);
    let all = Value::Object(all);
    let goals: Vec<Value> = goals(&all).iter().map(Goal::to_json).collect();
    let count = |met: Value| goals.iter().filter(|g| g["met"] == met).count();
    let summary = json!({
        "goals": goals.len(),
        "met": count(Value::Bool(true)),
        "not_met": count(Value::Bool(false)),
        "not_measured": count(Value::Null),
    });
    let Value::Object(mut out) = all else {
        unreachable!("built as an object above")
    };
    out.insert("benchmark".into(), "all".into());
    out.insert("summary".into(), summary);
    out.insert("goals".into(), Value::Array(goals));
    Ok(Value::Object(out))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The goals are read from where the benchmarks write their figures, and judged in the
    /// right direction; a figure that is missing is "not measured", never "met".
    #[test]
    fn goals_read_the_figures_and_judge_them() {
        let all = json!({
            "env": {
                "resets": {
                    "box-goal": {"reset_over_floor": 1.2, "worst_reset_s": 0.5,
                                 "worst_disk_cache_reset_s": 0.002},
                    "box-sequence": {"reset_over_floor": 2.0, "worst_reset_s": 3.0,
                                     "worst_disk_cache_reset_s": 0.004},
                },
                "allocations_per_step": {
                    "joint_position": {"per_step_max": 0, "per_step_max_after_first": 0},
                    "joint_torque": {"per_step_max": 0, "per_step_max_after_first": 0},
                    "hand_targets": {"per_step_max": 15, "per_step_max_after_first": 1},
                },
            },
            "ik": {
                "chains": [
                    {"dof": 7, "paths": {"fast_path_dq_max_abs_difference_from_polished_clarabel": 0.0}},
                    {"dof": 17, "tick_us": {"qp": {"median": 106.0}}},
                ],
                "mink": {"solvers": {"daqp": {"speedup": 11.7}}},
            },
            "hmm": {"cases": [{"name": "paper_baum_welch", "speedup": 30.0}],
                    "hmmlearn_reason": null},
            "step": {"render": {"speedup_over_python_renderer": null,
                                "python_renderer_reason": "no mujoco"}},
            "python": null,
            "python_reason": "no imitgym",
        });
        let goals: Vec<Value> = goals(&all).iter().map(Goal::to_json).collect();
        let find = |figure: &str| {
            goals
                .iter()
                .find(|g| g["figure"].as_str().unwrap().starts_with(figure))
                .unwrap_or_else(|| panic!("no goal reads {figure}"))
                .clone()
        };
        let floor = find("/env/resets/box-sequence/reset_over_floor");
        assert_eq!(
            (floor["measured"].as_f64(), &floor["met"]),
            (Some(2.0), &json!(false))
        );
        assert_eq!(
            find("/env/resets/box-sequence/worst_disk_cache_reset_s")["met"],
            true
        );
        assert_eq!(find("/env/allocations_per_step/joint_torque")["met"], true);
        assert_eq!(find("/env/allocations_per_step/hand_targets")["met"], false);
        assert_eq!(find("/ik/mink/solvers/daqp/speedup")["met"], true);
        assert_eq!(find("/ik/chains[dof=17]/tick_us")["met"], false);
        assert_eq!(find("/ik/chains[dof=7]/paths")["met"], true);
        // The 10-DOF chain is missing from the input: not measured, not met.
        let ten = find("/ik/chains[dof=10]/paths");
        assert!(ten["met"].is_null() && ten["measured"].is_null());
        assert_eq!(find("/hmm/cases[name=paper_baum_welch]")["met"], false);
        let render = find("/step/render");
        assert!(render["met"].is_null());
        assert_eq!(render["reason"], "no mujoco");
        assert_eq!(
            find("/python/vector/2/ratio_to_async")["reason"],
            "no imitgym"
        );
        assert_eq!(goals.len(), 17);
    }
}
