//! MuJoCo's messages go to the `log` crate (target `mujoco`), never to a `MUJOCO_LOG.TXT`, and a
//! fatal MuJoCo error is written to stderr before MuJoCo ends the process.

use std::path::Path;
use std::process::Command as Process;
use std::sync::Mutex;

use imitgym_sim::{Command, REST_POSTURE, Scene, SimError, Simulation};

/// One captured `log` record: level, target, message.
type Captured = (log::Level, String, String);

static RECORDS: Mutex<Vec<Captured>> = Mutex::new(Vec::new());

/// A `log` backend that keeps every record.
struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata<'_>) -> bool {
        true
    }
    fn log(&self, record: &log::Record<'_>) {
        let entry = (
            record.level(),
            record.target().to_string(),
            record.args().to_string(),
        );
        RECORDS
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(entry);
    }
    fn flush(&self) {}
}

fn records() -> Vec<Captured> {
    RECORDS.lock().unwrap_or_else(|e| e.into_inner()).clone()
}

const FATAL_CHILD: &str = "IMITGYM_TEST_FATAL_CHILD";

#[test]
fn a_mujoco_warning_is_a_log_record_and_no_log_file_is_written() -> Result<(), SimError> {
    log::set_logger(&Capture).expect("the only logger of this test binary");
    log::set_max_level(log::LevelFilter::Trace);
    let dir = tempfile::tempdir().expect("temporary directory");
    // The working directory is where MuJoCo's default handler would write its log file. No other
    // test of this binary depends on it.
    std::env::set_current_dir(dir.path()).expect("cd");

    let scene = Scene::builtin()?;
    let mut sim = Simulation::new(&scene);
    for _ in 0..20 {
        assert!(sim.step(Command::hold(&REST_POSTURE))?.diverged.is_none());
    }
    let loud: Vec<_> = records()
        .into_iter()
        .filter(|(level, _, _)| *level <= log::Level::Warn)
        .collect();
    assert_eq!(loud, [], "a healthy simulation warns about nothing");

    // A velocity above MuJoCo's mjMAXVAL (1e10) makes mj_step warn "bad qvel" and reset.
    let mut state = sim.state();
    state.qvel.fill(1e12);
    sim.set_state(&state)?;
    let outcome = sim.step(Command::hold(&REST_POSTURE))?;
    assert!(outcome.diverged.is_some(), "{outcome:?}");

    let got = records();
    eprintln!("captured: {got:?}");
    assert!(
        got.iter()
            .any(|(level, target, message)| *level == log::Level::Warn
                && target == "mujoco"
                && message.contains("QVEL")),
        "no `mujoco` warning about QVEL among {got:?}"
    );
    assert!(!dir.path().join("MUJOCO_LOG.TXT").exists());
    Ok(())
}

#[test]
fn a_fatal_mujoco_error_is_written_to_stderr_before_the_process_exits() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let exe = std::env::current_exe().expect("test binary");
    let out = Process::new(exe)
        .args([
            "--exact",
            "fatal_mujoco_error_in_a_child_process",
            "--ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(FATAL_CHILD, "1")
        .current_dir(dir.path())
        .output()
        .expect("run the child");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {stderr}");
    assert!(
        stderr.contains("MuJoCo error") && stderr.contains("imitgym test: fatal"),
        "stderr: {stderr}"
    );
    assert!(!Path::new(dir.path()).join("MUJOCO_LOG.TXT").exists());
}

/// Run by the test above in a child process: MuJoCo ends the process.
#[test]
#[ignore = "ends its process; run by a_fatal_mujoco_error_is_written_to_stderr_before_the_process_exits"]
fn fatal_mujoco_error_in_a_child_process() {
    if std::env::var_os(FATAL_CHILD).is_none() {
        return;
    }
    imitgym_sim::init();
    mujoco_rs::wrappers::mj_logging::log_error("imitgym test: fatal");
}
