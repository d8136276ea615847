//! A thread of the launcher that works until it is asked to finish (the recorder, the player).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

/// A running background thread whose work returns an `R`.
pub struct Background<R> {
    stop: Arc<AtomicBool>,
    thread: JoinHandle<R>,
}

impl<R: Send + 'static> Background<R> {
    /// Starts thread `name` running `work`, which should return soon after its flag is set.
    pub fn spawn(
        name: &str,
        work: impl FnOnce(&AtomicBool) -> R + Send + 'static,
    ) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || work(&flag))?;
        Ok(Self { stop, thread })
    }

    /// True once the work has returned (or panicked) without waiting for the flag.
    pub fn ended(&self) -> bool {
        self.thread.is_finished()
    }

    /// Sets the flag and waits for the work's result (`None` if it panicked).
    pub fn finish(self) -> Option<R> {
        self.stop.store(true, Ordering::Release);
        self.thread.join().ok()
    }
}
