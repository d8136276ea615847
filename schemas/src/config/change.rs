//! `[[terrain.change]]`: changes of the map during a run, each published as a new terrain
//! version when the robot's clock reaches it.

use serde::{Deserialize, Serialize};

/// What a change does to the ground under its footprint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChangeKind {
    /// A block dropped on the ground: the ground under the footprint rises to `height` above
    /// the highest ground there (a flat top).
    Box,
    /// A pit opened: the ground under the footprint sinks to `height` below the lowest ground
    /// there (a flat bottom).
    Pit,
    /// The ground re-measured: under the footprint it moves up by `height` (negative: down),
    /// its shape kept.
    Raise,
}

/// One change of the map. Metres, world frame, z up; the footprint is the axis-aligned
/// rectangle of `size` centred on `center`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainChange {
    /// Robot time at which the change is published, seconds of the executed trajectory (the
    /// executor's `state`), so a change meets the robot at the same place at any `speed`.
    pub at_s: f64,
    /// What it does.
    pub kind: ChangeKind,
    /// Centre of the footprint [x, y], metres.
    pub center: [f64; 2],
    /// Footprint [along x, along y], metres.
    pub size: [f64; 2],
    /// Height of the box, depth of the pit, or the raise, metres.
    pub height: f64,
}

impl TerrainChange {
    /// Checks one change; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.at_s.is_finite() && self.at_s >= 0.0) {
            return Err(format!("`at_s` must be >= 0 seconds, got {}", self.at_s));
        }
        if !self.center.iter().all(|v| v.is_finite()) {
            return Err("`center` must be finite".into());
        }
        if !self.size.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(format!("`size` must be positive, got {:?}", self.size));
        }
        let ok = match self.kind {
            ChangeKind::Raise => self.height.is_finite(),
            _ => self.height.is_finite() && self.height > 0.0,
        };
        if !ok {
            return Err(format!(
                "`height` must be a positive number of metres (a raise may be negative), got {}",
                self.height
            ));
        }
        Ok(())
    }

    /// True when (x, y) lies on the footprint, edges included.
    pub fn covers(&self, x: f64, y: f64) -> bool {
        (x - self.center[0]).abs() <= 0.5 * self.size[0]
            && (y - self.center[1]).abs() <= 0.5 * self.size[1]
    }
}

/// Checks the changes, in order of `at_s`; the message names the change (`change[k]`).
pub fn validate_changes(changes: &[TerrainChange]) -> Result<(), String> {
    for (k, c) in changes.iter().enumerate() {
        c.validate().map_err(|e| format!("change[{k}]: {e}"))?;
        if k > 0 && c.at_s < changes[k - 1].at_s {
            return Err(format!(
                "change[{k}]: `at_s` {} comes before change[{}]'s {}; list changes in time order",
                c.at_s,
                k - 1,
                changes[k - 1].at_s
            ));
        }
    }
    Ok(())
}
