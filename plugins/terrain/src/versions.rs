//! The map during a run: each `[[terrain.change]]` when the robot's clock (the executor's
//! `state`) reaches it, and with `[terrain] watch = true` the map file read again whenever it
//! is replaced, published as the next mesh version (2, 3, ...) and written as
//! `terrain-v<N>.obj`.

use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime};

use vtt_node::{Event, Flow, Input, NodeContext, Refresh, SdkError, Wakeable};
use vtt_schemas::config::TerrainChange;
use vtt_schemas::RobotState;

use crate::classify::{characterize, SlopeRule};
use crate::{TerrainError, TerrainMesh};

/// How often a watched file is looked at.
pub const WATCH_PERIOD: Duration = Duration::from_millis(200);

/// A map file watched for replacement, and how the node reads it.
pub struct Watch<'a> {
    /// The file.
    pub path: PathBuf,
    /// Reads it into a mesh as at start-up.
    pub reload: &'a dyn Fn() -> Result<TerrainMesh, TerrainError>,
    /// Its modification time and length ([`stamp`]) taken before start-up read it: a file
    /// replaced while the first mesh was built and sent is a newer version.
    pub read_at: Option<(SystemTime, u64)>,
}

/// Where the versions come from and where they go.
pub struct Versions<'a> {
    /// The graph's changes, in time order.
    pub changes: &'a [TerrainChange],
    /// The slope rule (`terrain-slope`), or none (`terrain-none`).
    pub rule: Option<&'a SlopeRule>,
    /// Sends a mesh as a version.
    pub publish: &'a dyn Fn(&TerrainMesh, u32) -> Result<(), SdkError>,
    /// The mesh writers, refreshed for readers that join late.
    pub outputs: [&'a dyn Refresh; 2],
    /// The map file watched, if any.
    pub watch: Option<Watch<'a>>,
}

/// The map as published so far.
struct Published {
    mesh: TerrainMesh,
    version: u32,
    next_change: usize,
    /// The watched file's modification time and length when last read.
    stamp: Option<(SystemTime, u64)>,
}

/// The watched file's modification time and length.
pub fn stamp(path: &std::path::Path) -> Option<(SystemTime, u64)> {
    let m = std::fs::metadata(path).ok()?;
    Some((m.modified().ok()?, m.len()))
}

impl Versions<'_> {
    /// Publishes every version as it comes, until the changes are done and no file is
    /// watched, or on stop.
    pub fn play(
        &self,
        ctx: &NodeContext,
        state_in: Option<&Input<RobotState>>,
        mesh: TerrainMesh,
    ) -> Result<(), Box<dyn std::error::Error>> {
        ctx.ready();
        let stamp = self.watch.as_ref().and_then(|w| w.read_at);
        let mut st = Published {
            mesh,
            version: 1,
            next_change: 0,
            stamp,
        };
        let [v, t] = self.outputs;
        let mut wake: Vec<&dyn Wakeable> = vec![v.as_wakeable(), t.as_wakeable()];
        wake.extend(state_in.map(|s| s as &dyn Wakeable));
        let timeout = self.watch.as_ref().map(|_| WATCH_PERIOD);
        let result = ctx.events(
            &wake,
            timeout,
            |event| -> Result<Flow, Box<dyn std::error::Error>> {
                if event == Event::Stop {
                    return Err(SdkError::StopRequested.into());
                }
                self.outputs.iter().for_each(|o| o.refresh());
                let mut t = f64::NEG_INFINITY;
                while let Some(s) = state_in.map(Input::try_recv).transpose()?.flatten() {
                    t = t.max(s.t);
                }
                while st.next_change < self.changes.len() && self.changes[st.next_change].at_s <= t
                {
                    self.change(ctx, &mut st, t)?;
                }
                self.reread(ctx, &mut st)?;
                let done = st.next_change == self.changes.len() && self.watch.is_none();
                Ok(if done { Flow::Break } else { Flow::Continue })
            },
        );
        match result {
            Err(e) if matches!(e.downcast_ref(), Some(SdkError::StopRequested)) => Ok(()),
            r => r,
        }
    }

    /// Applies the next change at robot time `t` and publishes it.
    fn change(
        &self,
        ctx: &NodeContext,
        st: &mut Published,
        t: f64,
    ) -> Result<(), Box<dyn std::error::Error>> {
        let k = st.next_change;
        let c = &self.changes[k];
        let clock = Instant::now();
        let applied = crate::change::apply(&mut st.mesh, c, self.rule)
            .map_err(|e| format!("[[terrain.change]] {k}: {e}"))?;
        st.next_change += 1;
        let version = self.send(ctx, st)?;
        ctx.info(&format!(
            "terrain: version {version} at t = {t:.2} s: {:?} of {:.2} m at ({:.2}, {:.2}), {:.2} x {:.2} m: {} vertices moved, {} triangles characterized again, {:.3} s",
            c.kind, c.height, c.center[0], c.center[1], c.size[0], c.size[1],
            applied.moved, applied.reclassified, clock.elapsed().as_secs_f64()
        ));
        Ok(())
    }

    /// Reads the watched file again when it was replaced and publishes it; a file that cannot
    /// be read (still being written) is reported and tried again when it changes next.
    fn reread(
        &self,
        ctx: &NodeContext,
        st: &mut Published,
    ) -> Result<(), Box<dyn std::error::Error>> {
        let Some(w) = &self.watch else { return Ok(()) };
        let now = stamp(&w.path);
        if now.is_none() || now == st.stamp {
            return Ok(());
        }
        st.stamp = now;
        let clock = Instant::now();
        match (w.reload)() {
            Ok(mut mesh) => {
                if let Some(rule) = self.rule {
                    characterize(&mut mesh, rule);
                }
                st.mesh = mesh;
                let version = self.send(ctx, st)?;
                ctx.info(&format!(
                    "terrain: version {version}: {} replaced, read again in {:.3} s",
                    w.path.display(),
                    clock.elapsed().as_secs_f64()
                ));
            }
            Err(e) => ctx.warn(&format!(
                "terrain: {} changed but cannot be read ({e}); version {} stays",
                w.path.display(),
                st.version
            )),
        }
        Ok(())
    }

    /// Publishes the mesh as the next version and writes its OBJ; returns the version.
    fn send(
        &self,
        ctx: &NodeContext,
        st: &mut Published,
    ) -> Result<u32, Box<dyn std::error::Error>> {
        st.version += 1;
        (self.publish)(&st.mesh, st.version)?;
        write_obj(ctx, &st.mesh, st.version)?;
        Ok(st.version)
    }
}

/// Writes version `version` of the mesh as `terrain.obj` (version 1) or
/// `terrain-v<version>.obj` into the out dir.
pub fn write_obj(ctx: &NodeContext, mesh: &TerrainMesh, version: u32) -> Result<(), String> {
    let obj = ctx.out_dir().join(vtt_node::files::terrain_obj(version));
    vtt_node::files::write_atomic_with(&obj, |w| mesh.write_obj(w))
        .map_err(|e| format!("{}: {e}", obj.display()))
}
