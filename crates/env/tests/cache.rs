//! The on-disk demonstration cache: a reset served from it is bit-identical to a computed one
//! (the observed demonstrations, the ground truth, the first observation and a fixed-action
//! rollout), for a manipulation and a gesture task; a corrupt, truncated, stale or
//! undecodable entry is computed again and rewritten, never trusted; `off` writes nothing;
//! the directory stays within its bound; resets served at once on rayon's threads agree; an
//! env keeps few sets in memory when it has a disk cache, up to its bound when it has none.

use std::path::{Path, PathBuf};

use imitgym_env::{
    Action, CacheSetting, DemonstrationCache, DemonstrationSource, Env, EnvConfig, GroundTruth,
    Observed, ResetOptions,
};

fn env(task: &str, cache: CacheSetting) -> Env {
    Env::new(&EnvConfig::new(task).with_cache(cache)).unwrap()
}

fn dir_setting(dir: &Path) -> CacheSetting {
    CacheSetting::Dir(dir.to_path_buf())
}

/// Everything a reset and 120 fixed-action steps show.
#[derive(Debug, PartialEq)]
struct Episode {
    /// The observed demonstrations as JSON (every f64 in its shortest round-trip form, -0.0
    /// too: equal text is equal bits).
    json: String,
    observed: Observed,
    truth: GroundTruth,
    /// The first observation and one per step, as bits.
    rollout: Vec<Vec<u64>>,
}

fn episode(env: &mut Env, seed: u64) -> Episode {
    let (first, observed) = env.reset(Some(seed), ResetOptions::default()).unwrap();
    let truth = env.ground_truth().unwrap().clone();
    let json = serde_json::to_string(&observed.demonstrations).unwrap();
    let mut obs = vec![first.to_vec().iter().map(|v| v.to_bits()).collect()];
    for k in 0..120 {
        let mut a = vec![0.0; 30];
        a[3] = (k as f64 * 0.04).sin() * 0.5;
        a[13] = -0.2;
        let step = env.step(&Action::JointPosition(a)).unwrap();
        obs.push(
            step.observation
                .to_vec()
                .iter()
                .map(|v| v.to_bits())
                .collect(),
        );
    }
    Episode {
        json,
        observed,
        truth,
        rollout: obs,
    }
}

fn entries(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    v.retain(|p| p.extension().is_some_and(|x| x == "demos"));
    v.sort();
    v
}

#[test]
fn a_reset_from_the_cache_is_bit_identical_to_a_computed_one() {
    let dir = tempfile::tempdir().unwrap();
    for (task, seed) in [("box-goal", 5), ("gesture-letters", 6)] {
        let computed = episode(&mut env(task, CacheSetting::Off), seed);
        let mut writer = env(task, dir_setting(dir.path()));
        let written = episode(&mut writer, seed);
        assert_eq!(
            writer.last_demonstration_source(),
            Some(DemonstrationSource::Computed)
        );
        assert_eq!(writer.cache_stats().misses, 1);
        let mut reader = env(task, dir_setting(dir.path()));
        let served = episode(&mut reader, seed);
        assert_eq!(
            reader.last_demonstration_source(),
            Some(DemonstrationSource::Disk),
            "{task}"
        );
        assert_eq!(reader.cache_stats().hits, 1);
        assert!(computed == written, "{task}: writing changed the episode");
        assert!(
            computed.json == served.json,
            "{task}: the demonstrations differ"
        );
        assert!(
            computed.observed == served.observed,
            "{task}: what is observed differs"
        );
        assert!(
            computed.truth == served.truth,
            "{task}: the ground truth differs"
        );
        assert!(
            computed.rollout == served.rollout,
            "{task}: the rollout differs"
        );
        // A second reset of the same env comes from memory.
        episode(&mut reader, seed);
        assert_eq!(
            reader.last_demonstration_source(),
            Some(DemonstrationSource::Memory)
        );
    }
    assert_eq!(entries(dir.path()).len(), 2);
}

/// Writes the entry of box-goal seed 3 into `dir` and returns its path.
fn one_entry(dir: &Path) -> (PathBuf, Episode) {
    let reference = episode(&mut env("box-goal", dir_setting(dir)), 3);
    let e = entries(dir);
    assert_eq!(e.len(), 1);
    (e[0].clone(), reference)
}

#[test]
fn a_damaged_entry_is_computed_again_and_rewritten() {
    let dir = tempfile::tempdir().unwrap();
    let (path, reference) = one_entry(dir.path());
    let good = std::fs::read(&path).unwrap();
    let header = 8 + 4 + 32 + 8 + 16;
    let mut undecodable = good.clone();
    // A payload that does not decode, under a checksum that matches it.
    undecodable.truncate(header + 10);
    undecodable[44..52].copy_from_slice(&10u64.to_le_bytes());
    let sum = xxhash_rust::xxh3::xxh3_128(&undecodable[header..]).to_le_bytes();
    undecodable[52..68].copy_from_slice(&sum);
    let damages: Vec<(&str, Vec<u8>)> = vec![
        ("corrupt", {
            let mut b = good.clone();
            let k = b.len() - 100;
            b[k] ^= 0x40;
            b
        }),
        ("truncated", good[..good.len() / 2].to_vec()),
        ("truncated", good[..20].to_vec()),
        ("stale", {
            let mut b = good.clone();
            b[8..12].copy_from_slice(&0u32.to_le_bytes());
            b
        }),
        ("not a demonstration cache entry", {
            let mut b = good.clone();
            b[0] = b'X';
            b
        }),
        ("does not decode", undecodable),
    ];
    for (why, bytes) in damages {
        std::fs::write(&path, &bytes).unwrap();
        let mut e = env("box-goal", dir_setting(dir.path()));
        let again = episode(&mut e, 3);
        assert_eq!(
            e.last_demonstration_source(),
            Some(DemonstrationSource::Computed),
            "{why}: a damaged entry was trusted"
        );
        assert_eq!(e.cache_stats().invalid, 1, "{why}");
        assert!(
            e.cache_problem().is_some_and(|p| p.contains(why)),
            "{why}: {:?}",
            e.cache_problem()
        );
        assert!(again == reference, "{why}: the recomputed episode differs");
        assert_eq!(std::fs::read(&path).unwrap(), good, "{why}: not rewritten");
        let mut served = env("box-goal", dir_setting(dir.path()));
        episode(&mut served, 3);
        assert_eq!(
            served.last_demonstration_source(),
            Some(DemonstrationSource::Disk),
            "{why}: the rewritten entry is served"
        );
    }
}

#[test]
fn off_writes_nothing_and_the_directory_keeps_its_bound() {
    let dir = tempfile::tempdir().unwrap();
    let mut off = env("box-goal", CacheSetting::Off);
    off.reset(Some(1), ResetOptions::default()).unwrap();
    assert!(off.disk_cache().is_none());
    assert_eq!(off.cache_stats(), Default::default());

    let (first, _) = one_entry(dir.path());
    let size = std::fs::metadata(&first).unwrap().len();
    // The first entry is the older one, by an hour.
    let hour_ago = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
    std::fs::File::options()
        .write(true)
        .open(&first)
        .unwrap()
        .set_modified(hour_ago)
        .unwrap();
    let bounded = DemonstrationCache::new(dir.path()).with_max_bytes(size * 3 / 2);
    let mut e = env("box-goal", CacheSetting::Off);
    e.use_disk_cache(Some(bounded.clone()));
    // Temporary files of writers: one of a process that has ended (a PID beyond the kernel's
    // limit), swept when the next entry is stored; one of a live process (PID 1), kept, by
    // the store and by `clear`.
    let dead = dir.path().join(".0123abcd.demos.4194304999.7.tmp");
    let live = dir.path().join(".0123abcd.demos.1.0.tmp");
    std::fs::write(&dead, b"half an entry").unwrap();
    std::fs::write(&live, b"an entry being written").unwrap();
    e.reset(Some(4), ResetOptions::default()).unwrap();
    assert!(!dead.exists() || !Path::new("/proc/self").exists());
    assert!(live.exists());
    assert_eq!(e.cache_stats().misses, 1);
    let left = entries(dir.path());
    assert_eq!(left.len(), 1, "{left:?}");
    assert_ne!(left[0], first, "the oldest entry goes first");
    let info = bounded.info().unwrap();
    assert_eq!(info.entries, 1);
    assert!(info.bytes <= size * 3 / 2);
    assert_eq!(bounded.clear().unwrap(), 1);
    assert!(entries(dir.path()).is_empty());
    assert!(
        live.exists(),
        "another process's entry in the making is left to it"
    );
    // Nothing else: no temporary file of this process's stores is left behind.
    let mut rest: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    rest.sort();
    assert_eq!(rest, [live.file_name().unwrap()]);
}

/// Resets served from the cache on rayon's threads, many at once (as the benchmark harness
/// runs episodes), each entry's demonstrations decoded on rayon's threads too: every reset is
/// a hit and gives what a reset on one thread gives.
#[test]
fn resets_from_the_cache_run_at_once_on_rayons_threads() {
    const TASK_NEST: &str = "box-goal";
    use rayon::prelude::*;
    let dir = tempfile::tempdir().unwrap();
    let seeds: Vec<u64> = (0..4).collect();
    let mut writer = env(TASK_NEST, dir_setting(dir.path()));
    let expected: Vec<String> = seeds
        .iter()
        .map(|&s| {
            let (_, observed) = writer.reset(Some(s), ResetOptions::default()).unwrap();
            serde_json::to_string(&observed.demonstrations).unwrap()
        })
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    for _ in 0..3 {
        let got: Vec<(u64, String, u64)> = pool.install(|| {
            (0..24)
                .into_par_iter()
                .map(|k| {
                    let seed = seeds[k % seeds.len()];
                    let mut e = env(TASK_NEST, dir_setting(dir.path()));
                    let (_, observed) = e.reset(Some(seed), ResetOptions::default()).unwrap();
                    let json = serde_json::to_string(&observed.demonstrations).unwrap();
                    (seed, json, e.cache_stats().hits)
                })
                .collect()
        });
        for (seed, json, hits) in got {
            assert_eq!(hits, 1, "seed {seed}");
            assert!(json == expected[seed as usize], "seed {seed}");
        }
    }
}

/// With an on-disk cache an env keeps in memory only the last [`DEMONSTRATION_CACHE_WITH_DISK`]
/// sets the disk holds (a seed seen before further back is read from disk, the same
/// demonstrations); sets the disk could not take, and every set when there is no disk cache,
/// up to [`DEMONSTRATION_CACHE`], the oldest dropped first.
#[test]
fn an_env_with_a_disk_cache_keeps_few_sets_in_memory() {
    use imitgym_env::{DEMONSTRATION_CACHE, DEMONSTRATION_CACHE_WITH_DISK};
    let dir = tempfile::tempdir().unwrap();
    // A file where the cache directory should be: every write fails.
    let unwritable = dir.path().join("a-file");
    std::fs::write(&unwritable, b"not a directory").unwrap();
    let seeds = 40..40 + DEMONSTRATION_CACHE_WITH_DISK as u64 + 1;
    let mut disk = env("gesture-letters", dir_setting(&dir.path().join("cache")));
    let mut failing = env("gesture-letters", dir_setting(&unwritable));
    let mut off = env("gesture-letters", CacheSetting::Off);
    let mut first = Vec::new();
    for s in seeds.clone() {
        let (_, o) = disk.reset(Some(s), ResetOptions::default()).unwrap();
        first.push(o.demonstrations.clone());
        failing.reset(Some(s), ResetOptions::default()).unwrap();
        off.reset(Some(s), ResetOptions::default()).unwrap();
    }
    assert_eq!(
        failing.cache_stats().write_errors,
        seeds.clone().count() as u64
    );
    let (_, again) = disk
        .reset(Some(seeds.start), ResetOptions::default())
        .unwrap();
    assert_eq!(
        disk.last_demonstration_source(),
        Some(DemonstrationSource::Disk)
    );
    assert!(again.demonstrations == first[0]);
    let (_, last) = disk
        .reset(Some(seeds.end - 1), ResetOptions::default())
        .unwrap();
    assert_eq!(
        disk.last_demonstration_source(),
        Some(DemonstrationSource::Memory)
    );
    assert!(last.demonstrations == first[first.len() - 1]);
    for e in [&mut failing, &mut off] {
        e.reset(Some(seeds.start), ResetOptions::default()).unwrap();
        assert_eq!(
            e.last_demonstration_source(),
            Some(DemonstrationSource::Memory)
        );
    }
    // Past its bound the oldest is dropped first: performed again, the same demonstrations,
    // while the newest are still in memory.
    let fresh = 100..100 + DEMONSTRATION_CACHE as u64 - 2;
    for s in fresh.clone() {
        off.reset(Some(s), ResetOptions::default()).unwrap();
    }
    // Made: seeds.start and the two after it, then `fresh`: one over the bound, so the oldest,
    // seeds.start, went (being asked for again did not make it newer).
    off.reset(Some(seeds.start + 1), ResetOptions::default())
        .unwrap();
    assert_eq!(
        off.last_demonstration_source(),
        Some(DemonstrationSource::Memory)
    );
    let (_, redone) = off
        .reset(Some(seeds.start), ResetOptions::default())
        .unwrap();
    assert_eq!(
        off.last_demonstration_source(),
        Some(DemonstrationSource::Computed)
    );
    assert!(redone.demonstrations == first[0]);
    off.reset(Some(fresh.end - 1), ResetOptions::default())
        .unwrap();
    assert_eq!(
        off.last_demonstration_source(),
        Some(DemonstrationSource::Memory)
    );
}
