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

/// The temporary sibling of `path` for process `pid`: `.NAME.PID.tmp`.
fn tmp_name(path: &Path, pid: u32) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{pid}.tmp"))
}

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
/// writing): `.NAME.PID.tmp` beside it whose PID has no `/proc` entry. Only where `/proc`
/// exists (Linux); elsewhere nothing is removed.
fn sweep_stale(path: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Some(name) = path.file_name().map(|n| n.to_string_lossy().into_owned()) else {
        return;
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let prefix = format!(".{name}.");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(pid) = file
            .strip_prefix(&prefix)
            .and_then(|rest| rest.strip_suffix(".tmp"))
            .and_then(|pid| pid.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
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
        let tmp = tmp_name(&path, std::process::id());
        // Created and listed under the lock, so a signal's sweep sees every temporary file.
        let mut list = live();
        let file = File::create(&tmp)?;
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

    fn finish(mut self, file: File) -> io::Result<PathBuf> {
        file.sync_all()?;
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
        let dead = dir.path().join(".out.bin.4194304999.tmp");
        let live = dir.path().join(".out.bin.1.tmp");
        std::fs::write(&dead, b"stale").unwrap();
        std::fs::write(&live, b"live").unwrap();
        write_atomically(&target, b"two").unwrap();
        assert!(!dead.exists() || !Path::new("/proc/self").exists());
        assert!(live.exists());
        assert_eq!(std::fs::read(&target).unwrap(), b"two");
    }
}
