//! Mode web: Rerun's web viewer, served over HTTP by the `rerun` CLI beside the recording's
//! gRPC server, so that a person opens one URL in a browser. The page is the viewer's own
//! (WebAssembly); the browser then reads the recording straight from the gRPC server.

use std::net::{TcpStream, ToSocketAddrs};
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::sink::{on_path, Server, SinkError};

/// How long the web viewer's HTTP server may take to listen.
const START_TIMEOUT: Duration = Duration::from_secs(20);

/// A running `rerun --web-viewer`, in a process group of its own (the `rerun` on PATH is
/// often a Python wrapper that starts the viewer binary as its child); the whole group is
/// stopped when this is dropped.
pub struct WebViewer {
    child: Child,
    /// The page to open: the viewer, told where the recording is.
    pub url: String,
}

impl WebViewer {
    /// Starts the web viewer on `server`'s address at `port`, pointed at `server`, its output
    /// in `log`; returns once it listens.
    pub fn start(server: &Server, port: u16, log: &Path) -> Result<Self, SinkError> {
        if !on_path("rerun") {
            return Err(SinkError::Web(format!(
                "no `rerun` on PATH to host the web viewer; install it with `pip install rerun-sdk=={}`",
                crate::RERUN_VERSION
            )));
        }
        let out = std::fs::File::create(log)
            .map_err(|e| SinkError::Web(format!("{}: {e}", log.display())))?;
        let err = out
            .try_clone()
            .map_err(|e| SinkError::Web(format!("{}: {e}", log.display())))?;
        let child = Command::new("rerun")
            .args(["--web-viewer", "--bind", &server.bind, "--web-viewer-port"])
            .arg(port.to_string())
            .arg(server.url())
            .process_group(0)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .spawn()
            .map_err(|e| SinkError::Web(format!("starting rerun: {e}")))?;
        let viewer = Self {
            child,
            url: page_url(server, port),
        };
        viewer.wait_listening(server, port, log)?;
        Ok(viewer)
    }

    fn wait_listening(&self, server: &Server, port: u16, log: &Path) -> Result<(), SinkError> {
        let addr = (server.bind.as_str(), port)
            .to_socket_addrs()
            .ok()
            .and_then(|mut a| a.next())
            .ok_or_else(|| SinkError::Web(format!("{}:{port} is not an address", server.bind)))?;
        let t = Instant::now();
        while TcpStream::connect_timeout(&addr, Duration::from_millis(200)).is_err() {
            if t.elapsed() > START_TIMEOUT {
                return Err(SinkError::Web(format!(
                    "the web viewer did not listen on {addr} within {START_TIMEOUT:?} (its output: {})",
                    log.display()
                )));
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        Ok(())
    }
}

impl Drop for WebViewer {
    fn drop(&mut self) {
        // The group's id is the leader's pid; SIGKILL, as the server holds nothing to save.
        let group = self.child.id() as libc::pid_t;
        unsafe { libc::kill(-group, libc::SIGKILL) };
        let _ = self.child.wait();
    }
}

/// `http://HOST:PORT/?url=<the gRPC URL, percent-encoded>`: the page Rerun's web viewer
/// opens the recording from.
pub fn page_url(server: &Server, port: u16) -> String {
    format!(
        "http://{}:{port}/?url={}",
        server.host(),
        percent_encode(&server.url())
    )
}

/// Percent-encodes everything but RFC 3986's unreserved characters (a query value).
fn percent_encode(s: &str) -> String {
    s.bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn server(bind: &str) -> Server {
        Server {
            bind: bind.into(),
            port: 9877,
            memory_limit: "25%".into(),
        }
    }

    #[test]
    fn the_page_carries_the_grpc_url() {
        assert_eq!(
            page_url(&server("127.0.0.1"), 9090),
            "http://127.0.0.1:9090/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A9877%2Fproxy"
        );
        assert_eq!(
            page_url(&server("::1"), 9090),
            "http://[::1]:9090/?url=rerun%2Bhttp%3A%2F%2F%5B%3A%3A1%5D%3A9877%2Fproxy"
        );
    }
}
