//! Output files a reader never sees half-written, even after a crash or a power cut.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` whole or not at all: into `<path>.tmp` beside it, flushed to the
/// disk (`fsync`), renamed over `path`, and the directory flushed so the rename lasts. On an
/// error the temporary file is removed and `path` keeps what it held.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// [`write_atomic`] of what `write` writes, buffered, as it is made.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<()> {
    let tmp = temporary(path);
    let written = File::create(&tmp).and_then(|f| {
        let mut w = io::BufWriter::new(f);
        write(&mut w)?;
        w.into_inner()
            .map_err(io::IntoInnerError::into_error)?
            .sync_all()
    });
    if let Err(e) = written.and_then(|_| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    File::open(dir)?.sync_all()
}

/// The name, in the out dir, of the mesh file of terrain version `version`: `terrain.obj`
/// for the first map, `terrain-v<N>.obj` for each later one (the terrain node writes them;
/// `executed.json` names them).
pub fn terrain_obj(version: u32) -> String {
    match version {
        1 => "terrain.obj".into(),
        v => format!("terrain-v{v}.obj"),
    }
}

fn temporary(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".tmp");
    PathBuf::from(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vtt-files-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_file_is_replaced_whole_and_nothing_is_left_beside_it() {
        let d = dir("replace");
        let p = d.join("plan.json");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second, longer").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second, longer");
        let names: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("plan.json")]);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_failed_write_keeps_the_old_file() {
        let d = dir("fail");
        let p = d.join("plan.json");
        write_atomic(&p, b"kept").unwrap();
        // The temporary name is taken by a directory: creating it fails.
        std::fs::create_dir(d.join("plan.json.tmp")).unwrap();
        assert!(write_atomic(&p, b"lost").is_err());
        assert_eq!(std::fs::read(&p).unwrap(), b"kept");
        assert!(write_atomic(&d.join("missing/plan.json"), b"x").is_err());
        std::fs::remove_dir_all(&d).unwrap();
    }
}
