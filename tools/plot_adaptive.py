#!/usr/bin/env python3
"""Error against run time, adaptive and full grid, from `probeplace bench --json` files.

    tools/plot_adaptive.py OUT.svg BENCH.json [BENCH.json ...]

Each bench row with a full-grid comparison gives two points: the adaptive placement (its place
seconds, its probes' mean error on the full grid) and the full grid's (`--no-adaptive`: its place
seconds, its own mean error), joined by a line and labelled with the scene and density. Rows run
with --no-full have no full-grid error and are left out. Plain SVG, no plotting library: the
figure in docs/RESULTS.md is made by this script from the bench files named there.
"""
import json
import math
import sys

W, H = 680, 420
LEFT, RIGHT, TOP, BOTTOM = 70, 30, 30, 60
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]


def rows(paths):
    for path in paths:
        with open(path) as f:
            bench = json.load(f)
        for r in bench["rows"]:
            if r.get("full_total_s") is None or r.get("mean_error_on_full_grid") is None:
                continue
            yield r


def nice_ticks(lo, hi, log):
    if log:
        out = []
        for e in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1):
            for m in (1, 2, 5):
                v = m * 10 ** e
                if lo <= v <= hi:
                    out.append(v)
        return out
    step = 10 ** math.floor(math.log10((hi - lo) / 4))
    for k in (1, 2, 5, 10):
        if (hi - lo) / (k * step) <= 6:
            step *= k
            break
    v = math.ceil(lo / step) * step
    out = []
    while v <= hi + 1e-12:
        out.append(round(v, 10))
        v += step
    return out


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    data = list(rows(sys.argv[2:]))
    if not data:
        sys.exit("no bench row with a full-grid comparison in " + ", ".join(sys.argv[2:]))
    times = [t for r in data for t in (r["total_s"], r["full_total_s"])]
    errors = [e for r in data for e in (r["mean_error_on_full_grid"], r["full_mean_error"])]
    t0, t1 = min(times) / 1.3, max(times) * 1.3
    e0, e1 = min(errors) - 0.01, max(errors) + 0.01

    def x(t):
        return LEFT + (math.log(t) - math.log(t0)) / (math.log(t1) - math.log(t0)) * (W - LEFT - RIGHT)

    def y(e):
        return H - BOTTOM - (e - e0) / (e1 - e0) * (H - TOP - BOTTOM)

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" '
           'font-family="sans-serif" font-size="12">', '<rect width="100%" height="100%" fill="white"/>',
           f'<line x1="{LEFT}" y1="{H - BOTTOM}" x2="{W - RIGHT}" y2="{H - BOTTOM}" stroke="black"/>',
           f'<line x1="{LEFT}" y1="{TOP}" x2="{LEFT}" y2="{H - BOTTOM}" stroke="black"/>']
    for t in nice_ticks(t0, t1, True):
        out.append(f'<line x1="{x(t):.1f}" y1="{H - BOTTOM}" x2="{x(t):.1f}" y2="{H - BOTTOM + 5}" stroke="black"/>'
                   f'<text x="{x(t):.1f}" y="{H - BOTTOM + 18}" text-anchor="middle">{t:g}</text>')
    for e in nice_ticks(e0, e1, False):
        out.append(f'<line x1="{LEFT - 5}" y1="{y(e):.1f}" x2="{LEFT}" y2="{y(e):.1f}" stroke="black"/>'
                   f'<text x="{LEFT - 8}" y="{y(e) + 4:.1f}" text-anchor="end">{e:.2f}</text>')
    out.append(f'<text x="{(LEFT + W - RIGHT) / 2}" y="{H - 20}" text-anchor="middle">'
               'place wall seconds (log scale, 2 cores)</text>')
    out.append(f'<text x="18" y="{(TOP + H - BOTTOM) / 2}" text-anchor="middle" '
               f'transform="rotate(-90 18 {(TOP + H - BOTTOM) / 2})">mean box error on the full grid</text>')
    scenes = sorted({r["scene"] for r in data})
    for r in data:
        c = COLOURS[scenes.index(r["scene"]) % len(COLOURS)]
        xa, ya = x(r["total_s"]), y(r["mean_error_on_full_grid"])
        xf, yf = x(r["full_total_s"]), y(r["full_mean_error"])
        label = f'{r["scene"]} {r["density_scale"]:g}×'
        out.append(f'<line x1="{xa:.1f}" y1="{ya:.1f}" x2="{xf:.1f}" y2="{yf:.1f}" stroke="{c}" '
                   'stroke-dasharray="4 3"/>')
        out.append(f'<circle cx="{xa:.1f}" cy="{ya:.1f}" r="5" fill="{c}"/>')
        out.append(f'<rect x="{xf - 5:.1f}" y="{yf - 5:.1f}" width="10" height="10" fill="none" stroke="{c}" '
                   'stroke-width="2"/>')
        out.append(f'<text x="{xa + 8:.1f}" y="{ya - 8:.1f}" fill="{c}">{label}</text>')
    lx = LEFT + 20  # the legend, top left: the cheap, accurate corner where no run falls
    out.append(f'<circle cx="{lx}" cy="{TOP + 8}" r="5" fill="black"/>'
               f'<text x="{lx + 10}" y="{TOP + 12}">adaptive (default)</text>')
    out.append(f'<rect x="{lx - 5}" y="{TOP + 23}" width="10" height="10" fill="none" stroke="black" '
               f'stroke-width="2"/><text x="{lx + 10}" y="{TOP + 32}">full grid (--no-adaptive)</text>')
    out.append('</svg>')
    with open(sys.argv[1], "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
