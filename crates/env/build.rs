//! The demonstrator's identity for the on-disk demonstration cache: a digest of every source
//! file the demonstrations depend on (this crate, `imitgym-sim`, `imitgym-ik`, the MJCF, the
//! task specs, the lock file that pins MuJoCo's bindings, the setup script that pins MuJoCo),
//! so that a cache entry written by other code is never served. Conservative: any edit, a
//! comment too, makes new entries.

use std::path::{Path, PathBuf};

/// FNV-1a over `bytes`, from `state`.
fn fnv(mut state: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        state ^= u64::from(b);
        state = state.wrapping_mul(0x0000_0100_0000_01B3);
    }
    state
}

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn main() {
    let crate_dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let root = crate_dir.join("../..");
    let inputs = [
        crate_dir.join("src"),
        root.join("crates/sim/src"),
        root.join("crates/ik/src"),
        root.join("mjcf"),
        root.join("envs"),
        root.join("Cargo.lock"),
        root.join("scripts/setup.sh"),
    ];
    let mut all = Vec::new();
    for p in &inputs {
        println!("cargo:rerun-if-changed={}", p.display());
        if p.is_dir() {
            files(p, &mut all);
        } else if p.is_file() {
            all.push(p.clone());
        }
    }
    all.sort();
    // Two FNV-1a lanes with different offsets: 128 bits, for change detection (not security).
    let (mut a, mut b) = (0xCBF2_9CE4_8422_2325_u64, 0x6C62_272E_07BB_0142_u64);
    for p in &all {
        let rel = p
            .strip_prefix(&root)
            .unwrap_or(p)
            .to_string_lossy()
            .into_owned();
        let bytes = std::fs::read(p).unwrap_or_default();
        for chunk in [rel.as_bytes(), &[0], &bytes, &[0xFF]] {
            a = fnv(a, chunk);
            b = fnv(b, chunk);
        }
    }
    println!(
        "cargo:rustc-env=IMITGYM_DEMONSTRATOR_DIGEST={a:016x}{b:016x}-{}",
        all.len()
    );
}
