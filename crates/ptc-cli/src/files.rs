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
