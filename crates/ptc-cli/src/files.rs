//! Output files: written to a temporary name in the same directory and renamed into place, so a
//! file is either absent or complete, never torn.

use anyhow::{Context, Result};
use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes `path` through `write` into a temporary file next to it, then renames it into place.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file name", path.display()))?
        .to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut w = BufWriter::new(std::fs::File::create(&tmp)?);
        write(&mut w)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    Ok(())
}

/// Writes `text` to `path` atomically.
pub fn write_text(path: &Path, text: &str) -> Result<()> {
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

/// Writes `value` as pretty JSON (with a final newline) to `path` atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value)? + "\n";
    write_text(path, &text)
}

/// Writes a CSV file: `header`, then one line per row.
pub fn write_rows(path: &Path, header: &str, rows: impl Iterator<Item = String>) -> Result<()> {
    write_atomic(path, |w| {
        writeln!(w, "{header}")?;
        for r in rows {
            writeln!(w, "{r}")?;
        }
        Ok(())
    })
}

/// Writes a trajectory as `t,q1..qn,dq1..dqn,u1..un,d1..dn`.
pub fn write_trajectory(path: &Path, tr: &ptc::sim::Trajectory) -> Result<()> {
    write_atomic(path, |w| {
        let n = tr.n;
        let mut header = vec!["t".to_string()];
        for p in ["q", "dq", "u", "d"] {
            for i in 1..=n {
                header.push(format!("{p}{i}"));
            }
        }
        writeln!(w, "{}", header.join(","))?;
        for k in 0..tr.len() {
            write!(w, "{}", tr.t[k])?;
            for v in tr
                .q_at(k)
                .iter()
                .chain(tr.qd_at(k))
                .chain(tr.u_at(k))
                .chain(tr.d_at(k))
            {
                write!(w, ",{v}")?;
            }
            writeln!(w)?;
        }
        Ok(())
    })
}

/// The lock file of an output directory.
pub const LOCK_FILE: &str = ".ptc-lock";

/// The list of the files a run wrote into its output directory.
pub const MANIFEST_FILE: &str = ".ptc-outputs";

/// The lock of an output directory, held until dropped (or the process ends).
pub type DirLock = fd_lock::RwLockWriteGuard<'static, std::fs::File>;

/// Creates `dir` and locks it for this process: an advisory lock on `dir/.ptc-lock` (the
/// operating system drops it when the process ends, however it ends, so a killed run leaves
/// no stale lock). A second run into the same directory fails at once, naming it.
pub fn lock_dir(dir: &Path) -> Result<DirLock> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    let path = dir.join(LOCK_FILE);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("cannot create the lock file {}", path.display()))?;
    // Leaked: one per command, held for the life of the process.
    let lock: &'static mut fd_lock::RwLock<std::fs::File> =
        Box::leak(Box::new(fd_lock::RwLock::new(file)));
    lock.try_write().map_err(|e| {
        if e.kind() == std::io::ErrorKind::WouldBlock {
            anyhow::anyhow!(
                "output directory {} is in use by another `ptc` run (it holds the lock on {}); \
                 wait for it or choose another --out",
                dir.display(),
                path.display()
            )
        } else {
            anyhow::Error::new(e).context(format!("cannot lock {}", path.display()))
        }
    })
}

/// The files a run writes into its directory: those of the run before (listed in
/// `.ptc-outputs`) are removed when a new run takes the directory over, so that no stale file of
/// an earlier scenario is left beside the new ones; the new list is saved at the end (or when
/// the run is interrupted).
pub struct Manifest {
    dir: std::path::PathBuf,
    files: Vec<String>,
}

impl Manifest {
    /// Removes the files of the previous run listed in `dir/.ptc-outputs` (plain names only) and
    /// starts an empty list. Call with the directory locked.
    pub fn take_over(dir: &Path) -> Result<Self> {
        let path = dir.join(MANIFEST_FILE);
        if let Ok(text) = std::fs::read_to_string(&path) {
            for name in text.lines().map(str::trim) {
                let plain = !name.is_empty()
                    && Path::new(name).file_name() == Some(std::ffi::OsStr::new(name))
                    && !name.starts_with('.');
                if plain {
                    match std::fs::remove_file(dir.join(name)) {
                        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                            return Err(e).with_context(|| {
                                format!(
                                    "cannot remove {} of an earlier run",
                                    dir.join(name).display()
                                )
                            })
                        }
                        _ => {}
                    }
                }
            }
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            files: Vec::new(),
        })
    }

    /// Notes a written file (a plain name in the directory).
    pub fn add(&mut self, name: &str) {
        if !self.files.iter().any(|f| f == name) {
            self.files.push(name.to_string());
        }
    }

    /// The files noted so far.
    pub fn files(&self) -> &[String] {
        &self.files
    }

    /// Writes the list (atomically).
    pub fn save(&self) -> Result<()> {
        let mut text = self.files.join("\n");
        text.push('\n');
        write_text(&self.dir.join(MANIFEST_FILE), &text)
    }
}
