#!/usr/bin/env python3
"""An independent check of the box lookup of docs/design.md#error (issue 10's one-lamp room).

Renders the maps with `probeplace render` (one EXR per point, read back with the OpenEXR
package), then does the evaluation again in numpy, written from the design text and not from
host/evaluate/: the ΔΩ-weighted reduction to 32x16, the normalised cos^8 lobe, the box lookup
(h where x + tω leaves the box, ω' = normalize(h − P), P's prefiltered map read bilinearly at ω',
wrapping in azimuth) and e = ‖a − b‖ / (‖a‖ + ‖b‖). Besides the contract's order (prefilter,
then look up) it prints two other orders, for comparison only:
  raw-then-filter: P's raw 32x16 map read through the box, then prefiltered;
  supersampled:    P's raw map as rendered (64x32) read through the box 8x8 times per 32x16
                   pixel, then reduced and prefiltered (what parallax correction can reach
                   when nothing is lost to point sampling).

The room is tests/evaluate/test_box_fit.cpp's: 8x3x12 m, albedo 0.6, a 40 W/sr point lamp
0.2 m under the ceiling centre, grid 1 m from 0.5 m, 64x32 maps at 16 spp, 1 bounce; the probe
at the centre (4, 1.5, 6). The maps are cached in --maps, so a second run renders nothing.

  python3 -m venv build/npenv && build/npenv/bin/pip install numpy OpenEXR
  build/npenv/bin/python tools/box_lookup_check.py --probeplace build/probeplace --maps /tmp/lk/maps [--all]

Without --all it uses 10 of the 288 grid points, spread by farthest-point sampling from the
centre; with --all every grid point (289 renders: minutes).
"""
import argparse
import json
import os
import subprocess

import numpy as np
import OpenEXR

W, H = 32, 16
ROOM_LO, ROOM_HI = np.zeros(3), np.array([8.0, 3.0, 12.0])
PROBE = np.array([4.0, 1.5, 6.0])
SCENE = {
    "name": "box_room_lamp",
    "materials": {"wall": {"albedo": [0.6, 0.6, 0.6]}},
    "shapes": [{"type": "room", "min": [0, 0, 0], "max": [8, 3, 12], "material": "wall"}],
    "lights": [{"type": "point", "position": [4, 2.8, 6], "intensity": [40, 40, 40]}],
    "sky": {"radiance": [0, 0, 0]},
    "grid": {"min": [0.5, 0.5, 0.5], "max": [7.5, 2.5, 11.5], "spacing": 1.0},
    "render": {"resolution": [64, 32], "spp": 16, "bounces": 1, "seed": 1},
}


def solid_angles(w, h):
    t = np.pi * np.arange(h + 1) / h
    return 2 * np.pi / w * (np.cos(t[:-1]) - np.cos(t[1:]))  # one pixel of each row


def directions(w, h):
    th = np.pi * (np.arange(h) + 0.5) / h
    ph = 2 * np.pi * (np.arange(w) + 0.5) / w
    T, F = np.meshgrid(th, ph, indexing="ij")
    return np.stack([np.sin(T) * np.cos(F), np.cos(T), np.sin(T) * np.sin(F)], -1).reshape(-1, 3)


DW = solid_angles(W, H)[:, None] * np.ones((1, W))
D = directions(W, H)
LOBE = np.clip(D @ D.T, 0, None) ** 8 * DW.reshape(1, -1)
LOBE /= LOBE.sum(1, keepdims=True)


def read_exr(path):
    f = OpenEXR.File(path)
    return np.asarray(f.channels()["RGB"].pixels, dtype=np.float64).transpose(2, 0, 1)  # 3, h, w


def reduce(img):
    _, h, w = img.shape
    jo = np.minimum(H - 1, ((np.arange(h) + 0.5) * H / h).astype(int))
    io = np.minimum(W - 1, ((np.arange(w) + 0.5) * W / w).astype(int))
    dw = solid_angles(w, h)
    out, weight = np.zeros((3, H, W)), np.zeros((H, W))
    for j in range(h):
        np.add.at(out, (slice(None), jo[j], io), dw[j] * img[:, j, :])
        np.add.at(weight, (jo[j], io), dw[j])
    return out / weight


def prefilter(m):
    return (m.reshape(3, -1) @ LOBE.T).reshape(3, H, W)


def norm(m):
    return np.sqrt((DW[None] * m * m).sum())


def err(a, b):
    d = norm(a) + norm(b)
    return norm(a - b) / d if d > 0 else 0.0


def read_at(m, d):
    """m (3, h, w) read bilinearly at unit directions d (n, 3): wrapping in azimuth, clamped at the poles."""
    _, h, w = m.shape
    u = (np.arctan2(d[:, 2], d[:, 0]) % (2 * np.pi)) / (2 * np.pi) * w - 0.5
    v = np.clip(np.arccos(np.clip(d[:, 1], -1, 1)) / np.pi * h - 0.5, 0, h - 1)
    u0, v0 = np.floor(u), np.floor(v)
    fu, fv = u - u0, v - v0
    i0 = u0.astype(int) % w
    i1 = (i0 + 1) % w
    j0 = v0.astype(int)
    j1 = np.minimum(j0 + 1, h - 1)
    return ((1 - fu) * (1 - fv) * m[:, j0, i0] + fu * (1 - fv) * m[:, j0, i1]
            + (1 - fu) * fv * m[:, j1, i0] + fu * fv * m[:, j1, i1])


def corrected(x, dirs):
    """ω' = normalize(h − P) for each ω of dirs, h where x + tω leaves the room's box."""
    with np.errstate(divide="ignore"):
        t = np.min(np.where(dirs > 0, (ROOM_HI - x) / dirs, (ROOM_LO - x) / dirs), axis=1)
    h = x + np.maximum(t, 0)[:, None] * dirs - PROBE
    n = np.linalg.norm(h, axis=1, keepdims=True)
    return np.where(n > 1e-9, h / np.maximum(n, 1e-30), dirs)


def sub_directions(ss=8):
    """ss x ss directions per 32x16 pixel, uniform in solid angle."""
    out = []
    edges = np.cos(np.pi * np.arange(H + 1) / H)
    a = (np.arange(ss) + 0.5) / ss
    for j in range(H):
        ct = edges[j] + (edges[j + 1] - edges[j]) * a
        st = np.sqrt(1 - ct * ct)
        for i in range(W):
            ph = 2 * np.pi * (i + a) / W
            CT, PH = np.meshgrid(ct, ph, indexing="ij")
            ST = np.sqrt(1 - CT * CT)
            out.append(np.stack([ST * np.cos(PH), CT, ST * np.sin(PH)], -1).reshape(-1, 3))
    return np.concatenate(out), ss * ss


def render(bin_, scene, at, path):
    if not os.path.exists(path):
        subprocess.run([bin_, "render", scene, "--at", "%g,%g,%g" % tuple(at), "-o", path, "--threads", "1"],
                       check=True, stdout=subprocess.DEVNULL)
    return read_exr(path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--probeplace", default="build/probeplace")
    ap.add_argument("--maps", default="/tmp/box_lookup_check")
    ap.add_argument("--all", action="store_true", help="every grid point, not 10 spread ones")
    args = ap.parse_args()
    os.makedirs(args.maps, exist_ok=True)
    scene = os.path.join(args.maps, "box_room.json")
    with open(scene, "w") as f:
        json.dump(SCENE, f)
    g = SCENE["grid"]
    axes = [np.arange(g["min"][a], g["max"][a] + 1e-6, g["spacing"]) for a in range(3)]
    points = np.array([(x, y, z) for y in axes[1] for z in axes[2] for x in axes[0]])
    if not args.all:
        pick = [int(np.argmin(np.linalg.norm(points - PROBE, axis=1)))]
        while len(pick) < 10:
            d = np.min(np.linalg.norm(points[:, None] - points[pick][None], axis=2), axis=1)
            pick.append(int(np.argmax(d)))
        points = points[pick]
    full = render(args.probeplace, scene, PROBE, os.path.join(args.maps, "probe.exr"))
    raw = reduce(full)
    filtered = prefilter(raw)
    sub, per = sub_directions()
    print("| point (m) | prefilter, then look up (design.md) | plain | raw, then prefilter | supersampled |")
    print("|---|---|---|---|---|")
    rows = []
    for x in points:
        name = "p_%g_%g_%g.exr" % tuple(x)
        own = prefilter(reduce(render(args.probeplace, scene, x, os.path.join(args.maps, name))))
        box = read_at(filtered, corrected(x, D)).reshape(3, H, W)
        raw_box = prefilter(read_at(raw, corrected(x, D)).reshape(3, H, W))
        sup = prefilter(read_at(full, corrected(x, sub)).reshape(3, H, W, per).mean(-1))
        rows.append((err(own, box), err(own, filtered), err(own, raw_box), err(own, sup)))
        print("| (%.1f, %.1f, %.1f) | %.3f | %.3f | %.3f | %.3f |" % (*x, *rows[-1]))
    print("| mean of %d | %.3f | %.3f | %.3f | %.3f |" % (len(rows), *np.mean(rows, axis=0)))


if __name__ == "__main__":
    main()
