//! Output files: checked before any work starts, written atomically, never left behind.
//!
//! - [`check_output`] refuses, before a run starts, a destination whose directory is missing
//!   or not writable, that is a directory or a special file, or whose name is too long.
//! - [`write_atomic`] writes into a temporary file beside the destination (a short name, so
//!   that a long valid file name still works) and renames it over the destination; on
//!   failure the temporary file is removed and the destination is left as it was.
//! - [`check_output_dir`] and [`write_dir_atomic`] do the same for an output directory (a
//!   report): it is built in a temporary directory beside the destination and renamed into
//!   place; an earlier output of the same tool (known by a marker file) is replaced, any
//!   other non-empty directory is refused.
//! - While a temporary file or directory exists it is registered; [`install_signal_cleanup`]
//!   (called by the CLI) makes SIGINT, SIGTERM and SIGHUP remove the registered paths before
//!   the process ends as the signal says.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// Longest file name (bytes) of the common file systems.
pub const NAME_MAX: usize = 255;

/// Bytes of the destination's name kept in a temporary name (for people who see one).
const TEMP_NAME_PREFIX: usize = 32;

/// The temporary files being written now.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|p| p.into_inner())
}

/// A registered temporary file: unregistered (and removed, unless kept) when dropped.
struct TempFile {
    path: PathBuf,
    keep: bool,
}

impl TempFile {
    fn register(path: PathBuf) -> TempFile {
        pending().push(path.clone());
        TempFile { path, keep: false }
    }
}

/// Remove a temporary file, or a temporary directory with its contents.
fn remove_temporary(path: &Path) {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => drop(std::fs::remove_dir_all(path)),
        _ => drop(std::fs::remove_file(path)),
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let mut p = pending();
        if !self.keep {
            remove_temporary(&self.path);
        }
        if let Some(i) = p.iter().position(|x| *x == self.path) {
            p.swap_remove(i);
        }
    }
}

/// The directory a path's file goes into (`.` for a bare name).
pub fn directory_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A fresh temporary name beside `path`: `.<start of the name>.bbm-<pid>-<n>.tmp`, at most
/// about 70 bytes whatever the destination's name.
pub fn temp_path(path: &Path) -> Result<PathBuf> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| Error::Usage(format!("`{}` is not a file name", shown(path))))?;
    let name = name.to_string_lossy();
    let mut cut = name.len().min(TEMP_NAME_PREFIX);
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    Ok(directory_of(path).join(format!(
        ".{}.bbm-{}-{}.tmp",
        &name[..cut],
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )))
}

fn shown(path: &Path) -> String {
    crate::text::quote(&path.display().to_string())
}

/// Check, before any work, that `path` can be written: its directory exists and takes new
/// files, it is not a directory or a special file, and its name fits the file system.
pub fn check_output(path: &Path) -> Result<()> {
    let usage = |m: String| Err(Error::Usage(m));
    let Some(name) = path.file_name() else {
        return usage(format!("`{}` is not a file name", shown(path)));
    };
    if name.len() > NAME_MAX {
        return usage(format!(
            "the file name `{}` is {} bytes long; file systems take at most {NAME_MAX}",
            crate::text::quote(&name.to_string_lossy()),
            name.len()
        ));
    }
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            return usage(format!(
                "`{}` is a directory; give a file name for the output",
                shown(path)
            ));
        }
        if !meta.is_file() {
            return usage(format!(
                "`{}` is not a regular file (bbm replaces its output file, so it writes \
                 only to regular files)",
                shown(path)
            ));
        }
    }
    let dir = directory_of(path);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return usage(format!(
                "cannot write `{}`: `{}` is not a directory",
                shown(path),
                shown(&dir)
            ))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return usage(format!(
                "cannot write `{}`: the directory `{}` does not exist; create it first",
                shown(path),
                shown(&dir)
            ))
        }
        Err(e) => return Err(Error::io(&dir, e)),
    }
    // Whether the directory takes a new file: make and remove the temporary file the run
    // would make.
    let probe = TempFile::register(temp_path(path)?);
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe.path)
        .map(drop)
        .map_err(|e| Error::Usage(format!("cannot write `{}`: {e}", shown(path))))
}

/// Write a file atomically: `fill` writes into a temporary file in the destination's
/// directory, which is then renamed over `path`. On any failure, or a signal, the temporary
/// file is removed and `path` is left as it was.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<()> {
    let mut tmp = TempFile::register(temp_path(path)?);
    let result = (|| {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp.path)?;
        fill(&mut f)?;
        f.flush()?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp.path, path)
    })();
    match result {
        Ok(()) => {
            tmp.keep = true; // it is the destination now
            Ok(())
        }
        Err(e) => Err(Error::io(path, e)),
    }
}

/// What an output directory holds now.
enum DirState {
    Missing,
    /// Empty, or an earlier output of the tool (it has the marker file): replaced.
    Replaceable,
}

fn dir_state(path: &Path, marker: &str) -> Result<DirState> {
    let meta = match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(DirState::Missing),
        Err(e) => return Err(Error::io(path, e)),
        Ok(m) => m,
    };
    if !meta.is_dir() {
        return Err(Error::Usage(format!(
            "`{}` exists and is not a directory; give a new directory for the output",
            shown(path)
        )));
    }
    let mut entries = std::fs::read_dir(path).map_err(|e| Error::io(path, e))?;
    if entries.next().is_none() || path.join(marker).is_file() {
        return Ok(DirState::Replaceable);
    }
    Err(Error::Usage(format!(
        "`{}` is a directory with other files in it (no `{marker}` of an earlier output); \
         give a new or empty directory",
        shown(path)
    )))
}

/// Check, before any work, that an output directory can be made at `path`: its parent
/// exists and takes new entries, and `path` is missing, empty, or an earlier output (it
/// holds the file `marker`).
pub fn check_output_dir(path: &Path, marker: &str) -> Result<()> {
    match dir_state(path, marker)? {
        DirState::Missing => check_output(path),
        // The temporary directory goes beside it: the parent must take a new entry.
        DirState::Replaceable => check_output(&temp_path(path)?),
    }
}

/// Make an output directory atomically: `fill` writes into a temporary directory beside
/// `path` (which then gets the `marker` file), and the temporary directory is renamed to
/// `path`, replacing an earlier output there. On any failure, or a signal, the temporary
/// directory is removed and `path` is left as it was.
pub fn write_dir_atomic(
    path: &Path,
    marker: &str,
    fill: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let replace = matches!(dir_state(path, marker)?, DirState::Replaceable);
    let mut tmp = TempFile::register(temp_path(path)?);
    std::fs::create_dir(&tmp.path).map_err(|e| Error::io(&tmp.path, e))?;
    fill(&tmp.path)?;
    std::fs::write(
        tmp.path.join(marker),
        b"made by bbm; replaced by the next run\n",
    )
    .map_err(|e| Error::io(&tmp.path, e))?;
    if replace {
        // Move the old output aside (not registered: a signal now must not delete it), move
        // the new one in, then remove the old one; put it back if the move fails.
        let old = temp_path(path)?;
        std::fs::rename(path, &old).map_err(|e| Error::io(path, e))?;
        if let Err(e) = std::fs::rename(&tmp.path, path) {
            let _ = std::fs::rename(&old, path);
            return Err(Error::io(path, e));
        }
        tmp.keep = true;
        let _ = std::fs::remove_dir_all(&old);
    } else {
        std::fs::rename(&tmp.path, path).map_err(|e| Error::io(path, e))?;
        tmp.keep = true;
    }
    Ok(())
}

/// Remove every registered temporary file (the signal handler's work).
fn remove_pending() -> MutexGuard<'static, Vec<PathBuf>> {
    let p = pending();
    for f in p.iter() {
        remove_temporary(f);
    }
    p
}

/// Make SIGINT, SIGTERM and SIGHUP remove the temporary files being written, then end the
/// process as the signal would have. Once per process; later calls do nothing.
#[cfg(unix)]
pub fn install_signal_cleanup() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return; // without the handler a signal ends the process as before
        };
        let spawned = std::thread::Builder::new()
            .name("bbm-signals".into())
            .spawn(move || {
                if let Some(sig) = signals.forever().next() {
                    // Keep the registry locked: no new temporary file from here on.
                    let _held = remove_pending();
                    let _ = signal_hook::low_level::emulate_default_handler(sig);
                    std::process::exit(128 + sig);
                }
            });
        drop(spawned);
    });
}

#[cfg(not(unix))]
pub fn install_signal_cleanup() {}

#[cfg(test)]
mod tests {
    use super::*;

    fn leftovers(dir: &Path, keep: &str) -> Vec<std::ffi::OsString> {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n != keep)
            .collect()
    }

    #[test]
    fn atomic_write_keeps_the_old_file_on_failure() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.pfm");
        std::fs::write(&target, b"old").unwrap();
        // A planted failure half-way through writing.
        let r = write_atomic(&target, |f| {
            f.write_all(b"partial")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(r.is_err());
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        assert!(leftovers(dir.path(), "out.pfm").is_empty());
        assert!(pending().iter().all(|p| !p.starts_with(dir.path())));
        // And a success replaces it.
        write_atomic(&target, |f| f.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert!(leftovers(dir.path(), "out.pfm").is_empty());
    }

    #[test]
    fn an_output_directory_is_made_whole_or_not_at_all() {
        const MARK: &str = ".bbm-test";
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("report");
        check_output_dir(&out, MARK).unwrap();
        // a failure half-way leaves nothing
        let r = write_dir_atomic(&out, MARK, |d| {
            std::fs::write(d.join("a.png"), b"half").unwrap();
            Err(Error::Other("planted".into()))
        });
        assert!(r.is_err());
        assert!(
            leftovers(dir.path(), "").is_empty(),
            "{:?}",
            leftovers(dir.path(), "")
        );
        // a success makes it, with the marker
        write_dir_atomic(&out, MARK, |d| {
            std::fs::write(d.join("index.html"), b"one").map_err(|e| Error::io(d, e))
        })
        .unwrap();
        assert_eq!(std::fs::read(out.join("index.html")).unwrap(), b"one");
        assert!(out.join(MARK).is_file());
        // an earlier output is replaced whole (no file of the old one survives) ...
        std::fs::write(out.join("old.png"), b"x").unwrap();
        check_output_dir(&out, MARK).unwrap();
        let r = write_dir_atomic(&out, MARK, |_| Err(Error::Other("planted".into())));
        assert!(
            r.is_err() && out.join("old.png").is_file(),
            "kept on failure"
        );
        write_dir_atomic(&out, MARK, |d| {
            std::fs::write(d.join("index.html"), b"two").map_err(|e| Error::io(d, e))
        })
        .unwrap();
        assert_eq!(std::fs::read(out.join("index.html")).unwrap(), b"two");
        assert!(!out.join("old.png").exists());
        assert_eq!(
            leftovers(dir.path(), "report"),
            Vec::<std::ffi::OsString>::new()
        );
        // ... but another directory with files, or a file, is refused before work
        let other = dir.path().join("photos");
        std::fs::create_dir(&other).unwrap();
        std::fs::write(other.join("cat.jpg"), b"").unwrap();
        let e = check_output_dir(&other, MARK).unwrap_err().to_string();
        assert!(e.contains("other files"), "{e}");
        let file = dir.path().join("f.txt");
        std::fs::write(&file, b"").unwrap();
        let e = check_output_dir(&file, MARK).unwrap_err().to_string();
        assert!(e.contains("not a directory"), "{e}");
        let e = check_output_dir(&dir.path().join("no/such"), MARK).unwrap_err();
        assert!(e.to_string().contains("does not exist"), "{e}");
        // an empty directory is taken
        let empty = dir.path().join("empty");
        std::fs::create_dir(&empty).unwrap();
        check_output_dir(&empty, MARK).unwrap();
    }

    #[test]
    fn the_signal_cleanup_removes_a_temporary_directory_with_its_files() {
        let dir = tempfile::tempdir().unwrap();
        let tmp = TempFile::register(temp_path(&dir.path().join("report")).unwrap());
        std::fs::create_dir(&tmp.path).unwrap();
        std::fs::write(tmp.path.join("a.png"), b"x").unwrap();
        // What the signal handler does to each registered path (not called on the whole
        // registry here: other tests' files are registered meanwhile).
        assert!(pending().contains(&tmp.path));
        remove_temporary(&tmp.path);
        assert!(!tmp.path.exists());
        drop(tmp);
        assert!(leftovers(dir.path(), "").is_empty());
    }

    #[test]
    fn a_long_valid_name_gets_a_short_temporary_name() {
        let dir = tempfile::tempdir().unwrap();
        let name = format!("{}.pfm", "é".repeat(125)); // 254 bytes
        let target = dir.path().join(&name);
        let tmp = temp_path(&target).unwrap();
        assert!(tmp.file_name().unwrap().len() < 80, "{tmp:?}");
        check_output(&target).unwrap();
        write_atomic(&target, |f| f.write_all(b"x")).unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"x");
    }

    #[test]
    fn outputs_that_cannot_be_written_are_refused_before_work() {
        let dir = tempfile::tempdir().unwrap();
        let e = |p: &Path| check_output(p).unwrap_err().to_string();
        let missing = dir.path().join("no/such/dir/a.png");
        assert!(e(&missing).contains("does not exist"), "{}", e(&missing));
        assert!(
            e(dir.path()).contains("is a directory"),
            "{}",
            e(dir.path())
        );
        let long = dir.path().join(format!("{}.png", "a".repeat(300)));
        assert!(e(&long).contains("at most 255"), "{}", e(&long));
        let file = dir.path().join("f");
        std::fs::write(&file, b"").unwrap();
        let under_file = file.join("a.png");
        assert!(
            e(&under_file).contains("not a directory"),
            "{}",
            e(&under_file)
        );
        #[cfg(unix)]
        assert!(e(Path::new("/dev/null")).contains("not a regular file"));
        // the probe leaves nothing behind
        check_output(&dir.path().join("ok.png")).unwrap();
        assert_eq!(leftovers(dir.path(), "f"), Vec::<std::ffi::OsString>::new());
    }
}
