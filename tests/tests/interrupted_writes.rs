//! Every file imitgym writes goes through `imitgym_sim::AtomicFile` (a temporary file beside
//! the target, synced, renamed). A writer killed half-way leaves the earlier file or the new
//! one, never a truncated one; one interrupted by SIGTERM/SIGINT also removes its temporary
//! file and ends by that signal, even when the signal lands in its rename; the temporary file
//! of a killed writer is swept by the next write.

use std::io::{BufRead, BufReader, Lines};
use std::path::Path;
use std::process::{Child, ChildStdout, Command, Stdio};
use std::time::Duration;

use imitgym_tests::{generation_file, whole_generation};

/// Size of the file rewritten by the child (KiB): 16 MiB, large enough that a write takes
/// tens of milliseconds, so that the kills land in the middle of writes.
const LARGE_KIB: usize = 16 << 10;

/// A small file (KiB): its writes are mostly the sync and the rename, so signals land there
/// (where a clean-up racing the rename once made the writer exit by its own error instead).
const SMALL_KIB: usize = 4;

/// Kills (of each signal) per test: every one must leave a whole file.
const REPETITIONS: usize = 40;

/// A writer of a file of `kib` KiB at `path`, once it is in the middle of its first write
/// (it has said `writing`), with its output's lines; `pause`: it stays there until killed.
fn start_writer(path: &Path, kib: usize, pause: bool) -> (Child, Lines<BufReader<ChildStdout>>) {
    let mut command = Command::new(env!("CARGO_BIN_EXE_kill_test_writer"));
    command.arg(path).arg(kib.to_string());
    if pause {
        command.arg("pause");
    }
    let mut child = command.stdout(Stdio::piped()).spawn().unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    assert_eq!(lines.next().unwrap().unwrap(), "writing");
    (child, lines)
}

fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// The delay before kill `k`: spread over three writes' worth of time (`write`: one write of
/// the file measured on this machine), so that kills land at every stage of a write (the
/// first chunks, the sync, the rename, between writes). Where they land depends on the
/// machine and its load; no assertion depends on it (the stages that must be covered are
/// reached by [`kill_mid_write`] and [`kill_after_a_commit`], whatever the timing).
fn delay(k: usize, write: Duration) -> Duration {
    write.mul_f64(3.0 * ((k * 17) % REPETITIONS) as f64 / REPETITIONS as f64)
}

/// Sends `signal` (`KILL`, `TERM`, `INT`) to `child` and checks that it ended by that signal,
/// that the file at `path` is whole and (but for KILL) that no temporary file is left beside
/// it; returns the file's generation (0: no write of the child's had completed).
fn kill_and_check(signal: &str, mut child: Child, path: &Path, what: &str) -> u64 {
    let st = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(st.success());
    let status = child.wait().unwrap();
    use std::os::unix::process::ExitStatusExt;
    let number = match signal {
        "KILL" => 9,
        "TERM" => 15,
        _ => 2,
    };
    assert_eq!(status.signal(), Some(number), "{signal} {what}: {status:?}");
    let bytes = std::fs::read(path).unwrap();
    let generation = whole_generation(&bytes)
        .unwrap_or_else(|why| panic!("{signal} {what}: the file is not whole: {why}"));
    let dir = path.parent().unwrap();
    if signal == "KILL" {
        // The killed writer could not clean up: at most its one temporary file is left,
        // and the next write (the next child's) sweeps it.
        assert!(temporaries(dir).len() <= 1, "{signal} {what}");
    } else {
        assert_eq!(temporaries(dir), Vec::<String>::new(), "{signal} {what}");
    }
    generation
}

/// A kill known to land in the middle of the first write (the writer is stopped there, its
/// temporary file open): the file is still generation 0.
fn kill_mid_write(signal: &str, path: &Path, kib: usize) {
    let (child, _lines) = start_writer(path, kib, true);
    let what = format!("in the middle of a {kib} KiB write");
    assert_eq!(
        kill_and_check(signal, child, path, &what),
        0,
        "{signal} {what}"
    );
}

/// A kill known to land after the writer has put generation 1 in place (it said so; it is
/// writing generation 2 or later by then): the file is generation 1 or later.
fn kill_after_a_commit(signal: &str, path: &Path, kib: usize) {
    let (child, mut lines) = start_writer(path, kib, false);
    assert_eq!(lines.next().unwrap().unwrap(), "committed 1");
    let what = format!("after a committed {kib} KiB write");
    assert!(
        kill_and_check(signal, child, path, &what) >= 1,
        "{signal} {what}"
    );
}

/// Runs the child writing a file of `kib` KiB and ends it by `signal`: once in the middle of
/// its first write, once after a completed write, and `REPETITIONS` times after [`delay`];
/// the file is put back to generation 0 before each, and each must leave it whole (see
/// [`kill_and_check`]).
fn interrupt(signal: &str, kib: usize) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("target.bin");
    let t0 = std::time::Instant::now();
    imitgym_sim::write_atomically(&path, generation_file(0, kib << 10)).unwrap();
    let write = t0.elapsed();
    kill_mid_write(signal, &path, kib);
    imitgym_sim::write_atomically(&path, generation_file(0, kib << 10)).unwrap();
    kill_after_a_commit(signal, &path, kib);
    let mut completed = 0;
    for k in 0..REPETITIONS {
        // Back to generation 0, so that each kill tells whether the child completed a write.
        imitgym_sim::write_atomically(&path, generation_file(0, kib << 10)).unwrap();
        let (child, _lines) = start_writer(&path, kib, false);
        std::thread::sleep(delay(k, write));
        let generation = kill_and_check(signal, child, &path, &format!("kill {k}"));
        completed += usize::from(generation > 0);
    }
    // The last KILL's temporary file goes with the next write.
    imitgym_sim::write_atomically(&path, generation_file(0, 16)).unwrap();
    assert_eq!(temporaries(dir.path()), Vec::<String>::new());
    println!(
        "{signal}, {kib} KiB: a kill mid-write, one after a commit and {REPETITIONS} after \
         delays, no truncated file; {completed} of the delayed kills after a completed write"
    );
}

#[test]
fn sigkill_mid_write_leaves_the_old_file_or_the_new_one() {
    interrupt("KILL", LARGE_KIB);
}

#[test]
fn sigterm_and_sigint_mid_write_leave_a_whole_file_and_no_temporary() {
    interrupt("TERM", LARGE_KIB);
    interrupt("INT", LARGE_KIB);
}

#[test]
fn sigterm_in_the_sync_or_rename_of_small_writes_ends_the_writer_by_the_signal() {
    // Small writes are mostly their sync and rename: the delayed signals land there or
    // between writes.
    interrupt("TERM", SMALL_KIB);
}
