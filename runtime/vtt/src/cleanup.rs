//! Nothing of a launch is left behind: its shared memory in /dev/shm carries the launch's
//! prefix and everything else lives under the launch's root directory, so both can be removed
//! whole, and those of a launcher that died (SIGKILL) are found by the pid in their names.

use std::path::{Path, PathBuf};

/// Where POSIX shared memory lives.
pub const SHM_DIR: &str = "/dev/shm";
pub use vtt_node::transport::ROOT_PARENT;

/// The private namespace of one launch.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LaunchNamespace {
    /// iceoryx2 file prefix, `vtt<pid>_<nonce>_`.
    pub prefix: String,
    /// iceoryx2 root directory, `<ROOT_PARENT>/<pid>_<nonce>/`.
    pub root: PathBuf,
}

impl LaunchNamespace {
    /// A fresh namespace for the current process.
    pub fn new() -> Self {
        let pid = std::process::id();
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let nonce = (nanos as u64 ^ ((pid as u64) << 32)) % 0xffff_ffff;
        Self {
            prefix: format!("vtt{pid}_{nonce:08x}_"),
            root: Path::new(ROOT_PARENT).join(format!("{pid}_{nonce:08x}")),
        }
    }

    /// Files of this launch still present (shared memory and root directory entries).
    pub fn leftovers(&self) -> Vec<PathBuf> {
        let mut out = shm_entries(|n| n.starts_with(&self.prefix));
        if self.root.exists() {
            out.push(self.root.clone());
        }
        out
    }

    /// Removes everything of this launch; returns what could not be removed.
    pub fn remove(&self) -> Vec<PathBuf> {
        for p in shm_entries(|n| n.starts_with(&self.prefix)) {
            let _ = std::fs::remove_file(p);
        }
        let _ = std::fs::remove_dir_all(&self.root);
        self.leftovers()
    }
}

impl Default for LaunchNamespace {
    fn default() -> Self {
        Self::new()
    }
}

fn shm_entries(keep: impl Fn(&str) -> bool) -> Vec<PathBuf> {
    let Ok(dir) = std::fs::read_dir(SHM_DIR) else {
        return vec![];
    };
    dir.flatten()
        .filter(|e| e.file_name().to_str().is_some_and(&keep))
        .map(|e| e.path())
        .collect()
}

/// The launcher pid encoded in a vtt file name (`vtt<pid>_...` or `<pid>_...`).
fn pid_of(name: &str) -> Option<i32> {
    let digits: String = name
        .strip_prefix("vtt")
        .unwrap_or(name)
        .chars()
        .take_while(|c| c.is_ascii_digit())
        .collect();
    digits.parse().ok()
}

fn alive(pid: i32) -> bool {
    // SAFETY: kill with signal 0 only checks that the process exists.
    unsafe { libc::kill(pid, 0) == 0 || *libc::__errno_location() == libc::EPERM }
}

/// Removes the files of launches whose launcher is no longer alive; returns how many entries
/// were removed.
pub fn remove_stale() -> usize {
    let mut removed = 0;
    let stale = |name: &str| pid_of(name).is_some_and(|p| !alive(p));
    for p in shm_entries(|n| n.starts_with("vtt") && stale(n)) {
        if std::fs::remove_file(&p).is_ok() {
            removed += 1;
        }
    }
    if let Ok(dir) = std::fs::read_dir(ROOT_PARENT) {
        for e in dir.flatten() {
            if e.file_name().to_str().is_some_and(stale)
                && std::fs::remove_dir_all(e.path()).is_ok()
            {
                removed += 1;
            }
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pid_is_read_from_names() {
        assert_eq!(pid_of("vtt1234_00ab_iox2_x"), Some(1234));
        assert_eq!(pid_of("1234_00ab"), Some(1234));
        assert_eq!(pid_of("iox2_foo"), None);
        assert!(alive(std::process::id() as i32));
    }

    #[test]
    fn stale_files_of_dead_launchers_are_removed() {
        // A pid far above pid_max cannot be alive.
        let name = format!("{SHM_DIR}/vtt999999999_deadbeef_test");
        std::fs::write(&name, b"x").unwrap();
        let dir = Path::new(ROOT_PARENT).join("999999999_deadbeef");
        std::fs::create_dir_all(&dir).unwrap();
        assert!(remove_stale() >= 2);
        assert!(!Path::new(&name).exists() && !dir.exists());
    }
}
