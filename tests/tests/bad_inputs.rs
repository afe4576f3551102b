//! The bad-input corpus (`tests/bad_inputs/`, its cases in `cases.toml`) through the Rust API:
//! every file gives an error of the variant its case names, whose message names the place;
//! nothing panics. The CLI and Python run the same corpus (`crates/cli/tests/bad_inputs.rs`,
//! `python/tests/test_bad_inputs.py`). Also: every file of the corpus has a case, and
//! `generate.py` reproduces the generated files.

use std::path::{Path, PathBuf};

use imitgym_robot::{HandSpec, Imitator, ImitatorOptions};

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("bad_inputs")
}

/// The reader directories of the corpus.
const KINDS: [&str; 5] = ["mjcf", "task", "urdf", "npz_discover", "npz_gestures"];

struct Case {
    file: String,
    error: String,
    names: Vec<String>,
    hands: String,
}

fn cases() -> Vec<Case> {
    let text = std::fs::read_to_string(corpus().join("cases.toml")).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    doc["case"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| Case {
            file: c["file"].as_str().unwrap().to_string(),
            error: c["error"].as_str().unwrap().to_string(),
            names: c["names"]
                .as_array()
                .unwrap()
                .iter()
                .map(|n| n.as_str().unwrap().to_string())
                .collect(),
            hands: c
                .get("hands")
                .and_then(|h| h.as_str())
                .unwrap_or("base")
                .to_string(),
        })
        .collect()
}

/// The variant of an error from its Debug text (`Sim(MissingName { .. })` → `MissingName`).
fn variant(debug: &str) -> String {
    let inner = ["Sim(", "Env("]
        .iter()
        .find_map(|w| debug.strip_prefix(w))
        .unwrap_or(debug);
    inner
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect()
}

/// Runs the reader of `case`'s kind: the error's variant and message, or `None` if it was
/// accepted.
fn read(case: &Case) -> Option<(String, String)> {
    let path = corpus().join(&case.file);
    let kind = case.file.split('/').next().unwrap();
    fn out<T, E: std::fmt::Debug + std::fmt::Display>(r: Result<T, E>) -> Option<(String, String)> {
        r.err().map(|e| (variant(&format!("{e:?}")), e.to_string()))
    }
    match kind {
        "mjcf" => out(imitgym_sim::Scene::from_file(&path)),
        "task" => out(imitgym_env::TaskSpec::load(path.to_str().unwrap())),
        "urdf" => out(Imitator::from_file(
            &path,
            &ImitatorOptions {
                hands: vec![HandSpec::at(case.hands.as_str())],
                ..Default::default()
            },
        )),
        "npz_discover" => out(imitgym_env::read_events_npz(&path)),
        "npz_gestures" => out(imitgym_agents::paper::dataset::read_gesture_npz(&path)),
        other => panic!("{}: no reader for `{other}`", case.file),
    }
}

#[test]
fn every_bad_input_is_a_typed_error_naming_the_place() {
    let cases = cases();
    let mut failures = Vec::new();
    for case in &cases {
        let outcome = std::panic::catch_unwind(|| read(case));
        match outcome {
            Err(_) => failures.push(format!("{}: panicked", case.file)),
            Ok(None) => failures.push(format!("{}: accepted", case.file)),
            Ok(Some((variant, message))) => {
                if variant != case.error {
                    failures.push(format!(
                        "{}: {variant}, expected {}: {message}",
                        case.file, case.error
                    ));
                }
                for n in &case.names {
                    if !message.contains(n.as_str()) {
                        failures.push(format!("{}: {message:?} does not name {n:?}", case.file));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    println!(
        "{} corpus cases, all typed errors naming the place",
        cases.len()
    );
}

#[test]
fn every_corpus_file_has_a_case_and_every_case_a_file() {
    let cases = cases();
    let listed: std::collections::BTreeSet<&str> = cases.iter().map(|c| c.file.as_str()).collect();
    assert_eq!(listed.len(), cases.len(), "a file listed twice");
    let mut on_disk = std::collections::BTreeSet::new();
    for kind in KINDS {
        for e in std::fs::read_dir(corpus().join(kind)).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if name != "README.md" {
                on_disk.insert(format!("{kind}/{name}"));
            }
        }
    }
    let listed: std::collections::BTreeSet<String> = listed.iter().map(|s| s.to_string()).collect();
    assert_eq!(listed, on_disk);
}

#[test]
fn generate_py_reproduces_the_generated_files() {
    let dir = tempfile::tempdir().unwrap();
    let st = std::process::Command::new("python3")
        .arg(corpus().join("generate.py"))
        .arg(dir.path())
        .output()
        .expect("python3 runs the generator");
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let mut n = 0;
    for kind in ["mjcf", "task", "npz_discover", "npz_gestures"] {
        for e in std::fs::read_dir(dir.path().join(kind)).unwrap() {
            let e = e.unwrap();
            let name = format!("{kind}/{}", e.file_name().to_string_lossy());
            let fresh = std::fs::read(e.path()).unwrap();
            let checked_in = std::fs::read(corpus().join(&name))
                .unwrap_or_else(|_| panic!("{name}: generated but not checked in"));
            assert!(
                fresh == checked_in,
                "{name}: differs from what generate.py writes"
            );
            n += 1;
        }
    }
    assert!(n > 40, "{n}");
}
