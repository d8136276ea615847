//! The vtt layout, sent with every stream (save, connect, spawn, serve) as the recording's
//! blueprint, active and default, so that whatever viewer opens it first shows the vtt view:
//! the 3-D scene large on the left (terrain, tree, sequence, robot; z up), member forces,
//! member lengths and friction ratio with stability margin stacked on the right, the time panel
//! following `plan_time`. `scripts/blueprint.py` writes the same layout as `scripts/vtt.rbl`
//! for recordings made before it travelled with the data.

use rerun::blueprint::{Blueprint, Horizontal, Spatial3DView, TimePanel, TimeSeriesView, Vertical};

use crate::scene::PLAN_TIMELINE;

/// Name of the 3-D view.
pub const SCENE_VIEW: &str = "terrain, tree, sequence, robot";
/// Names of the plot views, top to bottom.
pub const PLOT_VIEWS: [&str; 3] = [
    "member force (N, tension +)",
    "member length (m)",
    "friction ratio, stability margin (m)",
];

/// The vtt blueprint.
pub fn blueprint() -> Blueprint {
    let scene = Spatial3DView::new(SCENE_VIEW)
        .with_origin("/")
        .with_contents(["/terrain", "/plan/**", "/prt/**", "/robot/**"]);
    let plots = Vertical::new([
        TimeSeriesView::new(PLOT_VIEWS[0])
            .with_origin("/plots/member_force")
            .into(),
        TimeSeriesView::new(PLOT_VIEWS[1])
            .with_origin("/plots/member_length")
            .into(),
        TimeSeriesView::new(PLOT_VIEWS[2])
            .with_contents(["/plots/friction_ratio", "/plots/stability_margin"])
            .into(),
    ]);
    Blueprint::new(Horizontal::new([scene.into(), plots.into()]).with_column_shares([3.0, 2.0]))
        .with_time_panel(TimePanel::new().with_timeline(PLAN_TIMELINE))
}
