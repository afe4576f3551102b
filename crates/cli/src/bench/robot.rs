//! `imitgym bench robot`: URDF → MJCF → compiled model for the project's robots (and, with the
//! robot corpus fetched, two published 7-DOF arms with meshes, loaded a second time from the
//! mesh cache), each imitator's physics step rate under the tracker against the DB humanoid's
//! own MJCF, and the env's control step rate with each imitator reproducing against the DB
//! humanoid's.

use std::path::{Path, PathBuf};
use std::time::Instant;

use imitgym_env::base_pose::auto_base;
use imitgym_env::cache::{CacheSetting, mesh_cache_dir};
use imitgym_env::{Action, Env, EnvConfig, ImitatorSetting, ResetOptions};
use imitgym_robot::{HandSpec, Imitator, ImitatorOptions};
use imitgym_sim::{BUILTIN_MJCF, Scene, compile_world_with, hold_rest};
use serde_json::{Value, json};

/// Repetitions of each timing; the fastest is kept.
const ROUNDS: usize = 7;
/// Simulated time of each stepping run (s): 1000 physics steps.
const HOLD_S: f64 = 2.0;

fn best<T>(mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<(f64, T)> {
    let mut fastest = f64::INFINITY;
    let mut last = None;
    for _ in 0..ROUNDS {
        let t = Instant::now();
        let out = f()?;
        fastest = fastest.min(t.elapsed().as_secs_f64());
        last = Some(out);
    }
    Ok((fastest, last.expect("ROUNDS > 0")))
}

/// Physics steps per second of `mjcf` held at rest, in one run.
fn steps_per_s(mjcf: &str, timestep: f64) -> anyhow::Result<f64> {
    Ok((HOLD_S / timestep).ceil() / hold_rest(mjcf, HOLD_S)?.stepping_s)
}

/// A box-goal env reproduced by `imitator` holding its rest posture (`joint_position`
/// actions), with its action.
fn resting_env(imitator: ImitatorSetting) -> anyhow::Result<(Env, Action)> {
    let env = Env::new(&EnvConfig::new("box-goal").with_imitator(imitator))?;
    let rest = env.scene().layout().rest.clone();
    let action = Action::JointPosition(env.normalize_joint_position(&rest));
    Ok((env, action))
}

/// Control steps per second of one episode of seed 1 (the demonstrations are computed once,
/// or read from the demonstration cache, and reused).
fn env_steps_per_s(env: &mut Env, action: &Action) -> anyhow::Result<f64> {
    env.reset(Some(1), ResetOptions::default())?;
    let t = Instant::now();
    for _ in 0..env.horizon() {
        env.step(action)?;
    }
    Ok(env.horizon() as f64 / t.elapsed().as_secs_f64())
}

/// One imitator under measurement: its MJCF, its env, and the fastest rates seen.
struct Subject {
    mjcf: String,
    env: (Env, Action),
    physics: f64,
    control: f64,
}

/// Runs the benchmark on `mjcf/db_humanoid.urdf` and the test robots of `tests/fixtures`.
pub fn run() -> anyhow::Result<Value> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let fixtures = root.join("tests/fixtures");
    let robots: [(&str, PathBuf, Vec<HandSpec>, Vec<PathBuf>); 3] = [
        (
            "db_humanoid.urdf",
            root.join("mjcf/db_humanoid.urdf"),
            vec![HandSpec::at("r_hand_tip"), HandSpec::at("l_hand_tip")],
            vec![],
        ),
        (
            "arm7",
            fixtures.join("robots/arm7.urdf"),
            // The hand points of the tests and the README: the tool's tip, below the palms.
            vec![HandSpec {
                offset: [0.0, 0.0, 0.08],
                ..HandSpec::at("tool")
            }],
            vec![],
        ),
        (
            "torso2",
            fixtures.join("robots/torso2.urdf"),
            vec![
                HandSpec {
                    offset: [0.0, 0.0, -0.1],
                    ..HandSpec::at("right_palm")
                },
                HandSpec {
                    offset: [0.0, 0.0, -0.1],
                    ..HandSpec::at("left_palm")
                },
            ],
            vec![fixtures.clone()],
        ),
    ];
    // Published 7-DOF arms with meshes of their own (COLLADA, OBJ), when the robot corpus is
    // fetched (`make robot-corpus`, `IMITGYM_ROBOT_CORPUS`): each load after the first finds
    // its converted meshes in the mesh cache. Their files and hand points are the corpus'
    // (`tests/robot_corpus/corpus.toml`).
    let corpus: Vec<(&str, PathBuf, Vec<HandSpec>, Vec<PathBuf>)> =
        match std::env::var_os("IMITGYM_ROBOT_CORPUS").map(PathBuf::from) {
            Some(dir) if dir.is_dir() => {
                let manifest: toml::Table =
                    std::fs::read_to_string(root.join("tests/robot_corpus/corpus.toml"))?
                        .parse()?;
                let robots = manifest["robots"].as_array().cloned().unwrap_or_default();
                let mut out = Vec::new();
                for (name, label) in [
                    ("panda", "panda (COLLADA meshes)"),
                    ("iiwa", "iiwa (OBJ meshes)"),
                ] {
                    let r = robots
                        .iter()
                        .find(|r| r.get("name").and_then(|n| n.as_str()) == Some(name))
                        .ok_or_else(|| anyhow::anyhow!("corpus.toml has no robot {name}"))?;
                    let field = |k: &str| {
                        r.get(k)
                            .and_then(|v| v.as_str())
                            .ok_or_else(|| anyhow::anyhow!("corpus.toml: {name} has no {k}"))
                    };
                    let package = dir.join(field("package")?);
                    out.push((
                        label,
                        package.join(field("urdf")?),
                        crate::robot::hands(field("hands")?)?,
                        vec![package.join(field("package_path")?)],
                    ));
                }
                out
            }
            _ => Vec::new(),
        };
    let db_mjcf = BUILTIN_MJCF[1].1;
    let timestep = Scene::builtin()?.timestep();
    let (db_compile, _) = best(|| Ok(compile_world_with(db_mjcf)?))?;
    // The DB humanoid's own MJCF first, then each robot's.
    let mut subjects = vec![Subject {
        mjcf: db_mjcf.to_string(),
        env: resting_env(ImitatorSetting::Db)?,
        physics: 0.0,
        control: 0.0,
    }];
    let mut rows = Vec::new();
    for (name, urdf, hands, packages) in robots.into_iter().chain(corpus) {
        anyhow::ensure!(
            urdf.is_file(),
            "{} is missing: run `imitgym bench robot` from a checkout of the repository",
            urdf.display()
        );
        let mut options = ImitatorOptions {
            hands,
            packages,
            mesh_cache: mesh_cache_dir(&CacheSetting::Default),
            ..Default::default()
        };
        // Mounted where `--base auto` puts it, so that the env runs its box task.
        options.base = auto_base(&urdf, &options)?.best.base;
        let (import_s, imitator) = best(|| Ok(Imitator::from_file(&urdf, &options)?))?;
        let (compile_s, _) = best(|| Ok(compile_world_with(imitator.mjcf())?))?;
        // A second load, the meshes converted: the URDF read and written again, and compiled.
        let (load_s, _) = best(|| {
            let again = Imitator::from_file(&urdf, &options)?;
            Ok(compile_world_with(again.mjcf())?)
        })?;
        let meshes = imitator
            .model()
            .links
            .iter()
            .flat_map(|l| l.visuals.iter().chain(&l.collisions))
            .filter(|s| matches!(s.geometry, imitgym_robot::Geometry::Mesh { .. }))
            .count();
        rows.push(json!({
            "robot": name,
            "actuated_joints": imitator.actuated_joints().len(),
            "meshes": meshes,
            "urdf_to_mjcf_ms": import_s * 1e3,
            "compile_world_ms": compile_s * 1e3,
            "second_load_ms": load_s * 1e3,
        }));
        subjects.push(Subject {
            mjcf: imitator.mjcf().to_string(),
            env: resting_env(ImitatorSetting::Urdf {
                path: urdf.clone(),
                options,
            })?,
            physics: 0.0,
            control: 0.0,
        });
    }
    // Rounds over every subject in turn, the fastest of each kept: the machine's speed swings
    // between phases of seconds, and a ratio is only fair within one.
    for _ in 0..ROUNDS {
        for s in &mut subjects {
            s.physics = s.physics.max(steps_per_s(&s.mjcf, timestep)?);
            let (env, action) = &mut s.env;
            s.control = s.control.max(env_steps_per_s(env, action)?);
        }
    }
    let (db_rate, db_env_rate) = (subjects[0].physics, subjects[0].control);
    for (row, s) in rows.iter_mut().zip(&subjects[1..]) {
        row["physics_steps_per_s"] = json!(s.physics);
        row["ratio_to_db_humanoid_mjcf"] = json!(s.physics / db_rate);
        row["env_steps_per_s"] = json!(s.control);
        row["env_ratio_to_db_humanoid"] = json!(s.control / db_env_rate);
    }
    Ok(json!({
        "benchmark": "robot",
        "rounds": ROUNDS,
        "hold_s": HOLD_S,
        "db_humanoid_mjcf": {
            "compile_world_ms": db_compile * 1e3,
            "physics_steps_per_s": db_rate,
            "env_steps_per_s": db_env_rate,
        },
        "robots": rows,
    }))
}
