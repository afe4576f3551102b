//! `imitgym cache`: fill, inspect and clear the on-disk demonstration cache
//! ([`imitgym_env::cache`]).

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::Context;
use imitgym_agents::episode_seed;
use imitgym_env::{
    CacheSetting, DemonstrationCache, DemonstrationSource, Env, EnvConfig, ResetOptions,
};
use indicatif::{ProgressBar, ProgressStyle};

/// The seeds to fill the cache for.
#[derive(Debug, Clone)]
pub enum Seeds {
    /// Episode seeds `a..b`.
    Range(u64, u64),
    /// The episode seeds of `trials` trials under a benchmark seed (as `imitgym table1` and
    /// `bench agents` draw them).
    Trials { trials: usize, seed: u64 },
}

impl Seeds {
    fn list(&self) -> Vec<u64> {
        match *self {
            Seeds::Range(a, b) => (a..b).collect(),
            Seeds::Trials { trials, seed } => (0..trials).map(|k| episode_seed(seed, k)).collect(),
        }
    }
}

/// The most seeds a range of `--seeds` may hold, and the most `--trials`: 100 000, as
/// `imitgym table1 --trials` allows. Each seed is a reset of every task (about a second
/// computed): a longer range is a typo, and `0..10^12` would allocate terabytes for its list.
pub const MAX_SEEDS: u64 = 100_000;

/// Parses `A..B` (half-open), at most [`MAX_SEEDS`] seeds.
pub fn parse_range(s: &str) -> Result<(u64, u64), String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("`{s}` is not a range A..B"))?;
    let a: u64 = a.trim().parse().map_err(|e| format!("`{a}`: {e}"))?;
    let b: u64 = b.trim().parse().map_err(|e| format!("`{b}`: {e}"))?;
    if b <= a {
        return Err(format!("the range {a}..{b} is empty"));
    }
    if b - a > MAX_SEEDS {
        return Err(format!(
            "the range {a}..{b} holds {} seeds, more than the {MAX_SEEDS} allowed",
            b - a
        ));
    }
    Ok((a, b))
}

fn cache() -> anyhow::Result<DemonstrationCache> {
    DemonstrationCache::from_setting(&CacheSetting::Default).context(
        "the demonstration cache is off (IMITGYM_CACHE=off) or this platform has no cache \
         directory: set IMITGYM_CACHE to a directory",
    )
}

/// `imitgym cache build`: computes (in `workers` threads) every (task, seed) not cached yet.
pub fn build(tasks: &[String], seeds: &Seeds, workers: usize) -> anyhow::Result<()> {
    let cache = cache()?;
    let tasks = crate::bench::agents::tasks_or_builtin(tasks);
    // Every task must load before any work starts.
    for t in &tasks {
        Env::new(&EnvConfig::new(t).with_cache(CacheSetting::Off))?;
    }
    let units: Vec<(String, u64)> = tasks
        .iter()
        .flat_map(|t| seeds.list().into_iter().map(move |s| (t.clone(), s)))
        .collect();
    let workers = if workers == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        workers
    }
    .min(units.len().max(1));
    let bar = ProgressBar::new(units.len() as u64).with_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} episodes {elapsed} (eta {eta}) {msg}")
            .expect("valid template"),
    );
    let next = AtomicUsize::new(0);
    let counts = Mutex::new((0usize, 0usize, Vec::<String>::new()));
    let t0 = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                let mut envs: Vec<(String, Env)> = Vec::new();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((task, seed)) = units.get(i) else {
                        break;
                    };
                    let env = match envs.iter().position(|(t, _)| t == task) {
                        Some(k) => &mut envs[k].1,
                        None => {
                            let cfg = EnvConfig::new(task)
                                .with_cache(CacheSetting::Dir(cache.dir().to_path_buf()));
                            match Env::new(&cfg) {
                                Ok(e) => {
                                    envs.push((task.clone(), e));
                                    &mut envs.last_mut().expect("pushed").1
                                }
                                Err(e) => {
                                    counts
                                        .lock()
                                        .expect("no panic")
                                        .2
                                        .push(format!("{task}: {e}"));
                                    bar.inc(1);
                                    continue;
                                }
                            }
                        }
                    };
                    let r = env.reset(Some(*seed), ResetOptions::default());
                    let mut c = counts.lock().expect("no panic");
                    match r {
                        Err(e) => c.2.push(format!("{task} seed {seed}: {e}")),
                        Ok(_) => match env.last_demonstration_source() {
                            Some(DemonstrationSource::Disk) => c.1 += 1,
                            _ => c.0 += 1,
                        },
                    }
                    if let Some(p) = env.cache_problem() {
                        c.2.push(format!("{task} seed {seed}: {p}"));
                    }
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    let (computed, cached, failures) = counts.into_inner().expect("no panic");
    let info = cache.info()?;
    println!(
        "imitgym cache build: {} episodes ({} tasks) in {:.1} s on {workers} workers: {computed} \
         computed, {cached} already cached, {} failed",
        units.len(),
        tasks.len(),
        t0.elapsed().as_secs_f64(),
        failures.len()
    );
    for f in failures.iter().take(10) {
        println!("  {f}");
    }
    print_info(&info);
    anyhow::ensure!(failures.is_empty(), "{} episodes failed", failures.len());
    Ok(())
}

fn print_info(info: &imitgym_env::CacheInfo) {
    println!(
        "{}: {} entries, {:.1} MB (bound {:.0} MB)",
        info.dir.display(),
        info.entries,
        info.bytes as f64 / 1e6,
        info.max_bytes as f64 / 1e6
    );
}

/// `imitgym cache info`.
pub fn info() -> anyhow::Result<()> {
    print_info(&cache()?.info()?);
    Ok(())
}

/// `imitgym cache clear`.
pub fn clear() -> anyhow::Result<()> {
    let c = cache()?;
    let n = c.clear()?;
    println!("{}: removed {n} entries", c.dir().display());
    Ok(())
}
