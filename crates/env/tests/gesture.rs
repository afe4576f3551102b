//! The `gesture-letters` task's demonstrator and score (`imitgym_env::gesture`): the four
//! letters are told apart, repetitions agree, the oracle plan passes, doing nothing fails,
//! amplitude and speed are free, the demonstrator is deterministic and draws where it says.
//!
//! The demonstrations are computed once (five of each letter, seeded) and shared; each test
//! prints what it measured (`cargo test -p imitgym-env --test integration gesture:: -- --nocapture`).

use std::sync::OnceLock;

use imitgym_env::EnvError;
use imitgym_env::gesture::{
    DrawingPlane, GESTURE_JOINT_INDICES, GestureDemo, GestureVariation, JOINT_NOISE_STD, Letter,
    MAX_AMPLITUDE, MAX_SPEED, MAX_WARP, gesture_error_percent, letter_path, perform, plan_gesture,
    reproduction_plan,
};
use imitgym_sim::{
    Command, Hand, JointTrajectory, REST_POSTURE, Recorder, Recording, Scene, Simulation,
};
use ndarray::{Array2, ArrayView2, Axis, s};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Demonstrations per letter, as the task gives them.
const N_DEMOS: usize = 5;

/// The scene, loaded once. (It never uses rayon, so filling it from a worker is safe.)
fn scene() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| Scene::builtin().expect("the built-in scene loads"))
}

/// Five varied performances of `letter`, each from rest, from the seed `seed`.
fn demonstrate(letter: Letter, seed: u64) -> Vec<GestureDemo> {
    let mut sim = Simulation::new(scene());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..N_DEMOS)
        .map(|_| {
            sim.reset();
            let variation = GestureVariation::sample(&mut rng);
            perform(&mut sim, letter, &variation, &mut rng).expect("the demonstrator draws")
        })
        .collect()
}

/// The shared demonstrations, indexed by letter.
fn demos() -> &'static [Vec<GestureDemo>] {
    static DEMOS: OnceLock<Vec<Vec<GestureDemo>>> = OnceLock::new();
    DEMOS.get_or_init(|| {
        Letter::ALL
            .par_iter()
            .map(|&l| demonstrate(l, 2004 + l.index() as u64))
            .collect()
    })
}

fn views(demos: &[GestureDemo]) -> Vec<ArrayView2<'_, f64>> {
    demos.iter().map(|d| d.joints.view()).collect()
}

/// The four recorded joints of a recording, T × 4.
fn arm_joints(rec: &Recording) -> Array2<f64> {
    rec.joint_pos.select(Axis(1), &GESTURE_JOINT_INDICES)
}

/// Follows `plan` from rest, holds 1 s, and returns the whole episode's four joints.
fn follow_from_rest(plan: &JointTrajectory) -> Array2<f64> {
    let mut sim = Simulation::new(scene());
    sim.start_recording(Recorder::new());
    let out = plan.follow(&mut sim, 1.0).expect("the plan is valid");
    assert!(out.diverged.is_none());
    arm_joints(&sim.finish_recording().expect("recording"))
}

/// The oracle's whole episodes: each letter's `reproduction_plan` followed from rest.
fn reproductions() -> &'static [Array2<f64>] {
    static REPRO: OnceLock<Vec<Array2<f64>>> = OnceLock::new();
    REPRO.get_or_init(|| {
        Letter::ALL
            .par_iter()
            .map(|&l| {
                let plan = reproduction_plan(scene(), l, &REST_POSTURE).expect("plan");
                follow_from_rest(&plan)
            })
            .collect()
    })
}

#[test]
fn letters_are_told_apart() {
    let mut worst_other: f64 = 100.0;
    println!("demonstrated (rows) vs reproduced (columns) letter, % error:");
    for (i, shown) in Letter::ALL.into_iter().enumerate() {
        let d = views(&demos()[i]);
        let row: Vec<f64> = reproductions()
            .iter()
            .map(|r| gesture_error_percent(&d, r.view()))
            .collect();
        println!("{shown}: {row:5.1?}");
        for (j, &e) in row.iter().enumerate() {
            if i != j {
                assert!(
                    e > 30.0,
                    "{shown} shown, {} drawn: {e:.1} %",
                    Letter::ALL[j]
                );
                worst_other = worst_other.min(e);
            }
        }
    }
    println!("closest pair of different letters: {worst_other:.1} %");
}

#[test]
fn reproduction_plan_scores_low() {
    for (i, letter) in Letter::ALL.into_iter().enumerate() {
        let e = gesture_error_percent(&views(&demos()[i]), reproductions()[i].view());
        println!("{letter}: oracle {e:.2} %");
        assert!(e <= 5.0, "{letter}: {e:.2} %");
    }
}

#[test]
fn varied_performances_agree() {
    for (i, letter) in Letter::ALL.into_iter().enumerate() {
        let all = &demos()[i];
        let errors: Vec<f64> = (0..N_DEMOS)
            .map(|k| {
                let others: Vec<_> = (0..N_DEMOS)
                    .filter(|&o| o != k)
                    .map(|o| all[o].joints.view())
                    .collect();
                gesture_error_percent(&others, all[k].joints.view())
            })
            .collect();
        println!("{letter}: each against the other four {errors:.2?}");
        for e in errors {
            assert!(e < 10.0, "{letter}: {e:.2} %");
        }
    }
}

#[test]
fn rest_posture_scores_high() {
    let mut sim = Simulation::new(scene());
    sim.start_recording(Recorder::new());
    for _ in 0..500 {
        sim.step(Command::hold(&REST_POSTURE)).unwrap();
    }
    let still = arm_joints(&sim.finish_recording().unwrap());
    // The same with the demonstrations' sensor noise on top.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let noisy = still.mapv(|v| v + JOINT_NOISE_STD * normal(&mut rng));
    for (i, letter) in Letter::ALL.into_iter().enumerate() {
        let d = views(&demos()[i]);
        for (what, imitation) in [("still", &still), ("still + noise", &noisy)] {
            let e = gesture_error_percent(&d, imitation.view());
            println!("{letter}: {what} {e:.1} %");
            assert!(e >= 90.0, "{letter} {what}: {e:.1} %");
        }
    }
}

#[test]
fn smaller_and_faster_letter_scores_low() {
    let variation = GestureVariation {
        amplitude: 0.8,
        speed: 1.25,
        ..GestureVariation::NOMINAL
    };
    // (Shared data is fetched outside the parallel loop: a rayon worker waiting on a
    // `OnceLock` that is being filled by another parallel loop would deadlock.)
    let demos = demos();
    let errors: Vec<f64> = Letter::ALL
        .par_iter()
        .map(|&l| {
            let plan = plan_gesture(scene(), l, &variation, &REST_POSTURE).unwrap();
            gesture_error_percent(&views(&demos[l.index()]), follow_from_rest(&plan).view())
        })
        .collect();
    println!("drawn at 80 % amplitude, 1.25x speed: {errors:.2?}");
    for (l, e) in Letter::ALL.iter().zip(errors) {
        assert!(e <= 5.0, "{l}: {e:.2} %");
    }
}

#[test]
fn joint_space_amplitude_and_speed_are_free() {
    // The paper varies amplitude and speed in joint space (its HMMs are normalised in both):
    // the oracle's joints scaled by 0.6 about their mean and played 1.5 times faster.
    for (i, letter) in Letter::ALL.into_iter().enumerate() {
        let r = &reproductions()[i];
        let mean = r.mean_axis(Axis(0)).unwrap();
        let n = (r.nrows() as f64 / 1.5) as usize;
        let fast_small = Array2::from_shape_fn((n, 4), |(k, c)| {
            let x = k as f64 * 1.5;
            let a = (x.floor() as usize).min(r.nrows() - 2);
            let f = x - a as f64;
            let v = (1.0 - f) * r[(a, c)] + f * r[(a + 1, c)];
            mean[c] + 0.6 * (v - mean[c])
        });
        let e = gesture_error_percent(&views(&demos()[i]), fast_small.view());
        let e0 = gesture_error_percent(&views(&demos()[i]), r.view());
        println!("{letter}: scaled in joint space {e:.2} % (unscaled {e0:.2} %)");
        assert!(e <= 5.0 && e <= e0 + 1.0, "{letter}: {e:.2} % vs {e0:.2} %");
    }
}

#[test]
fn extreme_variation_is_drawable() {
    let variation = GestureVariation {
        amplitude: MAX_AMPLITUDE,
        speed: MAX_SPEED,
        warp: MAX_WARP,
        noise_std: JOINT_NOISE_STD,
    };
    let demos = demos();
    let errors: Vec<f64> = Letter::ALL
        .par_iter()
        .map(|&l| {
            let mut sim = Simulation::new(scene());
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            let d = perform(&mut sim, l, &variation, &mut rng).expect("drawable");
            gesture_error_percent(&views(&demos[l.index()]), d.joints.view())
        })
        .collect();
    println!("largest amplitude, speed and warp: {errors:.2?}");
    for (l, e) in Letter::ALL.iter().zip(errors) {
        assert!(e <= 10.0, "{l}: {e:.2} %");
    }
}

#[test]
fn same_seed_same_demonstration() {
    let run = |seed: u64| {
        let mut sim = Simulation::new(scene());
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let v = GestureVariation::sample(&mut rng);
        perform(&mut sim, Letter::B, &v, &mut rng).unwrap()
    };
    let (a, b, c) = (run(5), run(5), run(6));
    assert_eq!(a.variation, b.variation);
    assert_eq!(a.time, b.time);
    let bits = |d: &GestureDemo| d.joints.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b), "same seed, different joints");
    assert_eq!(a.recording, b.recording);
    assert_ne!(a.variation, c.variation);
    assert!(a.joints.shape() != c.joints.shape() || bits(&a) != bits(&c));
}

#[test]
fn hand_draws_the_letter_in_the_plane() {
    let plane = DrawingPlane::for_scene(scene()).unwrap();
    let shoulder = Simulation::new(scene())
        .shoulder_position(Hand::Right)
        .unwrap();
    assert!(
        (plane.centre[1] - shoulder[1]).abs() < 1e-9,
        "centred on the shoulder's y"
    );
    let (mut off_plane, mut off_letter, mut speed): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for (i, letter) in Letter::ALL.into_iter().enumerate() {
        let path = letter_path(letter);
        for d in &demos()[i] {
            let hands = d.recording.hand_pos.slice(s![.., 0, ..]);
            for v in d.recording.hand_vel.slice(s![.., 0, ..]).rows() {
                speed = speed.max(v.dot(&v).sqrt());
            }
            for p in hands.rows() {
                let (uv, depth) = plane.to_letter([p[0], p[1], p[2]], d.variation.amplitude);
                off_plane = off_plane.max(depth.abs());
                // Distance to the letter, in metres.
                let metres = plane.scale * d.variation.amplitude;
                off_letter = off_letter.max(distance_to_path(uv, &path) * metres);
                assert!(
                    uv[0].abs() <= 1.05 && uv[1].abs() <= 1.05,
                    "{letter}: {uv:?}"
                );
            }
        }
    }
    println!(
        "hand off the plane ≤ {:.2} mm, off the letter ≤ {:.2} mm, speed ≤ {speed:.2} m/s",
        off_plane * 1e3,
        off_letter * 1e3
    );
    assert!(off_plane < 0.01, "{off_plane} m");
    assert!(off_letter < 0.005, "{off_letter} m");
}

#[test]
fn bad_input_is_an_error() {
    let mut sim = Simulation::new(scene());
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let bad = GestureVariation {
        speed: 0.0,
        ..GestureVariation::NOMINAL
    };
    let e = perform(&mut sim, Letter::A, &bad, &mut rng).unwrap_err();
    assert!(matches!(e, EnvError::Option { .. }), "{e}");
    let mut q = REST_POSTURE;
    q[4] = f64::NAN;
    assert!(reproduction_plan(scene(), Letter::C, &q).is_err());
}

fn distance_to_path(p: [f64; 2], path: &[[f64; 2]]) -> f64 {
    path.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let t = if len2 > 0.0 {
                (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A standard normal number (Box–Muller).
fn normal(rng: &mut impl rand::Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}
