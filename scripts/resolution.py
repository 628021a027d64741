#!/usr/bin/env python3
"""The continuum silo's resolution study: Qbar and its cost at four finest cell sizes.

    python3 scripts/resolution.py [--levels 6,7,8,9] [--L 14.0625] [--jobs 1] [--reuse]
        [--silo build/examples/silo] [--out out/resolution]

Runs the default silo (W = H = 90 d) with the outlet L at each maxlevel (finest cells of
W / 2^maxlevel: 1.41, 0.70, 0.35, 0.18 d for 6 to 9), each on one thread, to T0 (end_T0 =
1), into OUT/level_N/ (with --reuse a level whose summary.json exists is read, not run).

From the three finest levels (cell sizes h, h/2, h/4 and rates Q1, Q2, Q3) the observed
order p = log2((Q2 - Q1) / (Q3 - Q2)) and, if the differences keep their sign and p > 0,
the Richardson extrapolation Q_inf = Q3 + (Q3 - Q2) / (2^p - 1), and each level's distance
from it. If the differences change sign or p <= 0, Qbar is said not to converge (no
extrapolation): a finding about the model (plain mu(I) is ill-posed in some regimes), not
a failure of the script.

Writes OUT/resolution.json (per level: maxlevel, finest_cell, qbar, halves, T0, steps,
mean_leaves, seconds, cell_steps_per_s; order, qbar_extrapolated, converges) and
OUT/resolution.png (Qbar against the cell size, and the wall time), and prints the table.
"""
import argparse
import concurrent.futures
import json
import math
import os
import subprocess
import sys


def options():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--levels", default="6,7,8,9")
    p.add_argument("--L", type=float, default=14.0625)
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--reuse", action="store_true")
    p.add_argument("--silo", default="build/examples/silo")
    p.add_argument("--out", default="out/resolution")
    a = p.parse_args()
    try:
        a.levels = sorted(int(x) for x in a.levels.split(","))
    except ValueError:
        print("resolution: --levels %s: must be whole numbers separated by commas" % a.levels, file=sys.stderr)
        sys.exit(1)
    if len(a.levels) < 3:
        print("resolution: --levels: at least three levels (an order needs three rates)", file=sys.stderr)
        sys.exit(1)
    if not os.access(a.silo, os.X_OK):
        print("resolution: --silo %s: not an executable (build it: make build)" % a.silo, file=sys.stderr)
        sys.exit(1)
    return a


def run_level(a, n):
    out = os.path.join(a.out, "level_%d" % n)
    summary = os.path.join(out, "summary.json")
    if not (a.reuse and os.path.exists(summary)):
        c = [a.silo, "--maxlevel", str(n), "--L", repr(a.L), "--end-T0", "1", "--fields", "", "--quiet",
             "--out", out]
        r = subprocess.run(c, capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
        if r.returncode != 0:
            return {"maxlevel": n, "failed": True, "message": r.stderr.strip()}
    with open(summary) as f:
        s = json.load(f)
    return {"maxlevel": n, "failed": False, "finest_cell": s["parameters"]["finest_cell"], "qbar": s["qbar"],
            "qbar_first_half": s["qbar_first_half"], "qbar_second_half": s["qbar_second_half"], "T0": s["T0"],
            "steps": s["steps"], "mean_leaves": s["mean_leaves"], "seconds": s["seconds"],
            "cell_steps_per_s": s["cell_steps_per_s"]}


def study(runs):
    q1, q2, q3 = (r["qbar"] for r in runs[-3:])
    d1, d2 = q2 - q1, q3 - q2
    result = {"order": None, "qbar_extrapolated": None, "converges": False}
    if d1 != 0 and d2 != 0 and (d1 > 0) == (d2 > 0):
        p = math.log2(d1 / d2)
        result["order"] = p
        if p > 0:
            result["converges"] = True
            result["qbar_extrapolated"] = q3 + d2 / (2 ** p - 1)
    elif d2 == 0:
        result.update({"converges": True, "qbar_extrapolated": q3})
    for r in runs:
        q = result["qbar_extrapolated"]
        r["from_extrapolated"] = None if q is None else r["qbar"] / q - 1
    return result


def plot(a, runs, result):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9, 3.6))
    h = [r["finest_cell"] for r in runs]
    ax.plot(h, [r["qbar"] for r in runs], "ko-", label="Qbar")
    if result["qbar_extrapolated"] is not None:
        ax.axhline(result["qbar_extrapolated"], color="b", ls="--",
                   label="Richardson, order %.2f: %.2f" % (result["order"], result["qbar_extrapolated"]))
    values = [r["qbar"] for r in runs] + ([result["qbar_extrapolated"]] if result["qbar_extrapolated"] else [])
    margin = 0.1 * (max(values) - min(values))
    ax.set_ylim(min(values) - margin, max(values) + margin)
    ax.set_xscale("log", base=2)
    ax.set_xlabel("finest cell / d")
    ax.set_ylabel("Qbar")
    ax.legend(fontsize=8)
    bx.loglog(h, [r["seconds"] for r in runs], "ko-")
    bx.set_xscale("log", base=2)
    bx.set_xlabel("finest cell / d")
    bx.set_ylabel("wall seconds to T0 (one thread)")
    fig.suptitle("the default silo, L = %g d" % a.L, fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "resolution.png"), dpi=120)


def main():
    a = options()
    os.makedirs(a.out, exist_ok=True)
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        runs = list(pool.map(lambda n: run_level(a, n), a.levels))
    failed = [r for r in runs if r["failed"]]
    for r in failed:
        print("resolution: maxlevel %d failed: %s" % (r["maxlevel"], r["message"]), file=sys.stderr)
    if failed:
        sys.exit(2)
    result = study(runs)
    result.update({"L": a.L, "runs": runs})
    with open(os.path.join(a.out, "resolution.json"), "w") as f:
        json.dump(result, f, indent=2)
    plot(a, runs, result)
    print("| maxlevel | finest cell | Qbar | halves | T0 | from the extrapolation | steps | mean leaves | seconds "
          "| cell-steps/s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in runs:
        d = r["from_extrapolated"]
        print("| %d | %.3f d | %.3f | %.2f, %.2f | %.1f | %s | %d | %.0f | %.1f | %.2e |"
              % (r["maxlevel"], r["finest_cell"], r["qbar"], r["qbar_first_half"], r["qbar_second_half"], r["T0"],
                 "" if d is None else "%+.2f%%" % (100 * d), r["steps"], r["mean_leaves"], r["seconds"],
                 r["cell_steps_per_s"]))
    if result["converges"]:
        print("observed order %.2f, Richardson Qbar %.3f" % (result["order"], result["qbar_extrapolated"]))
    else:
        print("Qbar does not converge over these levels (order %s): no extrapolation"
              % ("%.2f" % result["order"] if result["order"] is not None else "undefined: the differences change sign"))


if __name__ == "__main__":
    main()
