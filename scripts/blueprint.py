#!/usr/bin/env python3
"""Writes the vtt Rerun blueprint (scripts/vtt.rbl by default): the 3-D scene large on the
left, member forces, member lengths and friction/stability plots stacked on the right, the
time panel on `plan_time`.

    python3 scripts/blueprint.py [OUT.rbl]
    rerun out/holes/recording.rrd scripts/vtt.rbl

Needs `pip install rerun-sdk==0.36.3` (the version plugins/viz links).
"""
import sys

import rerun.blueprint as rrb

out = sys.argv[1] if len(sys.argv) > 1 else "scripts/vtt.rbl"
blueprint = rrb.Blueprint(
    rrb.Horizontal(
        rrb.Spatial3DView(
            name="terrain, tree, sequence, robot",
            origin="/",
            contents=["/terrain", "/plan/**", "/prt/**", "/robot/**"],
            eye_controls=rrb.EyeControls3D(
                position=[15.0, -9.0, 13.0], look_target=[15.0, 10.0, 0.0], eye_up=[0.0, 0.0, 1.0]
            ),
        ),
        rrb.Vertical(
            rrb.TimeSeriesView(name="member force (N, tension +)", origin="/plots/member_force"),
            rrb.TimeSeriesView(name="member length (m)", origin="/plots/member_length"),
            rrb.TimeSeriesView(
                name="friction ratio, stability margin (m)",
                contents=["/plots/friction_ratio", "/plots/stability_margin"],
            ),
        ),
        column_shares=[3, 2],
    ),
    rrb.TimePanel(timeline="plan_time", play_state="following"),
    collapse_panels=True,
)
blueprint.save("vtt", out)
print(out)
