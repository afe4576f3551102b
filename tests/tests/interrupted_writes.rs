//! Every file imitgym writes goes through `imitgym_sim::AtomicFile` (a temporary file beside
//! the target, synced, renamed). A writer killed half-way leaves the earlier file or the new
//! one, never a truncated one; one interrupted by SIGTERM/SIGINT also removes its temporary
//! file and ends by that signal, even when the signal lands in its rename; the temporary file
//! of a killed writer is swept by the next write.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};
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

fn start_writer(path: &Path, kib: usize) -> Child {
    let mut child = Command::new(env!("CARGO_BIN_EXE_kill_test_writer"))
        .arg(path)
        .arg(kib.to_string())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the child is in the middle of its first write.
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert_eq!(line.trim(), "writing");
    child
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
/// first chunks, the sync, the rename, between writes).
fn delay(k: usize, write: Duration) -> Duration {
    write.mul_f64(3.0 * ((k * 17) % REPETITIONS) as f64 / REPETITIONS as f64)
}

/// Runs the child writing a file of `kib` KiB `REPETITIONS` times, each ended by `signal`
/// (`KILL`, `TERM`, `INT`) after [`delay`], the file put back to generation 0 before each;
/// checks after each that the child ended by the signal, the file is whole and (but for KILL)
/// no temporary file is left; returns how many kills found a later generation (the child had
/// completed a write).
fn interrupt(signal: &str, kib: usize) -> usize {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("target.bin");
    let t0 = std::time::Instant::now();
    imitgym_sim::write_atomically(&path, generation_file(0, kib << 10)).unwrap();
    let write = t0.elapsed();
    let mut completed = 0;
    for k in 0..REPETITIONS {
        if k > 0 {
            // Back to generation 0, so that each kill tells whether the child completed a write.
            imitgym_sim::write_atomically(&path, generation_file(0, kib << 10)).unwrap();
        }
        let mut child = start_writer(&path, kib);
        std::thread::sleep(delay(k, write));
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
        assert_eq!(
            status.signal(),
            Some(number),
            "{signal} kill {k} of a {kib} KiB writer: {status:?}"
        );
        let bytes = std::fs::read(&path).unwrap();
        let generation = whole_generation(&bytes)
            .unwrap_or_else(|why| panic!("{signal} kill {k}: the file is not whole: {why}"));
        completed += usize::from(generation > 0);
        if signal == "KILL" {
            // The killed writer could not clean up: at most its one temporary file is left,
            // and the next write (the next child's) sweeps it.
            assert!(temporaries(dir.path()).len() <= 1);
        } else {
            assert_eq!(
                temporaries(dir.path()),
                Vec::<String>::new(),
                "{signal} kill {k}"
            );
        }
    }
    // The last KILL's temporary file goes with the next write.
    imitgym_sim::write_atomically(&path, generation_file(0, 16)).unwrap();
    assert_eq!(temporaries(dir.path()), Vec::<String>::new());
    println!(
        "{signal}, {kib} KiB: {REPETITIONS} kills, no truncated file, {completed} after a completed write"
    );
    completed
}

#[test]
fn sigkill_mid_write_leaves_the_old_file_or_the_new_one() {
    let completed = interrupt("KILL", LARGE_KIB);
    // Some kills landed after a write completed, some before: both outcomes were exercised.
    assert!(completed > 0 && completed < REPETITIONS, "{completed}");
}

#[test]
fn sigterm_and_sigint_mid_write_leave_a_whole_file_and_no_temporary() {
    interrupt("TERM", LARGE_KIB);
    interrupt("INT", LARGE_KIB);
}

#[test]
fn sigterm_in_the_sync_or_rename_of_small_writes_ends_the_writer_by_the_signal() {
    let completed = interrupt("TERM", SMALL_KIB);
    // Small writes complete within the delays: most signals land between or inside them.
    assert!(completed > 0, "{completed}");
}
