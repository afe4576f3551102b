//! The bad-input corpus (`tests/bad_inputs/`, its cases in `cases.toml`) through the `imitgym`
//! command: every file, given to the command of its kind, and every argument case (`[[cli]]`)
//! exits with code 2 and exactly one line on stderr that names the file (or the argument) and
//! the place, with no panic and no backtrace. The Rust API and Python run the same corpus
//! (`tests/tests/bad_inputs.rs`, `python/tests/test_bad_inputs.py`).

use std::path::{Path, PathBuf};
use std::process::Command;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad_inputs")
}

fn strings(v: &toml::Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect()
}

/// Runs `imitgym args`; a description of what is wrong with its outcome, if anything: not
/// exit code 2, not one line on stderr, a line that misses one of `names`, or a panic.
fn check(args: &[String], names: &[String]) -> Option<String> {
    let out = Command::new(env!("CARGO_BIN_EXE_imitgym"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    let mut wrong = Vec::new();
    if out.status.code() != Some(2) {
        wrong.push(format!("exit {:?}", out.status.code()));
    }
    if lines.len() != 1 {
        wrong.push(format!("{} lines on stderr", lines.len()));
    }
    if stderr.contains("panicked") || stderr.contains("backtrace") {
        wrong.push("a panic".into());
    }
    for n in names {
        if !stderr.contains(n.as_str()) {
            wrong.push(format!("does not name {n:?}"));
        }
    }
    (!wrong.is_empty()).then(|| format!("{}: {stderr:?}", wrong.join(", ")))
}

#[test]
fn every_bad_file_is_exit_code_2_and_one_line_naming_the_file_and_the_place() {
    let text = std::fs::read_to_string(corpus().join("cases.toml")).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let out = |name: &str| tmp.path().join(name).to_string_lossy().into_owned();
    let mut failures = Vec::new();
    let cases = doc["case"].as_array().unwrap();
    for case in cases {
        let file = case["file"].as_str().unwrap();
        let path = corpus().join(file).to_string_lossy().into_owned();
        let hands = case.get("hands").and_then(|h| h.as_str()).unwrap_or("base");
        let (png, npz, json) = (out("s.png"), out("d.npz"), out("m.json"));
        let args: Vec<String> = match file.split('/').next().unwrap() {
            "mjcf" => vec!["render", "--scene", &path, "--out", &png],
            "task" => vec!["demonstrate", "--task", &path, "--out", &npz],
            "urdf" => vec!["robot", "check", &path, "--hands", hands],
            "npz_discover" => vec!["discover", "--demos", &path],
            "npz_gestures" => vec!["gestures", "fit", "--train", &path, "--out", &json],
            other => panic!("{file}: no command for `{other}`"),
        }
        .into_iter()
        .map(String::from)
        .collect();
        let file_name = Path::new(file).file_name().unwrap().to_string_lossy();
        let mut names = strings(&case["names"]);
        names.push(file_name.into_owned());
        if let Some(why) = check(&args, &names) {
            failures.push(format!("{file}: {why}"));
        }
    }
    assert!(
        std::fs::read_dir(tmp.path()).unwrap().next().is_none(),
        "a failed command left a file behind"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    println!("{} corpus files through the CLI", cases.len());
}

#[test]
fn every_bad_argument_is_exit_code_2_and_one_line_naming_it() {
    let text = std::fs::read_to_string(corpus().join("cases.toml")).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let tmp_s = tmp.path().to_string_lossy().into_owned();
    let corpus_s = corpus().to_string_lossy().into_owned();
    let mut failures = Vec::new();
    let cases = doc["cli"].as_array().unwrap();
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let args: Vec<String> = strings(&case["args"])
            .into_iter()
            .map(|a| a.replace("{tmp}", &tmp_s).replace("{corpus}", &corpus_s))
            .collect();
        if let Some(why) = check(&args, &strings(&case["names"])) {
            failures.push(format!("{name} ({}): {why}", args.join(" ")));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    println!("{} argument cases through the CLI", cases.len());
}

/// The other side of the seed cases: the largest seed is a seed like any other.
#[test]
fn the_largest_u64_seed_demonstrates() {
    let tmp = tempfile::tempdir().unwrap();
    let task = tmp.path().join("short.toml");
    std::fs::write(
        &task,
        "id = \"short\"\nstrategy = \"s11\"\nlevel = 1\ndescription = \"one second\"\n\
         horizon_s = 1.0\ndemonstrations = 2\n",
    )
    .unwrap();
    let out = tmp.path().join("d.npz");
    let st = Command::new(env!("CARGO_BIN_EXE_imitgym"))
        .args(["demonstrate", "--seed", "18446744073709551615", "--task"])
        .arg(&task)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert!(std::fs::metadata(&out).unwrap().len() > 0);
}
