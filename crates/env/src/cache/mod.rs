//! The on-disk demonstration cache.
//!
//! An episode's demonstrations are a pure function of the task spec, the seed, the scene and
//! the code that demonstrates them, and they are most of an episode's cost (a reset performs
//! five demonstrations in MuJoCo; the episode after it is a few hundredths of a second). The
//! cache stores them, after the first reset of a (task, seed), under a directory shared by
//! every process:
//!
//! - **Where**: `IMITGYM_CACHE` (a directory; `off` turns the cache off), else the platform's
//!   cache directory ([`default_cache_dir`]: `$XDG_CACHE_HOME/imitgym` or
//!   `~/.cache/imitgym` on Linux, `~/Library/Caches/imitgym` on macOS,
//!   `%LOCALAPPDATA%\imitgym` on Windows). [`EnvConfig::cache`](crate::EnvConfig::cache)
//!   overrides both ([`CacheSetting`]).
//! - **Key**: SHA-256 of the entry format ([`CACHE_FORMAT`]), the demonstrator's identity
//!   ([`DEMONSTRATOR_DIGEST`]: a digest, made at build time, of every source file the
//!   demonstrations depend on, MuJoCo's pins included), the task spec and the seed. Only the
//!   built-in scene is cached ([`Scene::is_builtin`](imitgym_sim::Scene::is_builtin)): a
//!   scene loaded from files could change under the same name.
//! - **Verified on read**: an entry carries its format, its key, its length and a checksum of
//!   its payload (xxh3-128); one that does not match, or does not decode, is computed again and
//!   rewritten, never trusted.
//! - **Written atomically**: to a temporary file beside it, then renamed; two processes
//!   writing the same entry write the same bytes.
//! - **Bounded**: after each write, the oldest entries (by modification time) are removed
//!   until the directory holds at most [`DEFAULT_CACHE_MAX_BYTES`] (or the bound given).
//!
//! A failed read is a miss and a failed write is counted ([`CacheStats`]), never an error of
//! the reset: the cache can only make a reset faster, not different. `tests/cache.rs` checks
//! that a reset served from it is bit-identical to a computed one (observations, ground truth
//! and a rollout), and that corrupt, truncated and stale entries are recomputed.

pub(crate) mod codec;

use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::env::Demonstrated;
use crate::error::EnvError;
use crate::task::TaskSpec;

/// The version of the entry format (the private `codec` module: little-endian, length-prefixed,
/// every float as its bits); entries of another format are stale. Format 2 stores a
/// recording's positions and the time step its velocities and accelerations derive from (they
/// are the recorder's finite differences, recomputed on reading by the same function, bit for
/// bit); derivatives that are not exactly that are stored as they are. Format 3 prefixes each
/// demonstration (observed, and its truth) with its length in bytes, so that a read decodes
/// the five at once.
pub const CACHE_FORMAT: u32 = 3;

/// The demonstrator's identity: a digest, made by `build.rs`, of the sources of this crate,
/// `imitgym-sim` and `imitgym-ik`, the MJCF, the task specs, `Cargo.lock` and
/// `scripts/setup.sh` (which pins MuJoCo).
pub const DEMONSTRATOR_DIGEST: &str = env!("IMITGYM_DEMONSTRATOR_DIGEST");

/// The default bound on the cache's size: 4 GiB (`IMITGYM_CACHE_MAX_MB` sets another). An
/// episode's demonstrations take 0.63 MB (a gesture) to 1.95 MB (five recordings of boxes at
/// 60 Hz and of 30 joints, 2 hands and 6 contact pairs at 100 Hz; box-sequence seed 0 and
/// gesture-letters seed 0; format 3 adds 80 bytes), so a 50-seed Table 1 (350 episodes)
/// takes about 0.6 GB.
pub const DEFAULT_CACHE_MAX_BYTES: u64 = 4 << 30;

thread_local! {
    /// The bytes of the entry last read on this thread, kept for the next read whichever env
    /// makes it: an entry is about 2 MB, and a buffer grown afresh for every env faults in
    /// 480 new pages (about 1 ms on the reference machine) on its first read.
    static READ_BUFFER: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The largest [`READ_BUFFER`] kept after a read (a larger one is freed): 16 MiB, eight times
/// the largest built-in task's entries, so a user's long task does not pin its memory.
const READ_BUFFER_KEPT: usize = 16 << 20;

/// The first bytes of every entry.
const MAGIC: &[u8; 8] = b"IMGDEMO\0";
/// The extension of entries.
const EXTENSION: &str = "demos";
/// Magic, format, key, payload length, payload checksum.
const HEADER_LEN: usize = 8 + 4 + 32 + 8 + 16;

/// The payload's checksum: xxh3-128, which reads several GB/s (a SHA-256 of a 5.6 MB entry
/// took longer than decoding it); it detects corruption, the key (SHA-256) names the entry.
fn checksum(payload: &[u8]) -> [u8; 16] {
    xxhash_rust::xxh3::xxh3_128(payload).to_le_bytes()
}

/// Where an env keeps demonstrations between processes.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum CacheSetting {
    /// `IMITGYM_CACHE` if set (`off` for none), else [`default_cache_dir`].
    #[default]
    Default,
    /// No on-disk cache.
    Off,
    /// This directory.
    Dir(PathBuf),
}

impl CacheSetting {
    /// The directory this setting means, `None` for no cache.
    pub fn resolve(&self) -> Option<PathBuf> {
        match self {
            CacheSetting::Off => None,
            CacheSetting::Dir(d) => Some(d.clone()),
            CacheSetting::Default => match std::env::var_os("IMITGYM_CACHE") {
                Some(v) if v == "off" || v.is_empty() => None,
                Some(v) => Some(PathBuf::from(v)),
                None => default_cache_dir(),
            },
        }
    }
}

/// Where imitators' converted meshes are kept (`imitgym_robot::ImitatorOptions::mesh_cache`):
/// `meshes` in the directory `setting` means (the entries' clean-up leaves it alone), `None`
/// when it means none (the robot crate then uses its temporary directory).
pub fn mesh_cache_dir(setting: &CacheSetting) -> Option<PathBuf> {
    setting.resolve().map(|d| d.join("meshes"))
}

/// The platform's cache directory for imitgym, if the platform has one.
pub fn default_cache_dir() -> Option<PathBuf> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    if cfg!(target_os = "windows") {
        return var("LOCALAPPDATA").map(|d| d.join("imitgym"));
    }
    if cfg!(target_os = "macos") {
        return var("HOME").map(|h| h.join("Library/Caches/imitgym"));
    }
    var("XDG_CACHE_HOME")
        .or_else(|| var("HOME").map(|h| h.join(".cache")))
        .map(|d| d.join("imitgym"))
}

/// How the demonstrations of a reset were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DemonstrationSource {
    /// From the env's in-memory cache (an earlier reset with the same seed).
    Memory,
    /// From the on-disk cache.
    Disk,
    /// Performed by the demonstrator now.
    Computed,
}

/// What an env's on-disk cache did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CacheStats {
    /// Resets served from disk.
    pub hits: u64,
    /// Resets with no entry on disk.
    pub misses: u64,
    /// Entries found but not trusted (corrupt, truncated, stale): computed again.
    pub invalid: u64,
    /// Entries that could not be written (the reset went on).
    pub write_errors: u64,
}

/// What [`DemonstrationCache::info`] finds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CacheInfo {
    /// The directory.
    pub dir: PathBuf,
    /// Entries in it.
    pub entries: usize,
    /// Their total size.
    pub bytes: u64,
    /// The size bound.
    pub max_bytes: u64,
}

/// The result of looking an entry up.
pub(crate) enum Lookup {
    Hit(Box<Demonstrated>),
    Miss,
    Invalid(String),
}

/// An on-disk demonstration cache in one directory (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DemonstrationCache {
    dir: PathBuf,
    max_bytes: u64,
}

impl DemonstrationCache {
    /// The cache in `dir` (created on the first write), bounded by
    /// [`DEFAULT_CACHE_MAX_BYTES`].
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        DemonstrationCache {
            dir: dir.into(),
            max_bytes: DEFAULT_CACHE_MAX_BYTES,
        }
    }

    /// The cache of `setting`, if it means one, bounded by `IMITGYM_CACHE_MAX_MB` (megabytes)
    /// when that is set to a number, else by [`DEFAULT_CACHE_MAX_BYTES`].
    pub fn from_setting(setting: &CacheSetting) -> Option<Self> {
        let bound = std::env::var("IMITGYM_CACHE_MAX_MB")
            .ok()
            .and_then(|v| v.trim().parse::<u64>().ok())
            .map_or(DEFAULT_CACHE_MAX_BYTES, |mb| mb.saturating_mul(1_000_000));
        setting
            .resolve()
            .map(|d| Self::new(d).with_max_bytes(bound))
    }

    /// This cache with another size bound.
    pub fn with_max_bytes(mut self, max_bytes: u64) -> Self {
        self.max_bytes = max_bytes;
        self
    }

    /// Its directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The key of `spec`'s demonstrations for `seed`.
    pub(crate) fn key(spec: &TaskSpec, seed: u64) -> [u8; 32] {
        let mut h = Sha256::new();
        h.update(MAGIC);
        h.update(CACHE_FORMAT.to_le_bytes());
        h.update(DEMONSTRATOR_DIGEST.as_bytes());
        h.update(env!("CARGO_PKG_VERSION").as_bytes());
        // Debug prints every field, floats in their shortest exact form.
        h.update(format!("{spec:?}").as_bytes());
        h.update(seed.to_le_bytes());
        h.finalize().into()
    }

    fn path(&self, key: &[u8; 32]) -> PathBuf {
        self.dir.join(format!("{}.{EXTENSION}", hex(key)))
    }

    /// Reads and verifies the entry of `key`, reading the file into the calling thread's
    /// [`READ_BUFFER`].
    pub(crate) fn load(&self, key: &[u8; 32]) -> Lookup {
        // Taken out, not borrowed, for the read: the decoding runs on rayon's threads, and a
        // rayon thread waiting on it may run another env's reset, which reads too (it then
        // finds no buffer and grows its own).
        let mut buf = READ_BUFFER.take();
        buf.clear();
        let lookup = self.load_into(key, &mut buf);
        if buf.capacity() <= READ_BUFFER_KEPT {
            READ_BUFFER.set(buf);
        }
        lookup
    }

    fn load_into(&self, key: &[u8; 32], buf: &mut Vec<u8>) -> Lookup {
        let read = std::fs::File::open(self.path(key)).and_then(|mut f| {
            use std::io::Read;
            f.read_to_end(buf)
        });
        match read {
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Lookup::Miss,
            Err(e) => return Lookup::Invalid(format!("unreadable: {e}")),
        }
        match verify(buf, key) {
            Ok(payload) => match codec::decode(payload) {
                Ok(d) => Lookup::Hit(Box::new(d)),
                Err(e) => Lookup::Invalid(format!("does not decode: {}", e.0)),
            },
            Err(reason) => Lookup::Invalid(reason),
        }
    }

    /// Writes the entry of `key` atomically, then keeps the directory within its bound.
    pub(crate) fn store(&self, key: &[u8; 32], d: &Demonstrated) -> std::io::Result<()> {
        std::fs::create_dir_all(&self.dir)?;
        let payload = codec::encode(d);
        let mut bytes = Vec::with_capacity(HEADER_LEN + payload.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&CACHE_FORMAT.to_le_bytes());
        bytes.extend_from_slice(key);
        bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&checksum(&payload));
        bytes.extend_from_slice(&payload);
        // A temporary file of its own, listed for the signal handler's clean-up (an
        // interrupted `imitgym cache build` leaves none), removed on any error, renamed into
        // place. Not synced: a torn entry fails its checksum and is made again.
        let mut file = imitgym_sim::AtomicFile::create(self.path(key))?;
        std::io::Write::write_all(file.file(), &bytes)?;
        file.commit_unsynced()?;
        self.evict()
    }

    /// The entries (path, size, modification time), oldest first.
    fn entries(&self) -> std::io::Result<Vec<(PathBuf, u64, std::time::SystemTime)>> {
        let mut out = Vec::new();
        let dir = match std::fs::read_dir(&self.dir) {
            Ok(d) => d,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(out),
            Err(e) => return Err(e),
        };
        for e in dir.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == EXTENSION)
                && let Ok(m) = e.metadata()
            {
                let t = m.modified().unwrap_or(std::time::UNIX_EPOCH);
                out.push((p, m.len(), t));
            }
        }
        out.sort_by(|a, b| a.2.cmp(&b.2).then_with(|| a.0.cmp(&b.0)));
        Ok(out)
    }

    /// Removes the temporary files of writers that have ended (a killed process's), then the
    /// oldest entries until the rest fit the bound.
    fn evict(&self) -> std::io::Result<()> {
        imitgym_sim::sweep_stale_in(&self.dir);
        let entries = self.entries()?;
        let mut total: u64 = entries.iter().map(|e| e.1).sum();
        for (p, len, _) in entries {
            if total <= self.max_bytes {
                break;
            }
            // Another process may have removed it already.
            let _ = std::fs::remove_file(&p);
            total = total.saturating_sub(len);
        }
        Ok(())
    }

    /// How many entries the directory holds, and their size.
    ///
    /// # Errors
    /// [`EnvError::Cache`] when the directory cannot be listed.
    pub fn info(&self) -> Result<CacheInfo, EnvError> {
        let entries = self.entries().map_err(|e| self.error(e))?;
        Ok(CacheInfo {
            dir: self.dir.clone(),
            entries: entries.len(),
            bytes: entries.iter().map(|e| e.1).sum(),
            max_bytes: self.max_bytes,
        })
    }

    /// Removes every entry, and the temporary files of writers that have ended (those of a
    /// process storing an entry now are left to it); returns how many entries.
    ///
    /// # Errors
    /// [`EnvError::Cache`] when the directory cannot be listed or an entry removed.
    pub fn clear(&self) -> Result<usize, EnvError> {
        let entries = self.entries().map_err(|e| self.error(e))?;
        for (p, _, _) in &entries {
            std::fs::remove_file(p).map_err(|e| self.error(e))?;
        }
        imitgym_sim::sweep_stale_in(&self.dir);
        Ok(entries.len())
    }

    fn error(&self, e: std::io::Error) -> EnvError {
        EnvError::Cache {
            dir: self.dir.clone(),
            reason: e.to_string(),
        }
    }
}

/// The payload of an entry, if its header matches `key` and its digest its bytes.
fn verify<'a>(bytes: &'a [u8], key: &[u8; 32]) -> Result<&'a [u8], String> {
    if bytes.len() < HEADER_LEN {
        return Err(format!("truncated: {} bytes", bytes.len()));
    }
    let (header, payload) = bytes.split_at(HEADER_LEN);
    if &header[..8] != MAGIC {
        return Err("not a demonstration cache entry".into());
    }
    let format = u32::from_le_bytes(header[8..12].try_into().expect("4 bytes"));
    if format != CACHE_FORMAT {
        return Err(format!("stale: format {format}, not {CACHE_FORMAT}"));
    }
    if &header[12..44] != key {
        return Err("written for another key".into());
    }
    let len = u64::from_le_bytes(header[44..52].try_into().expect("8 bytes"));
    if len != payload.len() as u64 {
        return Err(format!(
            "truncated: {} payload bytes of {len}",
            payload.len()
        ));
    }
    if checksum(payload) != header[52..68] {
        return Err("corrupt: the payload's checksum does not match".into());
    }
    Ok(payload)
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
