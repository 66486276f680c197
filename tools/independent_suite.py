#!/usr/bin/env python3
"""An independent held-out suite for Phase I, run through the `swirl` binary.

    cargo build --release -p swirl-cli
    python3 tools/independent_suite.py                      # 40 cases, seed 20261222
    python3 tools/independent_suite.py --cases 13 --keep /tmp/indep --bin target/release/swirl
    python3 tools/independent_suite.py --segment-arg=--plain   # the paper's plain pipeline

Nothing here comes from `swirl_segment::synthetic`: the dynamics, the
columns and the draws are written apart from it, in the standard library
only, so that the suite measures Phase I on data no default was chosen on.
It exits with status 1 when a call of the binary fails or writes an
invalid output (CI runs its first 13 cases for that). It is never used to
choose anything (docs/SEGMENTATION.md, "An independent
suite through the CLI"); it is only reported.

Every case is a folder of CSV files, one per demonstration, segmented with
`swirl segment DIR --out OUT.json` and default parameters. The truth is each
demonstration's arrival at each sub-goal: its first step within `RADIUS` of
the sub-goal (a reach) or the step that completes the arc (an arc), for the
last sub-goal too; dwells and pauses come after it. A found time matches a
true time of the same demonstration within `max(3, round(0.05 T))` steps,
one to one (the rule of `swirl_segment::score`); precision, recall and F1
pool the matches of a case. An output is valid when it parses, has one row
of times per demonstration, one time per region, non-decreasing and inside
the demonstration (a valid output with no region at all scores 0 and is
counted apart).

Three families of motion, none of them first-order linear feedback:
- `spring`: a second-order tracker, `v += w^2 (g - x) - 2 z w v`, `x += v`
  (damping ratio 0.75-1.2, so some reaches overshoot), velocity carried
  over from one sub-goal to the next;
- `trapezoid`: straight-line moves with a trapezoidal speed profile
  (accelerate, cruise, brake to arrive), starting from the speed it had;
- `arc`: constant-speed circular arcs of random bend and sense between
  sub-goals (2 or more position columns), extra columns moving linearly.
"""

import argparse
import json
import math
import random
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SEED = 20261222
RADIUS = 0.05
CAP = 600


def draw_case(rng, index):
    p = rng.choices([1, 2, 3], weights=[1, 6, 3])[0]
    family = rng.choices(["spring", "trapezoid", "arc"], weights=[4, 3, 3])[0]
    if family == "arc" and p < 2:
        family = "spring"
    return {
        "index": index,
        "demos": rng.choice([3, 4, 5, 6, 8, 10, 12, 15, 20]),
        "subgoals": rng.randint(2, 5),
        "dims": p,
        "family": family,
        # Per-step noise, log-uniform from low to high.
        "noise": 0.002 * 15.0 ** rng.random(),
        "noise_columns": rng.randint(1, 2) if rng.random() < 0.35 else 0,
        "constant_column": rng.random() < 0.3,
        "velocity_columns": rng.random() < 0.3,
        "end_dwell": rng.random() < 0.75,
        "start_dwell": rng.random() < 0.4,
        "pauses": rng.random() < 0.3,
        "speed_spread": rng.choice([0.0, 0.2, 0.35]),
        "seed": rng.getrandbits(48),
    }


def waypoints(rng, n, p):
    """`n` points in [-1, 1]^p, consecutive ones at least 0.6 apart."""
    for _ in range(1000):
        pts = [[rng.uniform(-1, 1) for _ in range(p)] for _ in range(n)]
        if all(dist(a, b) >= 0.6 for a, b in zip(pts, pts[1:])):
            return pts
    raise RuntimeError("no waypoints")


def dist(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))


def demo(case, rng, start, goals):
    """One demonstration: a list of observed positions and the true times."""
    p = case["dims"]
    sigma = case["noise"]
    speed = 1.0 + case["speed_spread"] * rng.uniform(-1, 1)
    jit = 0.02
    goals = [[g + rng.gauss(0, jit) for g in goal] for goal in goals]
    x = [s + rng.gauss(0, jit) for s in start]
    v = [0.0] * p
    path = [list(x)]
    truth = []

    def hold(n, at):
        nonlocal x, v
        for _ in range(n):
            x = [xi + 0.5 * (a - xi) + rng.gauss(0, sigma * 0.5) for xi, a in zip(x, at)]
            path.append(list(x))
        v = [0.0] * p

    if case["start_dwell"]:
        hold(rng.randint(1, 15), list(x))
    w = rng.uniform(0.1, 0.2) * speed
    z = rng.uniform(0.75, 1.2)
    vmax = rng.uniform(0.03, 0.06) * speed
    for i, g in enumerate(goals):
        steps = 0
        if case["family"] == "spring":
            while dist(x, g) >= RADIUS and steps < CAP:
                v = [vi + w * w * (gi - xi) - 2 * z * w * vi for vi, gi, xi in zip(v, g, x)]
                x = [xi + vi + rng.gauss(0, sigma) for xi, vi in zip(x, v)]
                path.append(list(x))
                steps += 1
        elif case["family"] == "trapezoid":
            s = math.sqrt(sum(vi * vi for vi in v))
            acc = vmax / 6.0
            while dist(x, g) >= RADIUS and steps < CAP:
                d = dist(x, g)
                s = min(vmax, s + acc, math.sqrt(2 * acc * d))
                u = [(gi - xi) / d for gi, xi in zip(g, x)]
                v = [s * ui for ui in u]
                x = [xi + vi + rng.gauss(0, sigma) for xi, vi in zip(x, v)]
                path.append(list(x))
                steps += 1
        else:
            a = list(x)
            chord = dist(a, g)
            bend = rng.uniform(0.15, 0.45) * rng.choice([-1, 1])
            # Circle through a and g whose sagitta is bend * chord.
            h = abs(bend) * chord
            radius = (chord * chord / 4 + h * h) / (2 * h)
            half = math.asin(min(1.0, (chord / 2) / radius))
            sweep = 2 * half
            length = radius * sweep
            n = max(4, int(round(length / vmax)))
            mid = [(ai + gi) / 2 for ai, gi in zip(a, g)]
            perp = [-(g[1] - a[1]) / chord, (g[0] - a[0]) / chord]
            sign = 1 if bend > 0 else -1
            off = radius - h
            centre = [mid[0] - sign * off * perp[0], mid[1] - sign * off * perp[1]]
            th_a = math.atan2(a[1] - centre[1], a[0] - centre[0])
            th_g = math.atan2(g[1] - centre[1], g[0] - centre[0])
            dth = (th_g - th_a + math.pi) % (2 * math.pi) - math.pi
            for t in range(1, n + 1):
                f = t / n
                th = th_a + dth * f
                plan = [centre[0] + radius * math.cos(th), centre[1] + radius * math.sin(th)]
                plan += [ai + (gi - ai) * f for ai, gi in zip(a[2:], g[2:])]
                x = [q + rng.gauss(0, sigma) for q in plan]
                path.append(list(x))
        truth.append(len(path) - 1)
        if i + 1 < len(goals) and case["pauses"] and rng.random() < 0.5:
            hold(rng.randint(3, 15), g)
    if case["end_dwell"]:
        hold(rng.randint(10, 30), goals[-1])
    # Observation noise on top of the motion's own noise.
    obs = [[q + rng.gauss(0, sigma * 0.5) for q in row] for row in path]
    return obs, truth


def columns(case, obs, rng):
    p = case["dims"]
    names = [f"x{j}" for j in range(p)]
    rows = [list(r) for r in obs]
    for j in range(case["noise_columns"]):
        names.append(f"n{j}")
        for r in rows:
            r.append(rng.gauss(0, 0.3))
    if case["constant_column"]:
        names.append("c0")
        for r in rows:
            r.append(2.0)
    if case["velocity_columns"]:
        for j in range(p):
            names.append(f"v{j}")
        for t, r in enumerate(rows):
            prev = obs[t - 1] if t > 0 else obs[0]
            r.extend(obs[t][j] - prev[j] for j in range(p))
    return names, rows


def generate(case, folder):
    rng = random.Random(case["seed"])
    pts = waypoints(rng, case["subgoals"] + 1, case["dims"])
    start, goals = pts[0], pts[1:]
    truths, lengths = [], []
    folder.mkdir(parents=True)
    for d in range(case["demos"]):
        obs, truth = demo(case, rng, start, goals)
        names, rows = columns(case, obs, rng)
        with open(folder / f"demo_{d:02}.csv", "w") as f:
            f.write(",".join(names) + "\n")
            for r in rows:
                f.write(",".join(f"{v:.6f}" for v in r) + "\n")
        truths.append(truth)
        lengths.append(len(rows))
    return truths, lengths


def tolerance(n):
    return max(3, int(math.floor(0.05 * n + 0.5)))


def matches(found, truth, tol):
    d, t = sorted(found), sorted(truth)
    i = j = m = 0
    while i < len(d) and j < len(t):
        if abs(d[i] - t[j]) <= tol:
            m, i, j = m + 1, i + 1, j + 1
        elif d[i] < t[j]:
            i += 1
        else:
            j += 1
    return m


def score(found, truth, lengths):
    m = sum(matches(f, t, tolerance(n)) for f, t, n in zip(found, truth, lengths))
    nd = sum(len(f) for f in found)
    nt = sum(len(t) for t in truth)
    prec = m / nd if nd else (1.0 if nt == 0 else 0.0)
    rec = m / nt if nt else 1.0
    return 2 * prec * rec / (prec + rec) if prec + rec > 0 else 0.0


def valid(seg, lengths):
    tr = seg.get("transitions")
    k = len(seg.get("regions", []))
    if not isinstance(tr, list) or len(tr) != len(lengths):
        return False
    for row, n in zip(tr, lengths):
        if len(row) != k or any(not (0 <= t < n) for t in row):
            return False
        if any(a > b for a, b in zip(row, row[1:])):
            return False
    return True


def tag(c):
    extra = "".join(
        s
        for on, s in [
            (c["noise_columns"] > 0, "-n"),
            (c["constant_column"], "-c"),
            (c["velocity_columns"], "-v"),
            (c["end_dwell"], "-de"),
            (c["start_dwell"], "-ds"),
            (c["pauses"], "-p"),
        ]
        if on
    )
    return f"i{c['index']:02}-{c['family']}{c['demos']}x{c['subgoals']}-{c['dims']}d-s{c['noise']:.3f}{extra}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", type=int, default=40)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--bin", default="target/release/swirl")
    ap.add_argument("--keep", help="write the cases and outputs here (must not exist)")
    ap.add_argument(
        "--segment-arg",
        action="append",
        default=[],
        help="one more argument for `swirl segment` (repeat; e.g. --segment-arg=--plain)",
    )
    args = ap.parse_args()
    if not Path(args.bin).is_file():
        sys.exit(f"{args.bin}: no such binary (cargo build --release -p swirl-cli)")
    rng = random.Random(args.seed)
    cases = [draw_case(rng, i) for i in range(args.cases)]
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="swirl-indep-"))
    if args.keep:
        if root.exists():
            sys.exit(f"{root}: already exists")
        root.mkdir(parents=True)
    f1s, right, n_valid, empty, secs = [], 0, 0, 0, 0.0
    try:
        for c in cases:
            folder = root / tag(c)
            truth, lengths = generate(c, folder)
            out = root / f"{tag(c)}.json"
            t0 = time.perf_counter()
            run = subprocess.run(
                [args.bin, "segment", str(folder), "--out", str(out), *args.segment_arg],
                capture_output=True,
                text=True,
            )
            secs += time.perf_counter() - t0
            if run.returncode != 0:
                print(f"  {tag(c):44} error: {run.stderr.strip()}")
                f1s.append(0.0)
                continue
            seg = json.loads(out.read_text())
            ok = valid(seg, lengths)
            n_valid += ok
            f1 = score(seg["transitions"], truth, lengths) if ok else 0.0
            k = len(seg["regions"])
            right += k == c["subgoals"]
            f1s.append(f1)
            empty += ok and k == 0
            note = "" if not ok else (" NO REGION" if k == 0 else "")
            print(f"  {tag(c):44} k={c['subgoals']} found={k} F1={f1:.3f}{note or ('' if ok else ' INVALID')}")
    finally:
        if not args.keep:
            shutil.rmtree(root, ignore_errors=True)
    n = len(cases)
    failed = n - n_valid
    label = " ".join(args.segment_arg) or "default"
    print(
        f"| independent suite (seed {args.seed}, {n} cases, {label}) | mean F1 {sum(f1s) / n:.3f} "
        f"| right k {right}/{n} | valid {n_valid}/{n} ({empty} with no region) "
        f"| {secs:.2f} s in `swirl segment` |"
    )
    if failed:
        sys.exit(f"independent_suite: {failed} of {n} cases failed or gave an invalid output")


if __name__ == "__main__":
    main()
