//! A child process for `tests/tests/interrupted_writes.rs`: rewrites one large file through
//! [`imitgym_sim::write_atomically`] for ever (generation 1, 2, ...), with the `imitgym`
//! command's clean-up on SIGINT/SIGTERM, until it is killed.
//!
//! Usage: `kill_test_writer PATH KIBIBYTES [pause]`. Prints `writing` once the first write has
//! begun and `committed N` once generation N is in place (both ignored when nobody reads);
//! with `pause`, it stops after the first chunk of generation 1, its temporary file open,
//! until it is killed: a kill that is known to land in the middle of a write.

use std::io::Write;

fn say(line: &str) {
    let mut out = std::io::stdout();
    let _ = writeln!(out, "{line}");
    let _ = out.flush();
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(path), Some(kib)) = (args.next(), args.next()) else {
        eprintln!("usage: kill_test_writer PATH KIBIBYTES [pause]");
        std::process::exit(2);
    };
    let Ok(kib) = kib.parse::<usize>() else {
        eprintln!("KIBIBYTES: a whole number");
        std::process::exit(2);
    };
    let pause = match args.next().as_deref() {
        None => false,
        Some("pause") => true,
        Some(other) => {
            eprintln!("the third argument is `pause`, not `{other}`");
            std::process::exit(2);
        }
    };
    if let Err(e) = imitgym_sim::remove_temporary_files_on_signals() {
        eprintln!("{e}");
        std::process::exit(2);
    }
    let mut said = false;
    for generation in 1u64.. {
        let contents = imitgym_tests::generation_file(generation, kib << 10);
        // The write is slow enough to be interrupted: 64 kB at a time.
        let mut file = match imitgym_sim::AtomicFile::create(&path) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("{path}: {e}");
                std::process::exit(1);
            }
        };
        for chunk in contents.chunks(64 << 10) {
            if file.file().write_all(chunk).is_err() {
                std::process::exit(1);
            }
            if !said {
                say("writing");
                said = true;
                if pause {
                    // Killed here: the signal's handler runs on its own thread.
                    loop {
                        std::thread::park();
                    }
                }
            }
        }
        if let Err(e) = file.commit() {
            eprintln!("{path}: {e}");
            std::process::exit(1);
        }
        say(&format!("committed {generation}"));
    }
}
