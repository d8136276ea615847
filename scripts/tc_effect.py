#!/usr/bin/env python3
"""Effect of terrain characterization on PRT, from a `vtt bench --tc both --json` file.

Cases are paired by (environment, seed): the same terrain, start, goal and planner seed with
TC on and off. For each environment, prints the mean PRT statics calls and PRT seconds of
each mode over the pairs where both modes found a sequence, and the ratio on/off of the
means with a 95% percentile bootstrap interval (pairs resampled, 10 000 draws, fixed seed).

    python3 scripts/tc_effect.py bench.json
"""

import json
import random
import sys

DRAWS = 10_000


def ratio_ci(pairs, key):
    """Ratio of means (on / off) of `key` and its 95% bootstrap interval."""
    rng = random.Random(1)

    def ratio(sample):
        off = sum(p[1][key] for p in sample)
        return sum(p[0][key] for p in sample) / off if off else float("nan")

    draws = sorted(ratio([rng.choice(pairs) for _ in pairs]) for _ in range(DRAWS))
    return ratio(pairs), draws[int(0.025 * DRAWS)], draws[int(0.975 * DRAWS) - 1]


def main(path):
    cases = json.load(open(path))["cases"]
    by = {}
    for c in cases:
        by.setdefault((c["env"], c["seed"]), {})[c["tc"]] = c
    envs = sorted({c["env"] for c in cases})
    print("| environment | pairs | statics calls on / off | ratio [95% CI] "
          "| PRT s on / off | ratio [95% CI] |")
    print("|---|---|---|---|---|---|")
    for env in envs:
        pairs = [
            (m[True], m[False])
            for (e, _), m in sorted(by.items())
            if e == env and True in m and False in m
            and m[True]["prt_s"] is not None and m[False]["prt_s"] is not None
        ]
        if not pairs:
            print(f"| {env} | 0 | | | | |")
            continue
        row = [env, str(len(pairs))]
        for key, fmt in (("prt_statics_calls", "{:.0f}"), ("prt_s", "{:.3f}")):
            on = sum(p[0][key] for p in pairs) / len(pairs)
            off = sum(p[1][key] for p in pairs) / len(pairs)
            r, lo, hi = ratio_ci(pairs, key)
            row.append(f"{fmt.format(on)} / {fmt.format(off)}")
            row.append(f"{r:.2f} [{lo:.2f}, {hi:.2f}]")
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main(sys.argv[1])
