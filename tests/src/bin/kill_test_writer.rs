//! A child process for `tests/tests/interrupted_writes.rs`: rewrites one large file through
//! [`imitgym_sim::write_atomically`] for ever (generation 1, 2, ...), with the `imitgym`
//! command's clean-up on SIGINT/SIGTERM, until it is killed.
//!
//! Usage: `kill_test_writer PATH KIBIBYTES`. Prints `writing` once the first write has begun.

use std::io::Write;

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(path), Some(kib)) = (args.next(), args.next()) else {
        eprintln!("usage: kill_test_writer PATH KIBIBYTES");
        std::process::exit(2);
    };
    let Ok(kib) = kib.parse::<usize>() else {
        eprintln!("KIBIBYTES: a whole number");
        std::process::exit(2);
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
                println!("writing");
                let _ = std::io::stdout().flush();
                said = true;
            }
        }
        if let Err(e) = file.commit() {
            eprintln!("{path}: {e}");
            std::process::exit(1);
        }
    }
}
