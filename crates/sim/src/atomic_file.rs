//! Files written whole or not at all: into a hidden temporary file beside the target, synced,
//! then renamed over it. Every writer of the project (PNG, GIF, `.npz`, JSON, MJCF) goes
//! through [`AtomicFile`], so a reader never sees half a file, an earlier file survives a
//! failed write, and no temporary file is left behind by an error.

use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporary files this process is writing now, for [`remove_temporary_files`].
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    // A panic while the list was held leaves it valid: take it anyway.
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes every temporary file this process is writing now and returns how many: for a
/// program's SIGINT/SIGTERM handler (the `imitgym` command installs one), so that an
/// interrupted write leaves neither half a file nor its temporary behind. The writers' targets
/// are untouched: an earlier file stays, a committed one is whole.
pub fn remove_temporary_files() -> usize {
    remove_all(&mut live())
}

fn remove_all(list: &mut Vec<PathBuf>) -> usize {
    list.drain(..)
        .filter(|tmp| std::fs::remove_file(tmp).is_ok())
        .count()
}

/// A file being written to a temporary path; [`AtomicFile::commit`] moves it into place, and
/// dropping it uncommitted (an error, a panic) removes it.
#[derive(Debug)]
pub struct AtomicFile {
    file: Option<File>,
    tmp: PathBuf,
    path: PathBuf,
}

/// The temporary sibling of `path` for writer `n` of process `pid`: `.NAME.PID.N.tmp`. Each
/// writer has its own (two threads writing one path at once do not write into one file; the
/// last rename wins, whole).
fn tmp_name(path: &Path, pid: u32, n: u64) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{pid}.{n}.tmp"))
}

/// The number of the next writer of this process ([`tmp_name`]).
static WRITERS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Installs, for a program (the `imitgym` command; a library user decides for their own
/// process), a SIGINT/SIGTERM/SIGHUP handler that calls [`remove_temporary_files`] and then
/// ends the process as the signal's default action would (so the parent sees it killed by
/// that signal). The handler runs on a thread of its own, not in signal context; it holds the
/// list of live temporary files until the process ends, so a writer racing it waits in
/// [`AtomicFile::create`] or [`AtomicFile::commit`] instead of creating a file after the
/// sweep or failing its rename on the removed temporary file (and exiting on that error before
/// the signal ends the process).
pub fn remove_temporary_files_on_signals() -> io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new()
        .name("imitgym-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                // Held until the process ends: no writer creates or renames after this.
                let mut list = live();
                remove_all(&mut list);
                let _ = signal_hook::low_level::emulate_default_handler(signal);
                std::process::exit(128 + signal);
            }
        })?;
    Ok(())
}

/// Removes temporary files of `path` left by processes that no longer run (killed while
/// writing): `.NAME.PID.N.tmp` (or `.NAME.PID.tmp`, from versions before the writer's number)
/// beside it whose PID has no `/proc` entry. Only where `/proc` exists (Linux); elsewhere
/// nothing is removed.
fn sweep_stale(path: &Path) {
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return;
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let prefix = format!(".{name}.");
    remove_dead_writers(&dir, |file| {
        file.strip_prefix(&prefix)?
            .strip_suffix(".tmp")?
            .split('.')
            .next()?
            .parse()
            .ok()
    });
}

/// Removes the files of `dir` whose name `pid_of` reads a writer's PID from, when that
/// process has ended (not this one, whose files are its own to finish); returns how many.
/// Nothing where there is no `/proc` to ask.
fn remove_dead_writers(dir: &Path, pid_of: impl Fn(&str) -> Option<u32>) -> usize {
    if !Path::new("/proc/self").exists() {
        return 0;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        if let Some(pid) = pid_of(&entry.file_name().to_string_lossy())
            && pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
            && std::fs::remove_file(entry.path()).is_ok()
        {
            removed += 1;
        }
    }
    removed
}

impl AtomicFile {
    /// Starts writing `path` (after removing stale temporary files of it).
    pub fn create(path: impl AsRef<Path>) -> io::Result<Self> {
        let path = path.as_ref().to_path_buf();
        if path.is_dir() {
            return Err(io::Error::new(
                io::ErrorKind::IsADirectory,
                "a directory is in the way",
            ));
        }
        sweep_stale(&path);
        let n = WRITERS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = tmp_name(&path, std::process::id(), n);
        // Created and listed under the lock, so a signal's sweep sees every temporary file.
        // New, never another's truncated.
        let mut list = live();
        let file = File::options().write(true).create_new(true).open(&tmp)?;
        list.push(tmp.clone());
        drop(list);
        Ok(AtomicFile {
            file: Some(file),
            tmp,
            path,
        })
    }

    /// The open temporary file.
    pub fn file(&mut self) -> &mut File {
        self.file.as_mut().expect("open until committed")
    }

    /// Hands the open file to an encoder that owns its writer (returned by
    /// [`AtomicFile::commit_file`]).
    pub fn take_file(&mut self) -> File {
        self.file.take().expect("open until committed")
    }

    /// Syncs and renames the file into place.
    pub fn commit(mut self) -> io::Result<PathBuf> {
        let file = self.file.take().expect("open until committed");
        self.finish(file)
    }

    /// [`AtomicFile::commit`] of the file given back by the encoder that took it.
    pub fn commit_file(self, file: File) -> io::Result<PathBuf> {
        self.finish(file)
    }

    /// [`AtomicFile::commit`] without the sync: for a file whose reader verifies it (a
    /// checksum) and makes it again when it is torn, as the demonstration cache does with its
    /// entries, so that storing one does not wait for the disk.
    pub fn commit_unsynced(mut self) -> io::Result<PathBuf> {
        let file = self.file.take().expect("open until committed");
        self.rename(file)
    }

    fn finish(self, file: File) -> io::Result<PathBuf> {
        file.sync_all()?;
        self.rename(file)
    }

    fn rename(mut self, file: File) -> io::Result<PathBuf> {
        drop(file);
        // Renamed and taken off the list under the lock: a signal's sweep comes before (the
        // rename then waits for the process to end) or after (nothing left to remove).
        let mut list = live();
        std::fs::rename(&self.tmp, &self.path)?;
        forget(&mut list, &self.tmp);
        drop(list);
        // Renamed: nothing for Drop to remove.
        self.tmp = PathBuf::new();
        Ok(std::mem::take(&mut self.path))
    }
}

/// Removes, in `dir`, every writer's temporary file (`.NAME.PID.N.tmp`) whose process has
/// ended (an interrupted or crashed writer's), and returns how many; the files of live
/// processes, this one's included, are kept. Nothing on a platform without `/proc`. For a
/// directory of many targets (the demonstration cache), where [`AtomicFile::create`]'s sweep
/// of its own target's leftovers would miss the others'.
pub fn sweep_stale_in(dir: &Path) -> usize {
    remove_dead_writers(dir, |file| {
        let mut parts = file
            .strip_prefix('.')?
            .strip_suffix(".tmp")?
            .rsplitn(3, '.');
        let (_n, pid, _name) = (parts.next()?, parts.next()?, parts.next()?);
        pid.parse().ok()
    })
}

/// Takes `tmp` off the list of live temporary files.
fn forget(list: &mut Vec<PathBuf>, tmp: &Path) {
    if let Some(i) = list.iter().position(|p| p == tmp) {
        list.swap_remove(i);
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.tmp.as_os_str().is_empty() {
            let mut list = live();
            let _ = std::fs::remove_file(&self.tmp);
            forget(&mut list, &self.tmp);
        }
    }
}

/// Writes `contents` to `path` atomically (see [`AtomicFile`]).
pub fn write_atomically(path: impl AsRef<Path>, contents: impl AsRef<[u8]>) -> io::Result<()> {
    use std::io::Write;
    let mut f = AtomicFile::create(path)?;
    f.file().write_all(contents.as_ref())?;
    f.commit().map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn no_temporary_file_survives_a_failure_or_a_drop_and_stale_ones_are_swept() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.bin");
        write_atomically(&target, b"one").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"one");
        // Dropped before commit (an error half-way): the old file stays, no temporary.
        {
            let mut f = AtomicFile::create(&target).unwrap();
            std::io::Write::write_all(f.file(), b"half").unwrap();
        }
        assert_eq!(std::fs::read(&target).unwrap(), b"one");
        assert_eq!(names(dir.path()), ["out.bin"]);
        // A directory where the file should go: an error, and nothing left.
        let blocked = dir.path().join("sub");
        std::fs::create_dir(&blocked).unwrap();
        assert!(write_atomically(&blocked, b"x").is_err());
        assert_eq!(names(dir.path()), ["out.bin", "sub"]);
        // A dead process's temporary file (PID beyond the kernel's limit) is swept; another
        // live process's (ours from the parent's view: PID 1) is kept.
        let dead = dir.path().join(".out.bin.4194304999.3.tmp");
        let dead_old_form = dir.path().join(".out.bin.4194304998.tmp");
        let live = dir.path().join(".out.bin.1.0.tmp");
        std::fs::write(&dead, b"stale").unwrap();
        std::fs::write(&dead_old_form, b"stale").unwrap();
        std::fs::write(&live, b"live").unwrap();
        write_atomically(&target, b"two").unwrap();
        if Path::new("/proc/self").exists() {
            assert!(!dead.exists() && !dead_old_form.exists());
        }
        assert!(live.exists());
        assert_eq!(std::fs::read(&target).unwrap(), b"two");
        std::fs::remove_file(&live).unwrap();
        // Writers of one path at once, on threads of one process: each its own temporary
        // file, so the target is always one writer's whole bytes.
        std::thread::scope(|s| {
            for k in 0..8u8 {
                let target = &target;
                s.spawn(move || {
                    let mut f = AtomicFile::create(target).unwrap();
                    std::io::Write::write_all(f.file(), &[k; 4096]).unwrap();
                    f.commit().unwrap();
                });
            }
        });
        let bytes = std::fs::read(&target).unwrap();
        assert_eq!(bytes.len(), 4096);
        assert!(
            bytes.iter().all(|&b| b == bytes[0]),
            "two writers' bytes in one file"
        );
        assert_eq!(names(dir.path()), ["out.bin", "sub"]);
    }
}
