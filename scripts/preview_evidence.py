#!/usr/bin/env python3
"""The evidence of docs/RESULTS.md, "What a player sees": for each scene, place it, preview
its default views with the uniform, k-means and greedy baselines at the same count, measure each probe
image against the truth (relative L2 of the reflection from preview.json, and FLIP from the PyPI
package flip-evaluator on the PNGs), take the grid-point box error of each placement from
`probeplace evaluate`, and the rank correlation between the two over the placements, per view.

Usage: scripts/preview_evidence.py [--no-grid] [--seeds 1,2,3] BUILD_DIR OUT_DIR SCENE.json [SCENE.json ...]
       (each seed places the level with `place --seed S` and previews it with `preview --seed S`;
       the tables give the mean over the seeds ± half their range; FLIP needs `pip install
       flip-evaluator`, without it that column is left out; --no-grid
       skips `evaluate`, the grid-point errors and the correlation; a seed whose OUT_DIR/NAME/seedS
       holds a preview.json with the baselines is not previewed again)
"""
import json
import os
import subprocess
import sys

SETS = ["auto", "uniform", "kmeans", "greedy"]
MODELS = ["box", "box-fixed"]


def run(cmd):
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    return subprocess.run(cmd, check=True, stdout=subprocess.PIPE, text=True).stdout


def flip_mean(ref_png, test_png):
    try:
        import flip_evaluator as flip
    except ImportError:
        return None
    _, mean, _ = flip.evaluate(ref_png, test_png, "LDR")
    return float(mean)


def ranks(values):
    order = sorted(range(len(values)), key=lambda k: values[k])
    r = [0.0] * len(values)
    k = 0
    while k < len(order):  # average ranks over ties
        j = k
        while j + 1 < len(order) and values[order[j + 1]] == values[order[k]]:
            j += 1
        for q in range(k, j + 1):
            r[order[q]] = (k + j) / 2.0
        k = j + 1
    return r


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    n = len(a)
    ma, mb = sum(ra) / n, sum(rb) / n
    cov = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    va = sum((x - ma) ** 2 for x in ra) ** 0.5
    vb = sum((y - mb) ** 2 for y in rb) ** 0.5
    return cov / (va * vb) if va > 0 and vb > 0 else 0.0


def seed_evidence(build, d, scene, seed, with_grid):
    """One render seed of one level: {grid: {set: e}, rows: {(set, model): {l2, flip, noise}}, rho, probes, views}."""
    exe = os.path.join(build, "probeplace")
    if not os.path.exists(os.path.join(d, "probes.json")):
        run([exe, "place", scene, "--no-cache", "--seed", str(seed), "-o", d])
    done = os.path.join(d, "preview.json")
    pv = json.load(open(done)) if os.path.exists(done) else None
    if pv is None or pv["sets"] != SETS:
        pv = json.loads(run([exe, "preview", scene, "--probes", os.path.join(d, "probes.json"), "--seed", str(seed),
                             "--baseline", "uniform,kmeans,greedy", "--views", "8", "--json"]))
    grid = {s: float("nan") for s in SETS}
    for s in (SETS if with_grid else []):
        args = [exe, "evaluate", scene, "--probes", os.path.join(d, "probes.json"), "--seed", str(seed), "--json"]
        if s != "auto":
            args += ["--baseline", s]
        grid[s] = json.loads(run(args))["error"]["mean"]
    rows = {}  # (set, model) -> lists of per-view-and-roughness errors
    rho = {m: [] for m in MODELS}
    for v in pv["views"]:
        for im in v["images"]:
            for m in MODELS:
                per_set = []
                for s in SETS:
                    e = im["sets"][s][m]
                    f = flip_mean(os.path.join(d, im["truth"]), os.path.join(d, e["image"]))
                    r = rows.setdefault(f"{s}/{m}", {"l2": [], "flip": [], "noise": []})
                    r["l2"].append(e["reflection_rel_l2"])
                    r["noise"].append(im["noise_floor"])
                    if f is not None:
                        r["flip"].append(f)
                    per_set.append(e["reflection_rel_l2"])
                if with_grid:
                    rho[m].append(spearman([grid[s] for s in SETS], per_set))
    return {"grid": grid, "rows": rows, "rho": rho, "probes": pv["set_sizes"][0], "views": len(pv["views"]),
            "seconds": pv["seconds"]}


def scene_evidence(build, out, scene, seeds, with_grid=True):
    """Every seed of one level: per seed as seed_evidence, the placement and its preview in OUT/NAME/seedS."""
    name = os.path.splitext(os.path.basename(scene))[0]
    per_seed = [seed_evidence(build, os.path.join(out, name, f"seed{s}"), scene, s, with_grid) for s in seeds]
    # Spearman's rho of every view, roughness and seed, pooled.
    rho = {m: [x for p in per_seed for x in p["rho"][m]] for m in MODELS}
    return {"scene": name, "seeds": seeds, "per_seed": per_seed, "rho": rho}


def mean(x):
    return sum(x) / len(x) if x else float("nan")


def ms(values, digits):
    """'mean ± half the range' over the seeds (a single value as it is)."""
    v = [x for x in values if x == x]
    if not v:
        return "n/a"
    if len(v) == 1:
        return f"{v[0]:.{digits}f}"
    return f"{mean(v):.{digits}f} ± {(max(v) - min(v)) / 2:.{digits}f}"


def over_seeds(r, key, field):
    """Per seed, the mean over its views of rows[key][field]."""
    return [mean(p["rows"][key][field]) for p in r["per_seed"]]


def main():
    args = sys.argv[1:]
    with_grid = "--no-grid" not in args
    args = [a for a in args if a != "--no-grid"]
    seeds = [1]
    if "--seeds" in args:
        k = args.index("--seeds")
        seeds = [int(x) for x in args[k + 1].split(",")]
        del args[k:k + 2]
    build, out, scenes = args[0], args[1], args[2:]
    results = [scene_evidence(build, out, s, seeds, with_grid) for s in scenes if os.path.exists(s)]
    json.dump(results, open(os.path.join(out, "preview_evidence.json"), "w"), indent=2)
    print("| scene | probes | views | placement | grid-point e (box) | L2 box | L2 box-fixed | FLIP box | FLIP box-fixed | truth noise |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        counts = [p["probes"] for p in r["per_seed"]]
        probes = str(counts[0]) if len(set(counts)) == 1 else ms(counts, 1)
        views = r["per_seed"][0]["views"]
        for s in SETS:
            b, f = f"{s}/box", f"{s}/box-fixed"
            print(f"| {r['scene']} | {probes} | {views} | {s} | {ms([p['grid'][s] for p in r['per_seed']], 4)} | "
                  f"{ms(over_seeds(r, b, 'l2'), 3)} | {ms(over_seeds(r, f, 'l2'), 3)} | "
                  f"{ms(over_seeds(r, b, 'flip'), 3)} | {ms(over_seeds(r, f, 'flip'), 3)} | "
                  f"{ms(over_seeds(r, b, 'noise'), 3)} |")
    print()
    print("| scene | mean Spearman rho (grid-point e vs view L2, over placements, per view, roughness and seed): box | box-fixed |")
    print("|---|---|---|")
    for r in results:
        print(f"| {r['scene']} | {mean(r['rho']['box']):.2f} | {mean(r['rho']['box-fixed']):.2f} |")


if __name__ == "__main__":
    main()
