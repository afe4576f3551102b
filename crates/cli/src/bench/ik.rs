//! `imitgym bench ik`: one differential-IK tick and the iterations to 1 mm, on imitgym-ik's
//! analytic DB chains, in one run:
//!
//! * chains: 7 DOF (right arm), 10 DOF (trunk + right arm), 17 DOF (trunk + both arms, two
//!   hand targets), each with its default problem (`DbChain::reach_problem`: hand position
//!   tasks, posture, damping, joint position and velocity limits, hands above the table);
//! * ticks: every tick of reaching `N_TARGETS` seeded random reachable targets from rest
//!   (`imitgym_ik::workload`), timed one by one for the QP as configured by default (in-place
//!   updates, the fast path), the QP with Clarabel on every tick (in place, and rebuilt every
//!   tick) and the pseudo-inverse, in `ROUNDS` interleaved rounds; median, p99 and minimum in
//!   µs (the minimum is the figure least disturbed by other work on a shared machine); the
//!   share of ticks the fast path took, and its steps' largest difference from Clarabel's;
//! * iterations to 1 mm from rest for the QP and the pseudo-inverse, with the pseudo-inverse's
//!   joint-limit violations counted;
//! * mink (Python) on the 7-DOF arm through `scripts/bench_mink.py`, sent the chain, the problem
//!   and `MINK_TICKS` of the same ticks as JSON on stdin; ours is timed on the same ticks and
//!   `speedup` is mink's median over ours. `dq_max_abs_difference` compares mink's steps with
//!   ours on the first ticks: both solve the same QP. The interpreter is `$IMITGYM_PYTHON` or
//!   `python3`; if it cannot `import mink`, `"mink"` is `null` and `"mink_reason"` says why.
//!
//! The chains are analytic (`SerialChain`), so this runs without MuJoCo. It can later time
//! the MuJoCo DB arm instead by building the `Kinematics` from `imitgym_sim` (the workload
//! and the rest of this file take any `Kinematics`).

use std::process::Command;
use std::time::Instant;

use anyhow::{Result, bail};
use imitgym_ik::db::DbChain;
use imitgym_ik::workload::{Tick, reach_ticks, target_sets};
use imitgym_ik::{
    DEFAULT_DT, DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE, IkStatus, PseudoInverseIk,
    PseudoInverseOptions, QpIk, QpIkOptions, SerialChain, UpdateMode,
};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

/// mink's side, relative to this crate.
const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/bench_mink.py");
/// Seed of the targets.
const SEED: u64 = 2004;
/// Random reachable targets per chain.
const N_TARGETS: usize = 100;
/// Interleaved timing rounds over all ticks.
const ROUNDS: usize = 5;
/// Ticks of the 7-DOF workload sent to mink (evenly spaced), each timed `MINK_REPEATS` times.
const MINK_TICKS: usize = 300;
const MINK_REPEATS: usize = 3;
/// Ticks whose steps are compared with mink's.
const AGREEMENT_TICKS: usize = 50;
/// The goals: the 7-DOF tick median at most 50 µs and 10× mink's (mink+DAQP, the faster of
/// its solvers here); the 17-DOF two-hand tick median at most 40 µs.
const GOAL_7DOF_MEDIAN_US: f64 = 50.0;
const GOAL_SPEEDUP_OVER_MINK: f64 = 10.0;
const GOAL_17DOF_MEDIAN_US: f64 = 40.0;

/// Median, p99 and minimum of durations in µs.
fn stats(mut us: Vec<f64>) -> Value {
    us.sort_by(f64::total_cmp);
    let at = |p: f64| us[((us.len() - 1) as f64 * p).round() as usize];
    json!({ "median": at(0.5), "p99": at(0.99), "min": us[0], "n": us.len() })
}

/// Median, p99 and maximum of iteration counts.
fn counts(mut n: Vec<usize>) -> Value {
    if n.is_empty() {
        return Value::Null;
    }
    n.sort_unstable();
    let at = |p: f64| n[((n.len() - 1) as f64 * p).round() as usize];
    json!({ "median": at(0.5), "p99": at(0.99), "max": n[n.len() - 1] })
}

/// The four tick kinds of one chain (the default QP, Clarabel in place, Clarabel rebuilt, the
/// pseudo-inverse), each timed on every tick in `ROUNDS` interleaved rounds.
fn time_ticks(kind: DbChain, ticks: &[Tick]) -> Result<[Vec<f64>; 4]> {
    let mut chain = kind.chain();
    let problem = kind.reach_problem();
    let qp = |chain: &mut SerialChain, update, fast_path| {
        let options = QpIkOptions {
            update,
            fast_path,
            ..QpIkOptions::default()
        };
        QpIk::new(chain, problem.clone(), options)
    };
    let mut default = QpIk::new(&mut chain, problem.clone(), QpIkOptions::default())?;
    let mut in_place = qp(&mut chain, UpdateMode::InPlace, false)?;
    let mut rebuild = qp(&mut chain, UpdateMode::Rebuild, false)?;
    let mut pinv = PseudoInverseIk::new(&mut chain, &problem, PseudoInverseOptions::default())?;
    let mut out: [Vec<f64>; 4] = Default::default();
    for _ in 0..ROUNDS {
        for t in ticks {
            let t0 = Instant::now();
            std::hint::black_box(default.step(&mut chain, &t.q, &t.targets, DEFAULT_DT)?);
            out[0].push(t0.elapsed().as_secs_f64() * 1e6);
        }
        for t in ticks {
            let t0 = Instant::now();
            std::hint::black_box(in_place.step(&mut chain, &t.q, &t.targets, DEFAULT_DT)?);
            out[1].push(t0.elapsed().as_secs_f64() * 1e6);
        }
        for t in ticks {
            let t0 = Instant::now();
            std::hint::black_box(rebuild.step(&mut chain, &t.q, &t.targets, DEFAULT_DT)?);
            out[2].push(t0.elapsed().as_secs_f64() * 1e6);
        }
        for t in ticks {
            let t0 = Instant::now();
            std::hint::black_box(pinv.step(&mut chain, &t.q, &t.targets, DEFAULT_DT)?);
            out[3].push(t0.elapsed().as_secs_f64() * 1e6);
        }
    }
    Ok(out)
}

/// The paths the default QP's ticks took: the share on the fast path, and the largest
/// difference between a fast-path step and Clarabel's step of the same tick where Clarabel's
/// was polished onto its active set (where it was not, Clarabel's step is the interior-point
/// solution, up to ~1e-3 rad off the optimum along the null space, and the fast path's is the
/// exact optimum: those ticks are counted apart).
fn paths(kind: DbChain, ticks: &[Tick]) -> Result<Value> {
    let mut chain = kind.chain();
    let problem = kind.reach_problem();
    let mut default = QpIk::new(&mut chain, problem.clone(), QpIkOptions::default())?;
    let clarabel_only = QpIkOptions {
        fast_path: false,
        ..QpIkOptions::default()
    };
    let mut clarabel = QpIk::new(&mut chain, problem, clarabel_only)?;
    let (mut fast, mut unpolished, mut worst) = (0usize, 0usize, 0.0_f64);
    for t in ticks {
        let a = default.step(&mut chain, &t.q, &t.targets, DEFAULT_DT)?;
        if a.interior_point {
            continue;
        }
        fast += 1;
        let b = clarabel.step(&mut chain, &t.q, &t.targets, DEFAULT_DT)?;
        if !b.polished {
            unpolished += 1;
            continue;
        }
        for (x, y) in a.dq.iter().zip(&b.dq) {
            worst = worst.max((x - y).abs());
        }
    }
    Ok(json!({
        "fast_path_ticks": fast,
        "clarabel_ticks": ticks.len() - fast,
        "fast_path_share": fast as f64 / ticks.len().max(1) as f64,
        "fast_path_dq_max_abs_difference_from_polished_clarabel": worst,
        "fast_path_ticks_where_clarabel_was_not_polished": unpolished,
    }))
}

/// Iterations to 1 mm from rest for the QP and the pseudo-inverse, on every target set.
fn iterations(kind: DbChain, sets: &[Vec<Vector3<f64>>]) -> Result<Value> {
    let mut chain = kind.chain();
    let problem = kind.reach_problem();
    let mut qp = QpIk::new(&mut chain, problem.clone(), QpIkOptions::default())?;
    let mut pinv = PseudoInverseIk::new(&mut chain, &problem, PseudoInverseOptions::default())?;
    let rest = kind.rest();
    let (mut qp_its, mut qp_violating) = (Vec::new(), 0);
    let (mut pinv_its, mut pinv_violating, mut pinv_worst) = (Vec::new(), 0, 0.0_f64);
    for targets in sets {
        let s = qp.solve_to(
            &mut chain,
            targets,
            &rest,
            DEFAULT_TOLERANCE,
            DEFAULT_MAX_ITERATIONS,
        )?;
        if s.status == IkStatus::Converged {
            qp_its.push(s.iterations);
        }
        if s.max_limit_violation > 0.0 {
            qp_violating += 1;
        }
        let p = pinv.solve_to(
            &mut chain,
            targets,
            &rest,
            DEFAULT_TOLERANCE,
            DEFAULT_MAX_ITERATIONS,
        )?;
        if p.status == IkStatus::Converged {
            pinv_its.push(p.iterations);
        }
        if p.max_limit_violation > 0.0 {
            pinv_violating += 1;
        }
        pinv_worst = pinv_worst.max(p.max_limit_violation);
    }
    Ok(json!({
        "targets": sets.len(),
        "tolerance_m": DEFAULT_TOLERANCE,
        "max_iterations": DEFAULT_MAX_ITERATIONS,
        "qp": {
            "converged": qp_its.len(),
            "iterations": counts(qp_its),
            "limit_violating_reaches": qp_violating,
        },
        "pseudo_inverse": {
            "converged": pinv_its.len(),
            "iterations": counts(pinv_its),
            "limit_violating_reaches": pinv_violating,
            "worst_violation_rad": pinv_worst,
        },
    }))
}

/// The 7-DOF chain and problem as `scripts/bench_mink.py` reads them.
fn mink_spec(kind: DbChain, ticks: &[Tick]) -> Result<Value> {
    let chain = kind.chain();
    let p = kind.reach_problem();
    let (Some(posture), Some(damping), Some(joints), Some(velocity), Some(table)) = (
        p.posture.as_ref(),
        p.damping.as_ref(),
        p.joint_limits.as_ref(),
        p.velocity_limits.as_ref(),
        p.half_spaces.first(),
    ) else {
        bail!("the default problem lost a task or limit the mink side mirrors");
    };
    let v = |x: &Vector3<f64>| json!([x.x, x.y, x.z]);
    let site = &chain.sites()[0];
    Ok(json!({
        "chain": {
            "base": v(&chain.base()),
            "joints": chain.joints().iter().map(|j| json!({
                "name": j.name, "parent": j.parent, "offset": v(&j.offset),
                "axis": v(&j.axis), "lower": j.lower, "upper": j.upper,
            })).collect::<Vec<_>>(),
            "site": { "name": site.name, "joint": site.joint, "offset": v(&site.offset) },
        },
        "problem": {
            "position_weight": p.positions[0].weight,
            "position_gain": p.positions[0].gain,
            "position_lm_damping": p.positions[0].lm_damping,
            "posture_weight": posture.weights[0],
            "posture_gain": posture.gain,
            "rest": posture.rest,
            "damping_weight": damping.weight,
            "joint_limit_margin": joints.margin,
            "joint_limit_gain": joints.gain,
            "max_velocity": velocity.max_velocity[0],
            "table_height": table.offset,
            "table_margin": table.margin,
            "half_space_gain": table.gain,
        },
        "dt": DEFAULT_DT,
        "ticks": ticks.iter().map(|t| json!({ "q": t.q, "target": v(&t.targets[0]) }))
            .collect::<Vec<_>>(),
        "solvers": ["daqp", "clarabel"],
        "repeats": MINK_REPEATS,
        "agreement_ticks": AGREEMENT_TICKS,
    }))
}

/// Runs `scripts/bench_mink.py` on `spec`; `Err(reason)` if mink cannot run here.
fn run_mink(spec: &Value) -> std::result::Result<Value, String> {
    let python = super::python();
    let probe = Command::new(&python)
        .args(["-c", "import mink, mujoco, qpsolvers"])
        .output()
        .map_err(|e| format!("{python} could not be started: {e}"))?;
    if !probe.status.success() {
        let err = String::from_utf8_lossy(&probe.stderr);
        return Err(format!(
            "{python} -c \"import mink\" failed (pip install mink; or set IMITGYM_PYTHON to an \
             interpreter that has it): {}",
            err.lines().last().unwrap_or("").trim()
        ));
    }
    super::run_script(SCRIPT, spec, "pip install mink qpsolvers daqp")
}

/// mink's figures against ours on the same ticks, or the reason mink could not run.
fn mink(kind: DbChain, ticks: &[Tick]) -> Result<(Value, Value)> {
    let stride = (ticks.len() / MINK_TICKS).max(1);
    let sample: Vec<Tick> = ticks
        .iter()
        .step_by(stride)
        .take(MINK_TICKS)
        .cloned()
        .collect();
    let spec = mink_spec(kind, &sample)?;
    let theirs = match run_mink(&spec) {
        Ok(v) => v,
        Err(reason) => return Ok((Value::Null, Value::String(reason))),
    };
    // Ours on the same ticks, the same number of times, and our steps for the agreement check.
    let mut chain = kind.chain();
    let mut ik = QpIk::new(&mut chain, kind.reach_problem(), QpIkOptions::default())?;
    let mut ours_us = Vec::new();
    for _ in 0..MINK_REPEATS {
        for t in &sample {
            let t0 = Instant::now();
            std::hint::black_box(ik.step(&mut chain, &t.q, &t.targets, DEFAULT_DT)?);
            ours_us.push(t0.elapsed().as_secs_f64() * 1e6);
        }
    }
    let mut ours_dq = Vec::new();
    for t in sample.iter().take(AGREEMENT_TICKS) {
        ours_dq.push(ik.step(&mut chain, &t.q, &t.targets, DEFAULT_DT)?.dq);
    }
    let ours = stats(ours_us);
    let mut solvers = serde_json::Map::new();
    for (name, entry) in theirs["solvers"].as_object().into_iter().flatten() {
        if entry.get("error").is_some() {
            solvers.insert(name.clone(), entry.clone());
            continue;
        }
        // The script's figures are `median_us`, `min_us`; ours `median`, `min` (µs too).
        let ratio = |task: &str, stat: &str| {
            let theirs = entry[task][format!("{stat}_us")].as_f64();
            theirs.zip(ours[stat].as_f64()).map(|(t, o)| t / o)
        };
        let difference = entry["dq"]
            .as_array()
            .into_iter()
            .flatten()
            .zip(&ours_dq)
            .flat_map(|(theirs, ours)| {
                let theirs: Vec<f64> = theirs
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(Value::as_f64)
                    .collect();
                ours.iter()
                    .zip(theirs)
                    .map(|(a, b)| (a - b).abs())
                    .collect::<Vec<_>>()
            })
            .fold(0.0_f64, f64::max);
        solvers.insert(
            name.clone(),
            json!({
                "point_task_tick_us": entry["point_task"],
                "frame_task_tick_us": entry["frame_task"],
                "speedup": ratio("point_task", "median"),
                "speedup_of_minima": ratio("point_task", "min"),
                "meets_goal": ratio("point_task", "median").map(|r| r >= GOAL_SPEEDUP_OVER_MINK),
                "dq_max_abs_difference": difference,
                "dq_compared_ticks": ours_dq.len(),
            }),
        );
    }
    Ok((
        json!({
            "chain_dof": kind.dof(),
            "ticks": sample.len(),
            "repeats": MINK_REPEATS,
            "ours_qp_tick_us": ours,
            "goal_speedup": GOAL_SPEEDUP_OVER_MINK,
            "solvers": solvers,
            "versions": {
                "mink": theirs["mink"], "mujoco": theirs["mujoco"],
                "qpsolvers": theirs["qpsolvers"], "python": theirs["python"],
            },
            "note": "point_task: a mink Task subclass with error p - p* and Jacobian jacp \
                     (the same objective as ours); frame_task: mink's FrameTask with \
                     orientation cost 0, for reference. speedup = mink median / ours.",
        }),
        Value::Null,
    ))
}

/// Runs the IK benchmark.
pub fn run() -> Result<Value> {
    let mut chains = Vec::new();
    let mut mink_result = (Value::Null, Value::String("not run".into()));
    for kind in DbChain::ALL {
        let mut rng = ChaCha8Rng::seed_from_u64(SEED);
        let sets = target_sets(kind, N_TARGETS, &mut || rng.random())?;
        let ticks = reach_ticks(kind, &sets, DEFAULT_MAX_ITERATIONS)?;
        let [default, in_place, rebuild, pinv] = time_ticks(kind, &ticks)?;
        let (default, in_place, rebuild, pinv) =
            (stats(default), stats(in_place), stats(rebuild), stats(pinv));
        let ratio =
            |a: &Value, b: &Value, s: &str| a[s].as_f64().zip(b[s].as_f64()).map(|(a, b)| a / b);
        let goal_us = match kind {
            DbChain::RightArm => Some(GOAL_7DOF_MEDIAN_US),
            DbChain::TrunkBothArms => Some(GOAL_17DOF_MEDIAN_US),
            DbChain::TrunkRightArm => None,
        };
        let goal = goal_us.map(|g| {
            json!({
                "qp_median_us_at_most": g,
                "met": default["median"].as_f64().map(|m| m <= g),
            })
        });
        chains.push(json!({
            "dof": kind.dof(),
            "chain": format!("{kind:?}"),
            "hand_targets": kind.hand_sites().len(),
            "ticks": ticks.len(),
            "rounds": ROUNDS,
            "tick_us": {
                "qp": default,
                "qp_clarabel_in_place": in_place,
                "qp_clarabel_rebuild": rebuild,
                "pseudo_inverse": pinv,
            },
            "clarabel_in_place_over_qp": ratio(&in_place, &default, "median"),
            "rebuild_over_in_place": ratio(&rebuild, &in_place, "median"),
            "rebuild_over_in_place_of_minima": ratio(&rebuild, &in_place, "min"),
            "paths": paths(kind, &ticks)?,
            "goal": goal,
            "iterations_to_1mm": iterations(kind, &sets)?,
        }));
        if kind == DbChain::RightArm {
            mink_result = mink(kind, &ticks)?;
        }
    }
    Ok(json!({
        "benchmark": "ik",
        "kinematics": "imitgym-ik analytic SerialChain of the DB humanoid (no MuJoCo)",
        "seed": SEED,
        "targets_per_chain": N_TARGETS,
        "dt_s": DEFAULT_DT,
        "statistic": "per-tick wall time in µs over every tick of the reaches, timed one by one",
        "chains": chains,
        "mink": mink_result.0,
        "mink_reason": mink_result.1,
    }))
}
