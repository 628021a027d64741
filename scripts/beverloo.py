#!/usr/bin/env python3
"""The Beverloo series of the continuum silo: the study's outlets, run in parallel, fitted.

    python3 scripts/beverloo.py [--jobs 2] [--threads 1] [--W 90] [--mu-s 0.32] [--dmu 0.28]
        [--mix arithmetic|harmonic] [--walls no-slip|free-slip|free-slip-sides]
        [--maxlevel N] [--outlets 5.625,8.4375,...] [--silo build/examples/silo]
        [--out out/beverloo]

Runs `silo` once per outlet width L (the study's L/d = 5.625, 8.4375, 11.25, 14.0625,
16.875, 19.6875, 22.5 by default), each on --threads threads (1), --jobs of them at a time,
each to T0 (end_T0 = 1: the discharge, not the creep after it), into OUT/L_<L>/. The finest cell is
W / 2^maxlevel (default 6 for W = 90 d, 7 for W = 180 d: cells of 1.41 d either way).

A run whose rate is not steady is marked and left out of the fit: the slopes of the two
halves of the Qbar window (0.9 >= V/V0 >= 0.4) differing by more than 10% of Qbar (a jam
or an intermittent flow), or a run that never reached V/V0 = 0.4 (no Qbar). The others are
fitted to the 2D Beverloo law

    Qbar = C (L/d - k)^(3/2)      (Q = C sqrt(g) (L - k d)^(3/2), Qbar = Q / (sqrt(g) d^(3/2)))

by least squares on Qbar (Gauss-Newton from the straight-line fit of Qbar^(2/3) against
L/d), with the standard errors of C and k from the residuals (the diagonal of
s^2 (J^T J)^-1, s^2 the residual variance with n - 2 degrees of freedom; none with 2 runs).

Writes OUT/beverloo.json: C, k, C_error, k_error, the settings, and per run L, qbar, its
two halves, steady, evacuated_fraction (at T0), T0, seconds (wall), steps, mean_leaves;
and OUT/beverloo.png: Qbar against L/d with the fit. Exit 1 on bad options (one line),
2 if a run failed or fewer than two runs are steady.

--discrete runs the same series with the Contact Dynamics silo (silo_discrete, beside
--silo; --H sets the fill height of both), each run to its own end (1.5 T0, or clogged),
the first alone, on jobs x threads threads, so that the settled pile it deposits is cached
(OUT/cache) for the others.
A clogged run is marked and left out. Qbar is fitted twice: counted in bulk area (grain
area over the packing fraction, the continuum's measure: C, k) and in grain area
(C_grain_area, k_grain_area). --dt and --cap set its time step and sweeps per step (the
program's defaults, 1e-3 and 1000, converge at W = 30 d; W = 90 d needs 2e-3 and 20000,
docs/silo_discrete.md). Each run records its solver's figures (mean_sweeps,
cap_hit_fraction, max_interpenetration) and whether it is converged in the issue's sense
(the cap hit on less than 1 % of the steps, no overlap above 1e-3 d); a run that is not is
named on the terminal and counted in the JSON (unconverged_runs), and still fitted. The
friction law and walls options do not apply to it.

A series resumes where it stopped. Each run writes a checkpoint every --checkpoint-every
time units (10) and records its command line in OUT/L_<L>/series_run.json. Started again
with the same settings, the series takes a run whose summary.json is there as it is
("reused"), continues an unfinished one from its last checkpoint to the same bits as a run
straight through ("continued"), and starts afresh a run of other settings; --fresh starts
every run afresh. A continued continuum run's `seconds` count since its restart, a
discrete run's the whole run's. --no-plot leaves beverloo.png out (no matplotlib needed).
"""
import argparse
import concurrent.futures
import json
import math
import os
import shutil
import subprocess
import sys

STUDY_OUTLETS = [5.625, 8.4375, 11.25, 14.0625, 16.875, 19.6875, 22.5]


def options():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--jobs", type=int, default=int(os.environ.get("JOBS", "2")))
    p.add_argument("--threads", type=int, default=1,
                   help="threads per run (the first discrete run, alone: jobs x threads)")
    p.add_argument("--W", type=float, default=90.0)
    p.add_argument("--H", type=float, default=90.0)
    p.add_argument("--discrete", action="store_true")
    p.add_argument("--dt", type=float, default=0.0, help="discrete: time step (0: the program's)")
    p.add_argument("--cap", type=int, default=0, help="discrete: sweeps per step at most (0: the program's)")
    p.add_argument("--mu-s", type=float, default=0.32)
    p.add_argument("--dmu", type=float, default=0.28)
    p.add_argument("--mix", default="arithmetic")
    p.add_argument("--walls", default="no-slip")
    p.add_argument("--maxlevel", type=int, default=0, help="0: 6 + log2(W / 90)")
    p.add_argument("--outlets", default=",".join(str(x) for x in STUDY_OUTLETS))
    p.add_argument("--silo", default="build/examples/silo")
    p.add_argument("--out", default="out/beverloo")
    p.add_argument("--checkpoint-every", type=float, default=10.0,
                   help="time units between a run's checkpoints (the series resumes from them)")
    p.add_argument("--fresh", action="store_true", help="start every run afresh, whatever was there")
    p.add_argument("--no-plot", action="store_true", help="no beverloo.png")
    a = p.parse_args()
    bad = None
    try:
        a.outlets = [float(x) for x in a.outlets.split(",")]
    except ValueError:
        bad = "--outlets %s: must be widths in d separated by commas" % a.outlets
    if a.jobs < 1:
        bad = "--jobs %d: must be at least 1" % a.jobs
    elif a.threads < 1:
        bad = "--threads %d: must be at least 1" % a.threads
    elif not 0 < a.checkpoint_every <= 10000:
        bad = "--checkpoint-every %g: must be in (0, 10000]" % a.checkpoint_every
    elif (a.dt or a.cap) and not a.discrete:
        bad = "--dt and --cap are the discrete silo's (with --discrete)"
    elif a.mix not in ("arithmetic", "harmonic"):
        bad = "--mix %s: must be arithmetic or harmonic" % a.mix
    elif a.walls not in ("no-slip", "free-slip", "free-slip-sides"):
        bad = "--walls %s: must be no-slip, free-slip or free-slip-sides" % a.walls
    elif not os.access(program(a), os.X_OK):
        bad = "%s: not an executable (build it: make build)" % program(a)
    if bad:
        print("beverloo: " + bad, file=sys.stderr)
        sys.exit(1)
    if a.maxlevel == 0:
        a.maxlevel = 6 + round(math.log2(a.W / 90.0))
    return a


def program(a):
    return os.path.join(os.path.dirname(a.silo), "silo_discrete") if a.discrete else a.silo


def command(a, L):
    if a.discrete:
        c = [program(a), "--W", repr(a.W), "--H", repr(a.H), "--L", repr(L), "--fields", "",
             "--cache", os.path.join(a.out, "cache"), "--out", run_dir(a, L)]
        if a.dt:
            c += ["--dt", repr(a.dt)]
        if a.cap:
            c += ["--cap", str(a.cap)]
    else:
        c = [a.silo, "--W", repr(a.W), "--H", repr(a.H), "--L", repr(L), "--mu-s", repr(a.mu_s), "--dmu",
             repr(a.dmu), "--mix", a.mix, "--walls", a.walls, "--maxlevel", str(a.maxlevel), "--end-T0", "1",
             "--fields", "", "--profiles", "10", "--quiet", "--out", run_dir(a, L)]
    return c + ["--checkpoint-every", repr(a.checkpoint_every)]


def run_dir(a, L):
    return os.path.join(a.out, "L_%g" % L)


def check_all(a):
    """Every run's parameters are accepted before any is started (the silo refuses an
    outlet off the finest faces in one line, writing nothing)."""
    for L in a.outlets:
        c = command(a, L)
        c[c.index("--out") + 1] = os.path.join(a.out, ".check")
        c += ["--end", "1e-300"]
        r = subprocess.run(c, capture_output=True, text=True)
        if r.returncode == 1:
            print("beverloo: L = %g: %s" % (L, r.stderr.strip()), file=sys.stderr)
            sys.exit(1)
    subprocess.run(["rm", "-rf", os.path.join(a.out, ".check")])


def read_json(path):
    """The file's JSON, or None if it is missing or cut short (a run stopped while writing)."""
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def run_one(a, L, threads):
    """Runs, continues or reuses the run of outlet L on `threads` threads (see the module's
    text). The thread count is not part of the run's record: it does not change the bits."""
    c = command(a, L)
    d = run_dir(a, L)
    record_path = os.path.join(d, "series_run.json")
    # the program by its name: the same settings from another checkout or build folder resume
    record = {"program": os.path.basename(c[0]), "arguments": c[1:]}
    summary_path = os.path.join(d, "summary.json")
    checkpoint = os.path.join(d, "checkpoint.bin" if a.discrete else "checkpoint.h5")
    resumed = None
    if not a.fresh and read_json(record_path) == record:
        if read_json(summary_path) is not None:
            resumed = "reused"
        elif os.path.exists(checkpoint):
            resumed = "continued"
            c += ["--restart", checkpoint]
    else:
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        with open(record_path, "w") as f:
            json.dump(record, f, indent=2)
    if resumed != "reused":
        env = dict(os.environ, OMP_NUM_THREADS=str(threads))
        if a.discrete:
            c += ["--threads", str(threads)]
        r = subprocess.run(c, capture_output=True, text=True, env=env)
        if r.returncode != 0 or not os.path.exists(summary_path):
            return {"L": L, "failed": True, "message": (r.stderr or r.stdout).strip()}
    s = read_json(summary_path)
    q, q1, q2 = s["qbar"], s["qbar_first_half"], s["qbar_second_half"]
    clogged = bool(s.get("clogged", False))
    steady = (q is not None and q1 is not None and q2 is not None and not s["qbar_partial"]
              and not clogged and abs(q1 - q2) <= 0.10 * q)
    run = {"L": s.get("effective_L", L), "qbar": q, "qbar_first_half": q1, "qbar_second_half": q2,
           "steady": bool(steady), "evacuated_fraction": s["evacuated_fraction"], "T0": s["T0"],
           "seconds": s["seconds"], "steps": s["steps"], "failed": False, "resumed": resumed,
           "dir": d}
    if a.discrete:
        run.update({"qbar_grain_area": s["qbar_grain_area"], "clogged": clogged,
                    "packing_fraction": s["packing_fraction"], "mean_sweeps": s["mean_sweeps"],
                    "cap_hit_fraction": s["cap_hit_fraction"],
                    "max_interpenetration": s["max_interpenetration"],
                    "converged": s["cap_hit_fraction"] < 0.01 and s["max_interpenetration"] <= 1e-3})
    else:
        run["mean_leaves"] = s["mean_leaves"]
    return run


def fit(Ls, Qs):
    """C, k and their standard errors for Q = C (L - k)^1.5 (least squares on Q). Two
    parameters: the normal equations are 2 x 2, solved in closed form (no numpy needed)."""
    n = len(Ls)

    def solve2(J, r):  # least squares of the columns J = [(a_i, b_i)] on r: (J^T J)^-1 J^T r
        saa = sum(x * x for x, _ in J)
        sab = sum(x * y for x, y in J)
        sbb = sum(y * y for _, y in J)
        sar = sum(x * q for (x, _), q in zip(J, r))
        sbr = sum(y * q for (_, y), q in zip(J, r))
        det = saa * sbb - sab * sab
        return (sbb * sar - sab * sbr) / det, (saa * sbr - sab * sar) / det, (saa, sab, sbb, det)

    # start: Q^(2/3) = C^(2/3) (L - k), a straight line
    slope, intercept, _ = solve2([(L, 1.0) for L in Ls], [Q ** (2.0 / 3.0) for Q in Qs])
    C, k = slope ** 1.5, -intercept / slope

    def jacobian(C, k):
        base = [max(L - k, 1e-12) for L in Ls]
        return base, [(b ** 1.5, -1.5 * C * b ** 0.5) for b in base]

    for _ in range(100):
        base, J = jacobian(C, k)
        dC, dk, _ = solve2(J, [Q - C * b ** 1.5 for Q, b in zip(Qs, base)])
        C, k = C + dC, k + dk
        if abs(dC) <= 1e-13 * abs(C) and abs(dk) <= 1e-13 * (1 + abs(k)):
            break
    base, J = jacobian(C, k)
    residual = [Q - C * b ** 1.5 for Q, b in zip(Qs, base)]
    rr = sum(q * q for q in residual)
    errors = [None, None]
    if n > 2:
        s2 = rr / (n - 2)
        saa, _, sbb, det = solve2(J, residual)[2]
        errors = [math.sqrt(s2 * sbb / det), math.sqrt(s2 * saa / det)]  # the diagonal of s2 (J^T J)^-1
    return float(C), float(k), errors[0], errors[1], math.sqrt(rr / n)


def plot(a, runs, result):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for r in runs:
        if r.get("qbar") is None:
            continue
        ax.plot(r["L"], r["qbar"], "ko" if r["steady"] else "rx",
                label=None if r["steady"] else "not steady (left out)")
    if result["C"] is not None:
        L = np.linspace(max(result["k"], 0.0) + 1e-9, max(r["L"] for r in runs) * 1.05, 200)
        ax.plot(L, result["C"] * (L - result["k"]) ** 1.5, "b-",
                label="Qbar = %.3f (L/d - %.2f)^(3/2)" % (result["C"], result["k"]))
    if result.get("C_grain_area") is not None:
        for r in runs:
            if r.get("qbar_grain_area") is not None and r["steady"]:
                ax.plot(r["L"], r["qbar_grain_area"], "gs", label="grain area")
        L = np.linspace(max(result["k_grain_area"], 0.0) + 1e-9, max(r["L"] for r in runs) * 1.05, 200)
        ax.plot(L, result["C_grain_area"] * (L - result["k_grain_area"]) ** 1.5, "g--",
                label="grain area: %.3f (L/d - %.2f)^(3/2)" % (result["C_grain_area"], result["k_grain_area"]))
    ax.set_xlabel("L / d")
    ax.set_ylabel("Qbar = Q / (sqrt(g) d^(3/2))")
    if a.discrete:
        ax.set_title("Beverloo, Contact Dynamics, W = %g d, H = %g d (bulk area: black)" % (a.W, a.H), fontsize=8)
    else:
        ax.set_title("Beverloo, W = %g d, H = %g d, mu_s %g, dmu %g, %s, %s walls, maxlevel %d"
                     % (a.W, a.H, a.mu_s, a.dmu, a.mix, a.walls, a.maxlevel), fontsize=8)
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    ax.legend(unique.values(), unique.keys(), fontsize=8)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "beverloo.png"), dpi=120)


def main():
    a = options()
    os.makedirs(a.out, exist_ok=True)
    outlets = list(a.outlets)
    runs = []

    def report(r):
        runs.append(r)
        if r["failed"]:
            print("beverloo: L = %g failed: %s" % (r["L"], r["message"]), file=sys.stderr)
            return
        print("beverloo: L = %6.3f  Qbar %8.3f (halves %.3f, %.3f)%s  evacuated %.3f  %.0f s%s"
              % (r["L"], r["qbar"] or float("nan"), r["qbar_first_half"] or float("nan"),
                 r["qbar_second_half"] or float("nan"),
                 "  CLOGGED" if r.get("clogged") else "" if r["steady"] else "  NOT STEADY",
                 r["evacuated_fraction"] or float("nan"), r["seconds"],
                 "  (%s from %s)" % (r["resumed"], r["dir"]) if r["resumed"] else ""), flush=True)
        if a.discrete and not r["converged"]:
            print("beverloo: L = %6.3f  NOT CONVERGED: cap hit on %.2f %% of the steps, largest overlap %.2e d "
                  "(asked: under 1 %%, at most 1e-3 d; raise --cap or lower --dt)"
                  % (r["L"], 100 * r["cap_hit_fraction"], r["max_interpenetration"]), flush=True)

    if a.discrete:  # the first run alone: it deposits the pile the others start from
        report(run_one(a, outlets.pop(0), a.jobs * a.threads))
    else:
        check_all(a)
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        for f in concurrent.futures.as_completed([pool.submit(run_one, a, L, a.threads) for L in outlets]):
            report(f.result())
    runs.sort(key=lambda r: r["L"])
    steady = [r for r in runs if not r["failed"] and r["steady"]]
    result = {"C": None, "k": None, "C_error": None, "k_error": None, "rms_residual": None}
    if len(steady) >= 2:
        C, k, Ce, ke, rms = fit([r["L"] for r in steady], [r["qbar"] for r in steady])
        result = {"C": C, "k": k, "C_error": Ce, "k_error": ke, "rms_residual": rms}
        if a.discrete:
            C, k, Ce, ke, rms = fit([r["L"] for r in steady], [r["qbar_grain_area"] for r in steady])
            result.update({"C_grain_area": C, "k_grain_area": k, "C_grain_area_error": Ce,
                           "k_grain_area_error": ke, "rms_residual_grain_area": rms})
    if a.discrete:
        result.update({"discrete": True, "fitted_runs": len(steady), "W": a.W, "H": a.H,
                       "dt": a.dt or None, "cap": a.cap or None,
                       "unconverged_runs": sum(1 for r in runs if not r["failed"] and not r["converged"]),
                       "runs": runs})
    else:
        result.update({"discrete": False, "fitted_runs": len(steady), "W": a.W, "H": a.H, "mu_s": a.mu_s,
                       "dmu": a.dmu, "mix": a.mix, "walls": a.walls, "maxlevel": a.maxlevel,
                       "finest_cell": a.W / 2 ** a.maxlevel, "runs": runs})
    with open(os.path.join(a.out, "beverloo.json"), "w") as f:
        json.dump(result, f, indent=2)
    if not a.no_plot:
        plot(a, runs, result)
    if result["C"] is not None:
        print("beverloo: C = %.4f +- %s, k = %.3f +- %s over %d steady runs; %s/beverloo.json%s"
              % (result["C"], "%.4f" % result["C_error"] if result["C_error"] is not None else "?",
                 result["k"], "%.3f" % result["k_error"] if result["k_error"] is not None else "?",
                 len(steady), a.out, "" if a.no_plot else ", beverloo.png"))
    failed = any(r["failed"] for r in runs)
    if failed or len(steady) < 2:
        print("beverloo: %s" % ("a run failed" if failed else "fewer than two steady runs: no fit"),
              file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
