//! Level 4 of the paper's agent on its own (Section 5): the 16 models of the letters trained on
//! four labelled performances each, held-out performances recognised, an unseen shape falling
//! below the threshold and making a new model that then recognises it, and reproductions at
//! other speeds and amplitudes keeping the letter's shape.
//!
//! `cargo test -p imitgym-agents --test integration paper_gestures:: -- --nocapture` prints every score.

use std::sync::OnceLock;

use imitgym_agents::paper::LETTER_TRAINING_SEED;
use imitgym_agents::paper::discretise::{PAPER_INTERVALS, PAPER_SYMBOLS};
use imitgym_agents::paper::gesture::{
    Encoded, GestureConfig, GestureLibrary, GestureModels, LetterModels, drawing_trajectory,
    encode, encode_performances, letter_label, mean_extent, training_performances,
};
use imitgym_agents::paper::protocol::recognise_held_out;
use imitgym_env::gesture::{
    APPROACH_TIME, GESTURE_JOINT_INDICES, JOINT_NOISE_STD, Letter, SETTLE_TIME,
    gesture_error_percent,
};
use imitgym_hmm::PAPER_THRESHOLD;
use imitgym_sim::{REST_POSTURE, Scene};
use ndarray::{Array1, Array2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Held-out performances per letter, from a seed the training never saw.
const HELD_OUT: usize = 5;
const HELD_OUT_SEED: u64 = 77;

fn scene() -> &'static Scene {
    static SCENE: OnceLock<Scene> = OnceLock::new();
    SCENE.get_or_init(|| Scene::builtin().expect("the built-in scene loads"))
}

fn library() -> std::sync::Arc<GestureLibrary> {
    static LIB: OnceLock<LetterModels> = OnceLock::new();
    LIB.get_or_init(|| {
        LetterModels::trained(scene(), GestureConfig::default(), LETTER_TRAINING_SEED)
    })
    .get()
    .expect("the letters' models train")
}

/// Held-out performances of every letter, encoded, with their joint channels.
fn held_out() -> &'static [(Letter, Encoded, Array2<f64>)] {
    static HELD: OnceLock<Vec<(Letter, Encoded, Array2<f64>)>> = OnceLock::new();
    HELD.get_or_init(|| {
        let mut out = Vec::new();
        for (letter, performances) in
            training_performances(scene(), HELD_OUT, HELD_OUT_SEED).expect("the performer draws")
        {
            let label = letter_label(letter);
            let encoded = encode_performances(&label, &performances, &GestureConfig::default())
                .expect("the performances encode");
            for (e, g) in encoded.into_iter().zip(performances) {
                out.push((letter, e, g.joints));
            }
        }
        out
    })
}

#[test]
fn the_sixteen_models_recognise_held_out_letters() {
    let lib = library();
    assert_eq!(lib.gestures.len(), 4);
    for g in &lib.gestures {
        assert_eq!(g.channels.len(), 4, "one model per joint");
        for (m, _) in &g.channels {
            assert_eq!(
                (m.n_states(), m.n_symbols()),
                (PAPER_INTERVALS + 1, PAPER_SYMBOLS),
                "one state per segmentation point"
            );
        }
    }
    // The paper's protocol: every held-out performance recognised on its own.
    let p = recognise_held_out(
        scene(),
        &lib,
        GestureConfig::default(),
        HELD_OUT,
        HELD_OUT_SEED,
    )
    .unwrap();
    println!("{:#?}", p.confusion);
    println!(
        "held-out performances recognised wrongly: {} of {} ({:.0} %)",
        p.new + p.wrong_letter,
        p.performances,
        p.error_percent
    );
    assert_eq!(p.performances, 4 * HELD_OUT);
    for letter in Letter::ALL {
        let label = letter_label(letter);
        let right = p.confusion[&label].get(&label).copied().unwrap_or(0);
        // An episode's five performances, by majority (as the paper's agent decides).
        assert!(
            2 * right > HELD_OUT,
            "{letter}: {right} of {HELD_OUT} recognised"
        );
    }
    // Each performance on its own: the paper's threshold with four training examples lets a
    // held-out performance fall just below it now and then (never into another letter).
    assert_eq!(
        p.wrong_letter, 0,
        "a letter taken for another: {:#?}",
        p.confusion
    );
    assert!(10 * p.new <= p.performances, "{:#?}", p.confusion);
}

/// A circle drawn by the shoulder: flexion and abduction in quadrature about the rest
/// posture, the humeral rotation and elbow still, with the performer's sensor noise; still
/// for half a second before and after.
fn circle(seconds: f64, radius: f64, rng: &mut ChaCha8Rng) -> (Array1<f64>, Array2<f64>) {
    use rand::Rng;
    let rate = 100.0;
    let n = ((seconds + 1.0) * rate) as usize;
    let time = Array1::from_shape_fn(n, |i| i as f64 / rate);
    let rest: Vec<f64> = GESTURE_JOINT_INDICES
        .iter()
        .map(|&j| REST_POSTURE[j])
        .collect();
    let joints = Array2::from_shape_fn((n, 4), |(i, c)| {
        let t = (time[i] - 0.5).clamp(0.0, seconds) / seconds;
        let phase = 2.0 * std::f64::consts::PI * t;
        let noise = JOINT_NOISE_STD * (rng.random::<f64>() - 0.5) * 12f64.sqrt();
        rest[c]
            + noise
            + match c {
                0 => radius * phase.sin(),
                1 => -radius * (1.0 - phase.cos()),
                _ => 0.0,
            }
    });
    (time, joints)
}

#[test]
fn an_unseen_shape_is_new_and_its_own_model_recognises_it() {
    let lib = library();
    let cfg = GestureConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let circles: Vec<Encoded> = (0..5)
        .map(|k| {
            let (t, x) = circle(2.5 + 0.2 * k as f64, 0.25 + 0.02 * k as f64, &mut rng);
            encode(&format!("circle/{k}"), t.view(), x.view(), &cfg).unwrap()
        })
        .collect();
    for c in &circles {
        let r = lib.recognise(c, PAPER_THRESHOLD).unwrap();
        println!("circle {:?}: {:?}", c.symbols, r.scores);
        assert_eq!(r.label, None, "a circle is none of the letters: {r:?}");
    }
    // The new set of models, from four circles, recognises the fifth and no letter.
    let new = GestureModels::train("circle", &circles[..4], &cfg).unwrap();
    let mut grown = (*lib).clone();
    grown.gestures.push(new);
    let r = grown.recognise(&circles[4], PAPER_THRESHOLD).unwrap();
    println!("fifth circle with the new models: {:?}", r.scores);
    assert_eq!(r.label.as_deref(), Some("circle"), "{r:?}");
    for (letter, e, _) in held_out() {
        let before = lib.recognise(e, PAPER_THRESHOLD).unwrap().label;
        let after = grown.recognise(e, PAPER_THRESHOLD).unwrap().label;
        assert_eq!(
            after, before,
            "{letter} after the circle's models were added"
        );
    }
}

#[test]
fn reproductions_keep_the_shape_at_other_speeds_and_amplitudes() {
    let lib = library();
    let mut worst: f64 = 0.0;
    let mut nominal_worst: f64 = 0.0;
    for letter in Letter::ALL {
        let shown: Vec<(&Encoded, &Array2<f64>)> = held_out()
            .iter()
            .filter(|(l, _, _)| *l == letter)
            .map(|(_, e, j)| (e, j))
            .collect();
        let examples: Vec<Encoded> = shown.iter().map(|(e, _)| (*e).clone()).collect();
        let (range, duration) = mean_extent(&examples);
        let demos: Vec<_> = shown.iter().map(|(_, j)| j.view()).collect();
        let models = lib.get(&letter_label(letter)).unwrap();
        let mut line = format!("{letter}:");
        let mut nominal = None;
        for (speed, amplitude) in [(1.0, 1.0), (0.5, 1.0), (2.0, 1.0), (1.0, 0.8)] {
            // The amplitude about each joint's mid-range; the speed through the duration.
            let scaled: Vec<[f64; 2]> = range
                .iter()
                .map(|[lo, hi]| {
                    let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo) * amplitude);
                    [mid - half, mid + half]
                })
                .collect();
            let points = models.reproduce(&scaled).unwrap();
            let traj = drawing_trajectory(
                &REST_POSTURE,
                points.view(),
                duration / speed,
                APPROACH_TIME,
                SETTLE_TIME,
            )
            .unwrap();
            let samples = (traj.duration() * 100.0).ceil() as usize;
            let joints = Array2::from_shape_fn((samples, 4), |(k, c)| {
                traj.sample(k as f64 / 100.0).0[GESTURE_JOINT_INDICES[c]]
            });
            let e = gesture_error_percent(&demos, joints.view());
            line += &format!("  {speed}x speed, {amplitude}x amplitude: {e:.1} %");
            let base = *nominal.get_or_insert(e);
            nominal_worst = nominal_worst.max(base);
            worst = worst.max((e - base).abs());
        }
        println!("{line}");
    }
    // Speed and amplitude are free: every variant is within a point of the letter's own
    // reproduction (which is itself within the quantisation's reach of the demonstrations).
    assert!(
        worst <= 1.0,
        "a slower, faster or smaller reproduction moved {worst:.1} points"
    );
    assert!(
        nominal_worst <= 10.0,
        "a reproduction {nominal_worst:.1} % off"
    );
}
