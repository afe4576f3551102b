//! The level-4 pipeline on anyone's data (`paper::dataset` and `GestureLibrary::fit`, behind
//! `imitgym gestures fit/recognise`): labelled recordings in a `.npz` at any sampling rate,
//! held-out ones recognised, the emission floor measured on noisy recordings, and every
//! malformed file refused with an error naming its key.
//!
//! `cargo test -p imitgym-agents --test integration gesture_data:: -- --nocapture` prints the measurements.

use std::fs::File;
use std::path::Path;

use imitgym_agents::paper::dataset::{self, LabelledExample, by_label, read_gesture_npz};
use imitgym_agents::paper::gesture::{GestureConfig, GestureLibrary, encode};
use imitgym_env::Demonstrator;
use imitgym_env::gesture::{Letter, active_span};
use imitgym_sim::{Scene, Simulation};
use ndarray::{Array1, Array2};
use ndarray_npy::NpzWriter;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Performances of every letter by the benchmark's performer, `(label, time, joints)`.
fn performances(per_letter: usize, seed: u64) -> Vec<(String, Array1<f64>, Array2<f64>)> {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for letter in Letter::ALL {
        for d in Demonstrator::demonstrate_gesture(&mut sim, letter, per_letter, &mut rng).unwrap()
        {
            let g = d.gesture.unwrap();
            out.push((letter.to_string(), g.time.clone(), g.joints.clone()));
        }
    }
    out
}

/// Writes `examples` as `<label>/<index>` and `<label>/<index>/t`.
fn write(path: &Path, examples: &[(String, Array1<f64>, Array2<f64>)]) {
    let mut npz = NpzWriter::new(File::create(path).unwrap());
    let mut index = std::collections::HashMap::<&str, usize>::new();
    for (label, t, x) in examples {
        let k = index.entry(label).or_default();
        npz.add_array(format!("{label}/{k}"), x).unwrap();
        npz.add_array(format!("{label}/{k}/t"), t).unwrap();
        *k += 1;
    }
    npz.finish().unwrap();
}

fn fit(examples: &[LabelledExample], path: &Path, config: &GestureConfig) -> GestureLibrary {
    dataset::fit(&by_label(path, examples).unwrap(), config).unwrap()
}

/// Recognition of `test` against `lib`: (share recognised right with the threshold, share
/// whose best-scoring model is the right one, scores that are −∞).
fn recognition(
    lib: &GestureLibrary,
    config: &GestureConfig,
    test: &[LabelledExample],
) -> (f64, f64, usize) {
    let (mut right, mut best_right, mut infinite) = (0, 0, 0);
    for e in test {
        let enc = encode(&e.key, e.time.view(), e.channels.view(), config).unwrap();
        let r = lib.recognise(&enc, config.threshold).unwrap();
        infinite += r
            .scores
            .iter()
            .filter(|(_, s)| *s == f64::NEG_INFINITY)
            .count();
        let best = r
            .scores
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(l, _)| l.as_str());
        if r.label.as_deref() != Some(e.label.as_str()) {
            println!(
                "  {}: recognised {:?}, scores {:?}",
                e.key, r.label, r.scores
            );
        }
        right += usize::from(r.label.as_deref() == Some(e.label.as_str()));
        best_right += usize::from(best == Some(e.label.as_str()));
    }
    let n = test.len() as f64;
    (right as f64 / n, best_right as f64 / n, infinite)
}

/// Every example resampled to `rate` Hz (linear interpolation), as another recorder would give.
fn at_rate(
    examples: &[(String, Array1<f64>, Array2<f64>)],
    rate: f64,
) -> Vec<(String, Array1<f64>, Array2<f64>)> {
    examples
        .iter()
        .map(|(l, t, x)| {
            let n = ((t[t.len() - 1] - t[0]) * rate).floor() as usize + 1;
            let nt = Array1::from_iter((0..n).map(|k| t[0] + k as f64 / rate));
            let mut nx = Array2::zeros((n, x.ncols()));
            let mut j = 0;
            for (k, &tk) in nt.iter().enumerate() {
                while j + 2 < t.len() && t[j + 1] < tk {
                    j += 1;
                }
                let w = ((tk - t[j]) / (t[j + 1] - t[j])).clamp(0.0, 1.0);
                for c in 0..x.ncols() {
                    nx[(k, c)] = (1.0 - w) * x[(j, c)] + w * x[(j + 1, c)];
                }
            }
            (l.clone(), nt, nx)
        })
        .collect()
}

#[test]
fn held_out_recordings_are_recognised_at_any_sampling_rate() {
    let dir = tempfile::tempdir().unwrap();
    let (train_path, test_path) = (dir.path().join("train.npz"), dir.path().join("test.npz"));
    write(&train_path, &performances(4, 11));
    let held_out = performances(3, 12);
    let config = GestureConfig::default();
    let train = read_gesture_npz(&train_path).unwrap();
    assert_eq!(train.len(), 16);
    assert_eq!(train[0].channels.ncols(), 4);
    let lib = fit(&train, &train_path, &config);
    assert_eq!(lib.gestures.len(), 4);
    // The library survives a round trip through JSON (the models file).
    let back: GestureLibrary = serde_json::from_str(&serde_json::to_string(&lib).unwrap()).unwrap();
    assert_eq!(back, lib);
    for rate in [100.0, 60.0, 240.0] {
        write(&test_path, &at_rate(&held_out, rate));
        let test = read_gesture_npz(&test_path).unwrap();
        let (accuracy, best, infinite) = recognition(&lib, &config, &test);
        println!(
            "held out at {rate} Hz: {:.0} % recognised above the threshold, {:.0} % best-scored \
             by their own letter's models",
            100.0 * accuracy,
            100.0 * best
        );
        assert_eq!(infinite, 0);
        // Whatever the rate, each held-out performance scores best on its own letter's
        // models. Above the paper's threshold: 8 of these 12 at every rate (models of four
        // performances; the others would be new gestures, C and D at -0.35 to -0.6).
        assert_eq!(best, 1.0, "{rate} Hz");
        assert!(accuracy >= 0.5, "{rate} Hz: {accuracy}");
    }
}

#[test]
fn the_emission_floor_keeps_noisy_recordings_finite() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("train.npz");
    write(&path, &performances(4, 11));
    let train = read_gesture_npz(&path).unwrap();
    let held_out = performances(3, 12);
    let floored = GestureConfig::default();
    let bare = GestureConfig {
        emission_pseudo_count: 0.0,
        ..floored
    };
    let (lib_floored, lib_bare) = (fit(&train, &path, &floored), fit(&train, &path, &bare));
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    println!(
        "| deviation (rad) | floor 0.1: recognised, best-scored right, -inf scores | floor 0: \
         recognised, best-scored right, -inf scores |"
    );
    let mut bare_infinite_total = 0;
    // A performer's deviation from the demonstrated shape: per channel a slow sine (0.5 to
    // 1.5 Hz, random phase) of the given amplitude while drawing, which moves segmentation
    // points into quantisation levels the models never saw there. (White noise per sample,
    // or a deviation at rest, rather breaks the motion detection that cuts the drawing out of
    // a recording: 0.02 rad of white noise already left nothing recognised.)
    for sigma in [0.0, 0.05, 0.1, 0.2] {
        let noisy: Vec<_> = held_out
            .iter()
            .map(|(l, t, x)| {
                let waves: Vec<(f64, f64)> = (0..x.ncols())
                    .map(|_| {
                        (
                            rng.random_range(0.5..1.5),
                            rng.random_range(0.0..std::f64::consts::TAU),
                        )
                    })
                    .collect();
                // Only while drawing (a sin² window over the drawing's span), so that the
                // rest before and after stays still.
                let (a, b) = active_span(x.view()).unwrap();
                let mut nx = x.clone();
                for ((k, c), v) in nx.indexed_iter_mut() {
                    if (a..b).contains(&k) {
                        let (f, phase) = waves[c];
                        let w = (std::f64::consts::PI * (k - a) as f64 / (b - a) as f64).sin();
                        *v += sigma * w * w * (std::f64::consts::TAU * f * t[k] + phase).sin();
                    }
                }
                (l.clone(), t.clone(), nx)
            })
            .collect();
        write(&dir.path().join("noisy.npz"), &noisy);
        let test = read_gesture_npz(&dir.path().join("noisy.npz")).unwrap();
        let (acc_f, best_f, inf_f) = recognition(&lib_floored, &floored, &test);
        let (acc_b, best_b, inf_b) = recognition(&lib_bare, &bare, &test);
        println!(
            "| {sigma} | {:.0} %, {:.0} %, {inf_f} | {:.0} %, {:.0} %, {inf_b} |",
            100.0 * acc_f,
            100.0 * best_f,
            100.0 * acc_b,
            100.0 * best_b
        );
        assert_eq!(
            inf_f, 0,
            "with the floor no score is -inf (deviation {sigma})"
        );
        // And the right letter keeps the best score more often with it than without.
        assert!(best_f >= best_b, "deviation {sigma}: {best_f} < {best_b}");
        bare_infinite_total += inf_b;
    }
    // Without the floor an unseen symbol makes a model's likelihood zero: the floor matters.
    assert!(bare_infinite_total > 0);
}

/// The error of reading `arrays` written as a .npz, as text.
fn read_error(arrays: &[(&str, ndarray::ArrayD<f64>)]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.npz");
    let mut npz = NpzWriter::new(File::create(&path).unwrap());
    for (k, a) in arrays {
        npz.add_array(*k, a).unwrap();
    }
    npz.finish().unwrap();
    let examples = read_gesture_npz(&path);
    match examples {
        Err(e) => e.to_string(),
        Ok(examples) => match by_label(&path, &examples) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{arrays:?} was accepted"),
        },
    }
}

#[test]
fn malformed_files_are_refused_naming_the_key() {
    let x =
        || Array2::<f64>::from_shape_fn((50, 2), |(i, c)| (i * (c + 1)) as f64 * 0.01).into_dyn();
    let t = || Array1::from_iter((0..50).map(|k| k as f64 * 0.01)).into_dyn();
    let e = read_error(&[("A/0", x()), ("A/1", x()), ("A/1/t", t())]);
    assert!(e.contains("`A/0`") && e.contains("A/0/t"), "{e}");
    let short = Array1::from_iter((0..49).map(|k| k as f64 * 0.01)).into_dyn();
    let e = read_error(&[("A/0", x()), ("A/0/t", short)]);
    assert!(e.contains("`A/0/t`") && e.contains("49 time stamps"), "{e}");
    let mut nan = x();
    nan[[3, 1]] = f64::NAN;
    let e = read_error(&[("A/0", nan), ("A/0/t", t())]);
    assert!(
        e.contains("`A/0`") && e.contains("sample 3, channel 1"),
        "{e}"
    );
    let three = Array2::<f64>::zeros((50, 3)).into_dyn();
    let e = read_error(&[("A/0", x()), ("A/0/t", t()), ("B/0", three), ("B/0/t", t())]);
    assert!(e.contains("`B/0`") && e.contains("3 channels"), "{e}");
    let e = read_error(&[("A/0", x()), ("A/0/t", t())]);
    assert!(e.contains("`A/0`") && e.contains("at least 2"), "{e}");
    let mut back = t();
    back[[10]] = 0.0;
    let e = read_error(&[("A/0", x()), ("A/0/t", back)]);
    assert!(e.contains("`A/0/t`") && e.contains("increase"), "{e}");
    let e = read_error(&[("circle", x())]);
    assert!(
        e.contains("`circle`") && e.contains("<label>/<index>"),
        "{e}"
    );
    let e = read_error(&[("A/0/t", t())]);
    assert!(
        e.contains("`A/0/t`") && e.contains("without their example"),
        "{e}"
    );
    let e = read_error(&[("A/0", t()), ("A/0/t", t())]);
    assert!(e.contains("`A/0`") && e.contains("(T, C)"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("text.npz");
    std::fs::write(&path, "not a zip").unwrap();
    let e = read_gesture_npz(&path).unwrap_err().to_string();
    assert!(e.contains("not a .npz"), "{e}");
}
