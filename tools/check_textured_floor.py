#!/usr/bin/env python3
"""An independent check of textured rendering, in plain Python (float64, no OpenImageIO, no
assimp, no probeplace code): writes a glTF floor with a 4x4 sRGB PNG checker-like texture
(PNG encoded here with zlib), a point light over it, renders one probe with
`probeplace render --bounces 0`, and compares every floor pixel with the analytic radiance
albedo/pi * I cos / r^2, where albedo is the bilinear mix of the texels (centres at
(k+0.5)/4, repeating) decoded from sRGB, times the 0.99 clamp of file albedos.
Usage: tools/check_textured_floor.py BUILD_DIR   (prints the worst and mean relative error)."""
import base64, json, math, os, struct, subprocess, sys, tempfile, zlib

build = sys.argv[1] if len(sys.argv) > 1 else "build"
N, W, H, SPP = 4, 64, 32, 256
codes = [[[(37 * i + 71 * j + 53 * c) % 230 + 20 for c in range(3)] for i in range(N)] for j in range(N)]

def png(rows):
    raw = b"".join(b"\0" + bytes(v for px in row for v in px) for row in rows)
    chunk = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", N, N, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))

def gltf():
    # Floor 8 x 8 m at y = 0 facing up; uv (0,0) at (-4,0,-4), s along +z, t along +x.
    pos = [(-4, 0, -4), (-4, 0, 4), (4, 0, 4), (4, 0, -4)]
    uv = [(0, 0), (1, 0), (1, 1), (0, 1)]
    idx = [0, 1, 2, 0, 2, 3]
    b = b"".join(struct.pack("<3f", *p) for p in pos) + b"".join(struct.pack("<3f", 0, 1, 0) for _ in pos)
    b += b"".join(struct.pack("<2f", *t) for t in uv) + struct.pack("<6I", *idx)
    views = [{"buffer": 0, "byteOffset": o, "byteLength": n} for o, n in ((0, 48), (48, 48), (96, 32), (128, 24))]
    acc = [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-4, 0, -4], "max": [4, 0, 4]},
           {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
           {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
           {"bufferView": 3, "componentType": 5125, "count": 6, "type": "SCALAR"}]
    return {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
            "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}, "metallicFactor": 0}}],
            "textures": [{"source": 0, "sampler": 0}], "samplers": [{"wrapS": 10497, "wrapT": 10497}],
            "images": [{"uri": "tex.png"}], "accessors": acc, "bufferViews": views,
            "buffers": [{"byteLength": len(b), "uri": "data:application/octet-stream;base64," + base64.b64encode(b).decode()}]}

def srgb(c):
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4

def albedo(x, z, c):
    fs, ft = (z + 4) / 8 * N - 0.5, (x + 4) / 8 * N - 0.5
    i0, j0 = math.floor(fs), math.floor(ft)
    a, b = fs - i0, ft - j0
    code = lambda i, j: codes[j % N][i % N][c] / 255.0
    v = (1 - a) * (1 - b) * code(i0, j0) + a * (1 - b) * code(i0 + 1, j0) + (1 - a) * b * code(i0, j0 + 1) + a * b * code(i0 + 1, j0 + 1)
    return 0.99 * srgb(v)

def radiance(p, d, c):
    if d[1] >= 0: return 0.0
    t = -p[1] / d[1]
    x, z = p[0] + t * d[0], p[2] + t * d[2]
    if abs(x) > 4 or abs(z) > 4: return 0.0
    lx, ly, lz = -x, 2.0, -z
    r2 = lx * lx + ly * ly + lz * lz
    return albedo(x, z, c) / math.pi * 10.0 * (ly / math.sqrt(r2)) / r2

def pixel(p, i, j, c, n=8):
    c0, c1 = math.cos(math.pi * j / H), math.cos(math.pi * (j + 1) / H)
    s = 0.0
    for a in range(n):
        for b in range(n):
            ct = c0 + (b + 0.5) / n * (c1 - c0); st = math.sqrt(max(0.0, 1 - ct * ct))
            ph = 2 * math.pi * (i + (a + 0.5) / n) / W
            s += radiance(p, (st * math.cos(ph), ct, st * math.sin(ph)), c)
    return s / (n * n)

with tempfile.TemporaryDirectory() as d:
    open(os.path.join(d, "tex.png"), "wb").write(png(codes))
    json.dump(gltf(), open(os.path.join(d, "floor.gltf"), "w"))
    json.dump({"shapes": [{"type": "mesh", "file": "floor.gltf"}],
               "lights": [{"type": "point", "position": [0, 2, 0], "intensity": [10, 10, 10]}],
               "grid": {"min": [0, 1, 0], "max": [0, 1, 0]}}, open(os.path.join(d, "floor.json"), "w"))
    exr = os.path.join(d, "probe.exr")
    subprocess.run([os.path.join(build, "probeplace"), "render", os.path.join(d, "floor.json"), "--at", "0.3,1,0.2",
                    "--resolution", f"{W}x{H}", "--spp", str(SPP), "--bounces", "0", "--strict-textures", "-o", exr], check=True)
    dump = subprocess.run(["oiiotool", "--dumpdata:empty=1", exr], check=True, capture_output=True, text=True).stdout
    img = {}
    for line in dump.splitlines():
        line = line.strip()
        if line.startswith("Pixel ("):
            xy, vals = line[len("Pixel ("):].split("):")
            x, y = (int(v) for v in xy.split(","))
            img[(x, y)] = [float(v) for v in vals.split()[:3]]
    p = (0.3, 1.0, 0.2)
    errs = []
    for j in range(H // 2 + 2, H):
        for i in range(W):
            for c in range(3):
                e = pixel(p, i, j, c)
                if e > 1e-4: errs.append(abs(img[(i, j)][c] - e) / e)
    errs.sort()
    q = lambda f: errs[min(len(errs) - 1, int(f * len(errs)))]
    print(f"{len(errs)} floor pixel-channels below the horizon: relative error mean {sum(errs)/len(errs):.3%}, "
          f"median {q(0.5):.3%}, 95th percentile {q(0.95):.3%}, worst {errs[-1]:.3%} ({SPP} spp, {W}x{H}; "
          "the worst are pixels next to the horizon, where the jitter inside a pixel sweeps many texels)")
