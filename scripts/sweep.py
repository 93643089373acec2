#!/usr/bin/env python3
"""Error against run time on the station, and the goal check against the baselines.

    python3 scripts/sweep.py            # the full sweep (about 20-25 min on 2 cores)
    python3 scripts/sweep.py --quick    # a small subset, to test the script (about 3 min)

What it runs (issue 5, items 3-5; docs/RESULTS.md explains the columns):

1. Sweep: `probeplace place scenes/station.json --bake-resolution 0x0` once at
   the defaults and then one knob at a time around them (grid spacing, probe
   resolution, samples per pixel, FFT order K, step h, aggressiveness, and
   the single thresholds tau_L, tau_H, tau_F and c). From each probes.json:
   the probe count, the error on the run's own grid and maps, seconds per
   stage. Runs that change the rendered maps (spacing, resolution, spp) and
   the default are also scored by `probeplace evaluate` at the reference
   settings (spacing 0.5, 64x32, 4 spp), so that those rows compare; the other
   knobs reuse the default's render bit for bit, so their own-grid error
   compares with the default's directly (and --ref-all scores them too).
2. Goal: on the multi-room scenes (two_rooms, wall_two_lights_door_open,
   station) the placement against `evaluate --baseline uniform|kmeans|greedy`
   at the same probe count, with the time of the method against greedy's.
3. Numerics: build/bench_numerics (if built), its markdown as is.

Writes docs/results/sweep.csv, docs/results/goal.csv, docs/results/pareto.png,
docs/results/numerics.md and the tables of docs/RESULTS.md between its
<!-- BEGIN x --> / <!-- END x --> markers (the prose around them stays).
Needs Python 3 and matplotlib (installed with `python3 -m pip install --user
matplotlib` when missing).
"""
import argparse
import csv
import json
import os
import re
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

DEFAULTS = {"spacing": 0.5, "resolution": "64x32", "spp": 2, "fft-order": 6, "step": 0.5,
            "aggressiveness": 1.0, "tau-lum": 3.0, "tau-hue": 60.0, "tau-fft": 4.0,
            "fft-weight-base": 0.8}
REFERENCE = {"spacing": 0.5, "resolution": "64x32", "spp": 4}
RENDER_KNOBS = ("spacing", "resolution", "spp")  # change the maps: scored at the reference too

FULL = [("spacing", [0.75, 1.0]), ("resolution", ["32x16", "128x64"]), ("spp", [1, 4]),
        ("fft-order", [2, 4, 8]), ("step", [0.25, 1.0]), ("aggressiveness", [0.5, 2.0]),
        ("tau-lum", [1.5, 6.0]), ("tau-hue", [30.0, 120.0]), ("tau-fft", [2.0, 8.0]),
        ("fft-weight-base", [0.6, 0.9])]
QUICK = [("spacing", [1.0]), ("fft-order", [4])]

GOAL_SCENES = ["two_rooms", "wall_two_lights_door_open", "station"]
BASELINES = ["uniform", "kmeans", "greedy"]
# Stages of place that are the method itself (after rendering, before the final evaluation).
NOT_METHOD = {"render", "evaluation maps", "evaluation", "grid", "total", "tracing_and_clustering", "bake"}


def ensure_matplotlib():
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("matplotlib missing: running python3 -m pip install --user matplotlib", flush=True)
        r = subprocess.run([sys.executable, "-m", "pip", "install", "--user", "matplotlib"])
        if r.returncode != 0:
            sys.exit("could not install matplotlib; install it by hand (python3 -m pip install --user "
                     "matplotlib, or apt-get install python3-matplotlib) and rerun")
        import site
        import importlib
        importlib.invalidate_caches()
        if site.getusersitepackages() not in sys.path:
            sys.path.append(site.getusersitepackages())
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def run(cmd, log):
    t = time.time()
    with open(log, "w") as f:
        f.write(" ".join(cmd) + "\n")
        f.flush()
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=f, text=True, cwd=ROOT)
        f.write(r.stdout)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}; see {log}")
    return r.stdout, time.time() - t


def knob_args(knob, value):
    return [f"--{knob}", str(value)]


def label(knob, value):
    return "default" if knob == "default" else f"{knob} {value}"


def place(pp, scene, outdir, extra, log):
    os.makedirs(outdir, exist_ok=True)
    # --no-cache: every row renders, so its times are those of a first run (the feature cache
    # would turn all but the first row of a render setting into a re-run).
    _, wall = run([pp, "place", scene, "-o", outdir, "--bake-resolution", "0x0", "--no-cache"] + extra, log)
    with open(os.path.join(outdir, "probes.json")) as f:
        j = json.load(f)
    j["_wall"] = wall
    return j


def method_seconds(sec):
    return sum(v for k, v in sec.items() if k not in NOT_METHOD)


EVAL_LINE = re.compile(r"prefiltered \(cos\^8\)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)")
SEC_LINE = re.compile(r"seconds: grid ([\d.]+), render ([\d.]+), (?:probes|baseline) ([\d.]+), "
                      r"evaluation ([\d.]+), total ([\d.]+)")


def evaluate(pp, scene, probes, extra, log, baseline=None):
    cmd = [pp, "evaluate", scene, "--probes", probes] + extra
    if baseline:
        cmd += ["--baseline", baseline]
    out, _ = run(cmd, log)
    e, s = EVAL_LINE.search(out), SEC_LINE.search(out)
    if not e or not s:
        sys.exit(f"could not read the output of {' '.join(cmd)}; see {log}")
    return {"mean": float(e[1]), "p95": float(e[2]), "max": float(e[3]), "grid_s": float(s[1]),
            "render_s": float(s[2]), "probes_s": float(s[3]), "evaluation_s": float(s[4]),
            "total_s": float(s[5])}


def ref_args():
    return ["--spacing", str(REFERENCE["spacing"]), "--resolution", REFERENCE["resolution"],
            "--spp", str(REFERENCE["spp"])]


def sweep(pp, work, knobs, ref_all):
    scene = os.path.join(ROOT, "scenes", "station.json")
    settings = [("default", None)] + [(k, v) for k, vals in knobs for v in vals]
    rows = []
    for knob, value in settings:
        tag = "default" if knob == "default" else f"{knob}_{value}"
        out = os.path.join(work, "sweep", tag)
        extra = [] if knob == "default" else knob_args(knob, value)
        print(f"[sweep] place {label(knob, value)}", flush=True)
        j = place(pp, scene, out, extra, os.path.join(work, f"sweep_{tag}.log"))
        sec = j["seconds"]
        row = {"knob": knob, "value": "" if value is None else value, "probes": j["counts"]["final_probes"],
               "valid": j["counts"]["valid"], "mean_own": j["error"]["mean"], "p95_own": j["error"]["p95"],
               "max_own": j["error"]["max"], "mean_ref": "", "p95_ref": "", "max_ref": "",
               "method_s": method_seconds(sec), "total_s": sec["total"]}
        for k in ("render", "evaluation maps", "features", "tracing", "clustering", "representatives", "lloyd",
                  "cluster control", "refine", "evaluation", "grid"):
            row[k.replace(" ", "_") + "_s"] = sec.get(k, "")
        if knob == "default" or knob in RENDER_KNOBS or ref_all:
            print(f"[sweep] evaluate {label(knob, value)} at the reference settings", flush=True)
            ev = evaluate(pp, scene, os.path.join(out, "probes.json"), ref_args(),
                          os.path.join(work, f"sweep_{tag}_ref.log"))
            row.update(mean_ref=ev["mean"], p95_ref=ev["p95"], max_ref=ev["max"])
        rows.append(row)
    return rows


def goal(pp, work, station_default):
    rows = []
    for name in GOAL_SCENES:
        scene = os.path.join(ROOT, "scenes", f"{name}.json")
        if name == "station" and station_default:
            probes = os.path.join(work, "sweep", "default", "probes.json")
            with open(probes) as f:
                j = json.load(f)
        else:
            out = os.path.join(work, "goal", name)
            print(f"[goal] place {name}", flush=True)
            j = place(pp, scene, out, [], os.path.join(work, f"goal_{name}.log"))
            probes = os.path.join(out, "probes.json")
        sec = j["seconds"]
        row = {"scene": name, "valid": j["counts"]["valid"], "probes": j["counts"]["final_probes"],
               "auto_mean": j["error"]["mean"], "auto_p95": j["error"]["p95"], "auto_max": j["error"]["max"],
               "auto_method_s": method_seconds(sec),
               "auto_tcrl_s": sum(sec.get(k, 0.0) for k in ("tracing", "clustering", "representatives", "lloyd",
                                                          "refine")), "auto_total_minus_render_s": sec["total"] - sec.get("render", 0.0),
               "auto_render_s": sec.get("render", 0.0), "auto_total_s": sec["total"]}
        for b in BASELINES:
            print(f"[goal] evaluate {name} --baseline {b}", flush=True)
            ev = evaluate(pp, scene, probes, [], os.path.join(work, f"goal_{name}_{b}.log"), baseline=b)
            row[f"{b}_mean"], row[f"{b}_p95"], row[f"{b}_max"] = ev["mean"], ev["p95"], ev["max"]
            row[f"{b}_search_s"] = ev["probes_s"]
            row[f"{b}_total_minus_render_s"] = ev["total_s"] - ev["render_s"]
            if ev["max"] > 1.0 + 1e-9:
                print(f"WARNING: {name} --baseline {b}: max error {ev['max']} > 1, which e of docs/design.md#error "
                      "cannot be: this probeplace copies the baseline's maps without their norms "
                      "(host/cli/cmd_evaluate.cpp); fix it before trusting the goal table", flush=True)
                row["invalid"] = "yes"
        rows.append(row)
    return rows


def write_csv(path, rows):
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def read_csv(path):
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            for k, v in r.items():
                if k in ("knob", "value"):
                    continue
                if v != "":
                    r[k] = int(v) if k in ("probes", "valid") else float(v)
            rows.append(r)
    return rows


def fmt(v, digits=3):
    if v == "" or v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return str(v)


def pareto_front(points):
    """Indices of the points no other point beats in both time and error (lower is better)."""
    front = []
    for i, (t, e) in enumerate(points):
        if not any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points) if j != i):
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def plot(plt, rows, path):
    fig, ax = plt.subplots(figsize=(8, 5.5), dpi=110)
    pts = [r for r in rows if r["mean_ref"] != ""]
    xy = [(r["total_s"], r["mean_ref"]) for r in pts]
    front = pareto_front(xy)
    knobs = sorted({r["knob"] for r in pts})
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, k in enumerate(knobs):
        sel = [r for r in pts if r["knob"] == k]
        ax.scatter([r["total_s"] for r in sel], [r["mean_ref"] for r in sel], s=40, color=colours[i % len(colours)],
                   label=k, zorder=3)
    for r in pts:
        ax.annotate(label(r["knob"], r["value"]) + f" ({r['probes']})", (r["total_s"], r["mean_ref"]),
                    textcoords="offset points", xytext=(5, 4), fontsize=7)
    ax.plot([xy[i][0] for i in front], [xy[i][1] for i in front], "-", color="black", lw=1.5, zorder=2,
            label="Pareto front")
    ax.scatter([xy[i][0] for i in front], [xy[i][1] for i in front], s=140, facecolors="none",
               edgecolors="black", zorder=4)
    ax.set_xscale("log")
    from matplotlib.ticker import FuncFormatter, LogLocator
    ax.xaxis.set_major_locator(LogLocator(subs=(1, 2, 5)))
    ax.xaxis.set_minor_formatter(FuncFormatter(lambda v, _: ""))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.set_xlabel("place, total seconds (bake off; 2 shared cores, PoCL CPU)")
    ax.set_ylabel("mean error e at the reference (0.5 m, 64x32, 4 spp)")
    ax.set_title("station: error against run time, one knob at a time (probe count in brackets)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return [pts[i] for i in front]


def sweep_table(rows, front):
    on_front = {(r["knob"], str(r["value"])) for r in front}
    out = ["| setting | probes | mean (own) | p95 (own) | mean (ref) | p95 (ref) | render s | features s | "
           "tracing s | clustering s | representatives s | Lloyd s | method s | total s | front |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        out.append("| " + " | ".join([
            label(r["knob"], r["value"]), str(r["probes"]), fmt(r["mean_own"]), fmt(r["p95_own"]),
            fmt(r["mean_ref"]), fmt(r["p95_ref"]), fmt(r["render_s"], 1), fmt(r["features_s"], 2),
            fmt(r["tracing_s"], 3), fmt(r["clustering_s"], 2), fmt(r["representatives_s"], 2),
            fmt(r["lloyd_s"], 2), fmt(r["method_s"], 2), fmt(r["total_s"], 1),
            "yes" if (r["knob"], str(r["value"])) in on_front else ""]) + " |")
    return "\n".join(out)


def goal_table(rows):
    out = ["| scene (valid, probes) | auto mean | uniform mean | kmeans mean | greedy mean | auto / uniform | "
           "auto / greedy | auto t+c+r+L s | auto method s | greedy search s | greedy / auto (t+c+r+L) | "
           "greedy / auto (method) | auto total−render s | greedy total−render s | ratio | goal met |",
           "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        a, u, g = r["auto_mean"], r["uniform_mean"], r["greedy_mean"]
        speed0 = r["greedy_search_s"] / r["auto_tcrl_s"] if r["auto_tcrl_s"] > 0 else float("inf")
        speed = r["greedy_search_s"] / r["auto_method_s"] if r["auto_method_s"] > 0 else float("inf")
        speed2 = r["greedy_total_minus_render_s"] / r["auto_total_minus_render_s"]
        ok = [a <= u, a <= 1.25 * g, speed0 >= 20]
        verdict = "yes" if all(ok) else "no: " + ", ".join(
            n for n, o in zip(["> uniform", "> 1.25x greedy", "< 20x faster"], ok) if not o)
        if r.get("invalid"):
            verdict = "baseline errors invalid (> 1)"
        out.append("| " + " | ".join([
            f"{r['scene']} ({r['valid']}, {r['probes']})", fmt(a), fmt(u), fmt(r["kmeans_mean"]), fmt(g),
            fmt(a / u, 2), fmt(a / g, 2), fmt(r["auto_tcrl_s"], 2), fmt(r["auto_method_s"], 2),
            fmt(r["greedy_search_s"], 2), f"{speed0:.1f}x", f"{speed:.1f}x", fmt(r["auto_total_minus_render_s"], 2), fmt(r["greedy_total_minus_render_s"], 2),
            f"{speed2:.1f}x", verdict]) + " |")
    out.append("")
    out.append("p95 / max: " + "; ".join(
        f"{r['scene']}: auto {r['auto_p95']:.3f} / {r['auto_max']:.3f}, uniform {r['uniform_p95']:.3f} / "
        f"{r['uniform_max']:.3f}, greedy {r['greedy_p95']:.3f} / {r['greedy_max']:.3f}" for r in rows) + ".")
    return "\n".join(out)


def replace_block(text, name, body):
    begin, end = f"<!-- BEGIN {name} -->", f"<!-- END {name} -->"
    block = f"{begin}\n{body}\n{end}"
    if begin in text and end in text:
        return text[:text.index(begin)] + block + text[text.index(end) + len(end):]
    return text.rstrip("\n") + f"\n\n{block}\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a small subset (tests the script)")
    ap.add_argument("--probeplace", default=os.path.join(ROOT, "build", "probeplace"))
    ap.add_argument("--bench-numerics", default=os.path.join(ROOT, "build", "bench_numerics"))
    ap.add_argument("--work", default="/tmp/pp_sweep", help="run folders and logs")
    ap.add_argument("--results", default=None,
                    help="default docs/results (with --quick: WORK/results_quick, so the committed files stay)")
    ap.add_argument("--doc", default=os.path.join(ROOT, "docs", "RESULTS.md"))
    ap.add_argument("--from-csv", action="store_true",
                    help="sweep part: redraw the plot and table from RESULTS/sweep.csv instead of running")
    ap.add_argument("--ref-all", action="store_true", help="score every row at the reference settings")
    ap.add_argument("--only", default="sweep,goal,numerics",
                    help="comma-separated parts to run (sweep, goal, numerics); the other blocks stay")
    a = ap.parse_args()
    plt = ensure_matplotlib()
    if not os.access(a.probeplace, os.X_OK):
        sys.exit(f"{a.probeplace}: not built (cmake --build build -j2)")
    os.makedirs(a.work, exist_ok=True)
    if a.results is None:
        a.results = os.path.join(a.work, "results_quick") if a.quick else os.path.join(ROOT, "docs", "results")
    os.makedirs(a.results, exist_ok=True)
    t0 = time.time()
    suffix = ""
    parts = set(a.only.split(","))
    blocks = {}
    if "sweep" in parts:
        if a.from_csv:
            rows = read_csv(os.path.join(a.results, f"sweep{suffix}.csv"))
        else:
            rows = sweep(a.probeplace, a.work, QUICK if a.quick else FULL, a.ref_all)
            write_csv(os.path.join(a.results, f"sweep{suffix}.csv"), rows)
        front = plot(plt, rows, os.path.join(a.results, f"pareto{suffix}.png"))
        blocks["sweep"] = sweep_table(rows, front)
    if "goal" in parts:
        g = goal(a.probeplace, a.work, station_default="sweep" in parts)
        write_csv(os.path.join(a.results, f"goal{suffix}.csv"), g)
        blocks["goal"] = goal_table(g)
    if "numerics" in parts and not a.quick:
        if os.access(a.bench_numerics, os.X_OK):
            print("[numerics] bench_numerics", flush=True)
            out, _ = run([a.bench_numerics], os.path.join(a.work, "numerics.log"))
            with open(os.path.join(a.results, "numerics.md"), "w") as f:
                f.write(out)
            blocks["numerics"] = out.split("\n", 1)[1].strip() if out.startswith("# ") else out.strip()
        else:
            print(f"{a.bench_numerics}: not built; numerics block left as it was", flush=True)
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL).stdout.strip()
    except OSError:
        commit = "?"
    binary = os.path.relpath(a.probeplace, ROOT) if a.probeplace.startswith(ROOT) else a.probeplace
    stamp = (f"_Generated {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} by `python3 scripts/sweep.py"
             f"{' --quick' if a.quick else ''}{' --from-csv' if a.from_csv else ''}` (parts: {a.only}; {time.time() - t0:.0f} s) with {binary}, "
             f"repository at {commit}, {os.cpu_count()} cores._")
    blocks = {k: v + "\n\n" + stamp for k, v in blocks.items()}
    if a.quick:
        print(f"quick run: tables not written into {a.doc}; outputs in {a.results}/")
        for body in blocks.values():
            print(body)
    else:
        text = open(a.doc).read() if os.path.exists(a.doc) else "# Results\n"
        for name, body in blocks.items():
            text = replace_block(text, name, body)
        with open(a.doc, "w") as f:
            f.write(text)
        print(f"wrote {a.doc}, {a.results}/sweep.csv, pareto.png, goal.csv")
    print(f"done in {time.time() - t0:.0f} s")


if __name__ == "__main__":
    main()
