//! Load beside the benchmark: threads that spin on a core each until dropped, so that the
//! process graph and the in-process path are measured on shared cores, as on a robot's
//! computer (perception, control and logging run there too).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

/// `n` busy-loop threads, running from [`Load::start`] until drop.
pub struct Load {
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
}

impl Load {
    /// Starts `n` spinning threads (none for 0).
    pub fn start(n: usize) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let threads = (0..n)
            .map(|k| {
                let stop = stop.clone();
                std::thread::Builder::new()
                    .name(format!("vtt-bench-load-{k}"))
                    .spawn(move || spin(&stop))
                    .expect("spawn a load thread")
            })
            .collect();
        Self { stop, threads }
    }
}

fn spin(stop: &AtomicBool) {
    let mut x = 1u64;
    while !stop.load(Ordering::Relaxed) {
        for _ in 0..4096 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
    }
}

impl Drop for Load {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}
