//! Writing fits into fit files (the format of [`crate::fits`]): one `name = BSDF` line per
//! material, added without disturbing the others.
//!
//! A write is atomic ([`crate::files::write_atomic`]): the new contents go to a temporary file
//! in the same directory that is renamed over the file, so a reader sees the old file or the
//! new one, never a part; a failed or interrupted write (a signal included) leaves the file as
//! it was and no temporary file behind.
//! Writers are serialised by an exclusive lock on the file itself (`flock`); since a rename
//! replaces the locked file, a writer that gets the lock re-checks that it holds the file now
//! at the path, else starts over. So many processes (Dask or Ray workers on one machine, or a
//! file system with working locks) can add materials to one file without losing any.
//!
//! A material that the file already has is refused unless replacing is asked for; then its
//! line (the first, which is the one that counts) is rewritten in place. Before the rename the
//! new text is parsed back and the material imported, so the file always reads.

use crate::error::{Error, Result};
use crate::fits::FitFile;
use fs4::FileExt;
use std::borrow::Cow;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;

/// Characters a material name cannot contain: the fit-file syntax (`=`, `#`, line breaks),
/// `:` (it splits `FILE:MATERIAL`) and the characters that make an argument a BSDF string.
const FORBIDDEN: &[char] = &[
    '=', '#', ':', '\n', '\r', '(', ')', '[', ']', '{', '}', '"', '\'',
];

/// Check a material name for a fit file.
pub fn check_material_name(name: &str) -> Result<()> {
    if name.trim().is_empty() {
        return Err(Error::Usage("the material name is empty".into()));
    }
    if name.trim() != name {
        return Err(Error::Usage(format!(
            "the material name `{name}` has leading or trailing spaces"
        )));
    }
    if let Some(c) = name
        .chars()
        .find(|c| FORBIDDEN.contains(c) || c.is_control())
    {
        return Err(Error::Usage(format!(
            "the material name `{name}` contains `{}`, which a fit file or a `FILE.fit:MATERIAL` reference cannot hold",
            c.escape_default()
        )));
    }
    Ok(())
}

/// One material to write.
#[derive(Clone, Debug)]
pub struct Entry {
    pub material: String,
    pub bsdf: String,
    /// A comment for the end of the line (no `#`, no line break).
    pub comment: Option<String>,
}

impl Entry {
    fn line(&self) -> String {
        match &self.comment {
            Some(c) => format!("{} = {}  # {}", self.material, self.bsdf, c),
            None => format!("{} = {}", self.material, self.bsdf),
        }
    }
}

/// Whether an entry was added or replaced an earlier one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Written {
    Added,
    Replaced,
}

/// Add `entry` to the fit file at `path` (created if missing), atomically.
pub fn write_entry(path: &Path, entry: &Entry, replace: bool) -> Result<Written> {
    check_material_name(&entry.material)?;
    if entry.bsdf.contains(['\n', '\r', '#']) {
        return Err(Error::Other(format!(
            "the BSDF string of `{}` cannot be written on one fit-file line",
            entry.material
        )));
    }
    if let Some(c) = &entry.comment {
        if c.contains(['\n', '\r']) {
            return Err(Error::Other("a fit-file comment must be one line".into()));
        }
    }
    let existed = path.exists();
    let lock = lock_current(path)?;
    let result = write_locked(path, entry, replace);
    if result.is_err() && !existed && lock.metadata().is_ok_and(|m| m.len() == 0) {
        // Do not leave behind the empty file that taking the lock created.
        let _ = std::fs::remove_file(path);
    }
    drop(lock);
    result
}

/// Refuse early (before fitting) what [`write_entry`] would refuse: a bad name, a malformed
/// file, or a material the file has when not replacing.
pub fn check_writable(path: &Path, material: &str, replace: bool) -> Result<()> {
    check_material_name(material)?;
    crate::files::check_output(path)?;
    match std::fs::read_to_string(path) {
        Ok(old) => {
            let probe = Entry {
                material: material.to_string(),
                bsdf: "Lambertian(albedo = [0.5, 0.5, 0.5])".into(),
                comment: None,
            };
            updated_text(path, &old, &probe, replace).map(|_| ())
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let dir = match path.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            if dir.is_dir() {
                Ok(())
            } else {
                Err(Error::Usage(format!(
                    "the directory of {} does not exist",
                    path.display()
                )))
            }
        }
        Err(e) => Err(Error::io(path, e)),
    }
}

fn write_locked(path: &Path, entry: &Entry, replace: bool) -> Result<Written> {
    let old = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let (text, written) = updated_text(path, &old, entry, replace)?;
    // Synced before the rename (unlike images): a fit file collects hours of fitting, and an
    // operating-system crash must not leave it empty.
    crate::files::write_atomic(path, |f| {
        f.write_all(text.as_bytes())?;
        f.sync_all()
    })?;
    Ok(written)
}

/// Open (creating if missing) and lock the file now at `path`.
fn lock_current(path: &Path) -> Result<File> {
    for _ in 0..1000 {
        let file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        FileExt::lock(&file).map_err(|e| Error::io(path, e))?;
        if same_file(&file, path) {
            return Ok(file);
        }
        // Another writer renamed a new file over the one we locked: lock that one.
    }
    Err(Error::Other(format!(
        "{}: cannot lock the fit file (it keeps being replaced)",
        path.display()
    )))
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    path.exists()
}

/// The file's text with the entry added (or its line replaced), checked to read back.
fn updated_text(path: &Path, old: &str, entry: &Entry, replace: bool) -> Result<(String, Written)> {
    let name = path.display().to_string();
    let parsed = FitFile::parse(&name, Cow::Owned(old.to_string()), false).map_err(|e| {
        Error::Input(format!(
            "{name} is not a well-formed fit file, so bbm does not add to it:\n{e}"
        ))
    })?;
    let (text, written) = match parsed.get(&entry.material) {
        Some(existing) if !replace => {
            return Err(Error::Usage(format!(
                "{name} already has a material `{}` (line {}); use --replace to overwrite it or choose another --name",
                entry.material, existing.line
            )));
        }
        Some(existing) => {
            let lines: Vec<&str> = old.split_inclusive('\n').collect();
            let mut out = String::with_capacity(old.len() + entry.bsdf.len());
            for (i, l) in lines.iter().enumerate() {
                if i + 1 == existing.line {
                    out.push_str(&entry.line());
                    out.push('\n');
                } else {
                    out.push_str(l);
                }
            }
            (out, Written::Replaced)
        }
        None => {
            let mut out = old.to_string();
            if !out.is_empty() && !out.ends_with('\n') {
                out.push('\n');
            }
            out.push_str(&entry.line());
            out.push('\n');
            (out, Written::Added)
        }
    };
    let check = FitFile::parse(&name, Cow::Owned(text.clone()), false)?;
    let back = check.import(&entry.material)?;
    if crate::bsdf::to_bsdf_string(back.bsdf.as_ref()) != entry.bsdf {
        return Err(Error::Other(format!(
            "the fit of `{}` does not read back as written: `{}`",
            entry.material, entry.bsdf
        )));
    }
    Ok((text, written))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(name: &str, albedo: f64) -> Entry {
        Entry {
            material: name.into(),
            bsdf: format!("Lambertian(albedo = [{albedo}, {albedo}, {albedo}])"),
            comment: Some("bbm fit: test".into()),
        }
    }

    #[test]
    fn entries_are_added_replaced_and_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.fit");
        std::fs::write(&path, "# mine\nold = GGX(roughness = 0.2)").unwrap();
        assert_eq!(
            write_entry(&path, &entry("m1", 0.1), false).unwrap(),
            Written::Added
        );
        assert_eq!(
            write_entry(&path, &entry("m2", 0.2), false).unwrap(),
            Written::Added
        );
        let e = write_entry(&path, &entry("m1", 0.3), false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("already has a material `m1` (line 3)"), "{e}");
        assert_eq!(
            write_entry(&path, &entry("m1", 0.3), true).unwrap(),
            Written::Replaced
        );
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "# mine\nold = GGX(roughness = 0.2)\n\
             m1 = Lambertian(albedo = [0.3, 0.3, 0.3])  # bbm fit: test\n\
             m2 = Lambertian(albedo = [0.2, 0.2, 0.2])  # bbm fit: test\n"
        );
        let f = crate::fits::open(path.to_str().unwrap()).unwrap();
        assert_eq!(f.entries().len(), 3);
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "no temporary file is left behind");
    }

    #[test]
    fn a_malformed_file_is_left_alone() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.fit");
        std::fs::write(&path, "nonsense line\n").unwrap();
        let e = write_entry(&path, &entry("m", 0.1), false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a well-formed fit file"), "{e}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "nonsense line\n");
    }

    #[test]
    fn bad_names_are_refused() {
        for bad in ["", " x", "a=b", "a#b", "a:b", "a(b", "two\nlines"] {
            assert!(check_material_name(bad).is_err(), "{bad:?}");
        }
        for good in ["alum-bronze", "gold metallic paint", "ω_1.2"] {
            check_material_name(good).unwrap();
        }
    }

    #[test]
    fn concurrent_writers_lose_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.fit");
        std::thread::scope(|s| {
            for t in 0..8 {
                let path = path.clone();
                s.spawn(move || {
                    for k in 0..5 {
                        write_entry(&path, &entry(&format!("t{t}-{k}"), 0.5), false).unwrap();
                    }
                });
            }
        });
        let f = crate::fits::open(path.to_str().unwrap()).unwrap();
        assert_eq!(f.entries().len(), 40);
    }
}
