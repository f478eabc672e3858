//! Every output file is written to a temporary sibling and renamed into place, so a reader
//! (or an interrupted run) never sees a half-written file.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes the temporary files of one process (with the process id in the name, no two
/// writers, in this process or another, ever share one).
static NEXT_TEMP: AtomicU64 = AtomicU64::new(0);

/// A fresh temporary name beside `path`: `.NAME.PID.K.tmp`.
fn temp_sibling(path: &Path) -> io::Result<PathBuf> {
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::other("path has no file name"))?;
    let k = NEXT_TEMP.fetch_add(1, Ordering::Relaxed);
    Ok(path.with_file_name(format!(
        ".{}.{}.{k}.tmp",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// Writes `bytes` to `path` atomically: a temporary sibling created exclusively (an existing
/// file or symbolic link of that name is an error, never followed), fsync, rename.
pub fn write(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let tmp = temp_sibling(path)?;
    let written = (|| {
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if written.is_err() {
        // A full disk or a failed rename leaves no temporary file behind.
        let _ = fs::remove_file(&tmp);
    }
    written
}

/// Serialises CSV rows with a header into bytes.
pub fn csv_bytes<R: AsRef<[String]>>(header: &[&str], rows: &[R]) -> io::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for r in rows {
        w.write_record(r.as_ref())?;
    }
    w.into_inner().map_err(|e| io::Error::other(e.to_string()))
}

/// Writes a CSV file atomically.
pub fn write_csv<R: AsRef<[String]>>(path: &Path, header: &[&str], rows: &[R]) -> io::Result<()> {
    write(path, &csv_bytes(header, rows)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_replaces_the_file_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("polypack-atomic-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("a.txt");
        write(&path, b"one").expect("write");
        write(&path, b"two").expect("write");
        assert_eq!(fs::read(&path).expect("read"), b"two");
        let names: Vec<_> = fs::read_dir(&dir)
            .expect("list")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names, ["a.txt"]);
        // Two temporary names are never the same, so concurrent writers cannot mix.
        assert_ne!(
            temp_sibling(&path).expect("name"),
            temp_sibling(&path).expect("name")
        );
        fs::remove_dir_all(&dir).expect("clean up");
    }
}
