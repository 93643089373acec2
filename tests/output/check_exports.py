"""Reads probeplace's exports with the engines' parsers from PyPI and checks them against probes.json.

  python check_exports.py PROBES.json [--tscn F] [--prefab F] [--gltf F] [--gltf-source SRC]... [--tol 1e-5]

godot-parser reads the .tscn, unityparser the .prefab, pygltflib the .gltf/.glb. probes.json is
read with the standard library, not with probeplace's own parser, so the two sides are independent.
Every probe must be there once, at its position, with its box (`projection`, else `influence`),
to `tol` metres. With --gltf-source (a .gltf/.glb the scene's meshes came from), the exported glTF
must carry that file's meshes: every mesh by name with the same primitives, attributes and accessor
data (positions, normals, every TEXCOORD_n, byte for byte), each primitive's material by name with
its factors, and each texture's image with the same bytes as the source's.
Exit 0 and one line per file when all holds; an AssertionError otherwise.
"""
import argparse
import base64
import json
import math
import os
import sys
import urllib.parse


def close(a, b, tol, what):
    assert len(a) == len(b) and all(math.isfinite(float(x)) for x in a), (what, a, b)
    assert all(abs(float(x) - float(y)) <= tol for x, y in zip(a, b)), (what, list(a), list(b))


def expected(probes_path):
    with open(probes_path, encoding="utf-8") as f:
        doc = json.load(f)
    out = {}
    for p in doc["probes"]:
        box = p.get("projection") or p["influence"]
        lo, hi = box["min"], box["max"]
        size = [max(b - a, 0.01) for a, b in zip(lo, hi)]
        centre = [(a + b) / 2 for a, b in zip(lo, hi)]
        out["Probe_%03d" % p["id"]] = {"position": p["position"], "min": lo, "max": hi, "size": size,
                                      "centre": centre, "baked": p.get("baked")}
    return out, os.path.dirname(os.path.abspath(probes_path))


def check_godot(path, want, tol):
    import godot_parser
    scene = godot_parser.load(path)
    head = scene.get_sections()[0]
    assert head.header.name == "gd_scene" and head.header["format"] == 3, head.header
    nodes = scene.get_nodes()
    root = [n for n in nodes if n.header.get("parent") is None]
    assert len(root) == 1 and root[0].header["type"] == "Node3D" and root[0].header["name"] == "ReflectionProbes"
    probes = [n for n in nodes if n.header.get("type") == "ReflectionProbe"]
    assert sorted(n.header["name"] for n in probes) == sorted(want), [n.header["name"] for n in probes]
    for n in probes:
        w = want[n.header["name"]]
        assert n.header["parent"] == ".", n.header
        t = n["transform"]
        assert t.name == "Transform3D" and len(t.args) == 12, t
        close(t.args[:9], [1, 0, 0, 0, 1, 0, 0, 0, 1], 0, "basis")
        origin = t.args[9:]
        size = n.get("size")
        size = list(size.args) if size is not None else [20, 20, 20]  # Godot's default
        offset = n.get("origin_offset")
        offset = list(offset.args) if offset is not None else [0, 0, 0]
        close(origin, w["centre"], tol, n.header["name"] + " box centre")
        close(size, w["size"], tol, n.header["name"] + " size")
        # Godot captures at the node's origin plus origin_offset: the probe itself.
        close([o + d for o, d in zip(origin, offset)], w["position"], tol, n.header["name"] + " capture point")
        assert n["box_projection"] is True
        corners = [[(w["min"], w["max"])[(k >> i) & 1][i] for i in range(3)] for k in range(8)]
        far = max(math.dist(w["position"], c) for c in corners)
        assert n.get("max_distance", 0) >= far - 1e-4, (n.get("max_distance"), far)  # covers the box
        assert 0 < n.get("blend_distance", 1.0) <= min(w["size"]) / 4 + 1e-6, n.get("blend_distance")
    print("godot: %d probes ok" % len(probes))


def check_unity(path, want, folder, tol):
    from unityparser import UnityDocument
    import yaml
    doc = UnityDocument.load_yaml(path)
    by_anchor = {e.anchor: e for e in doc.entries}
    objects = [e for e in doc.entries if type(e).__name__ == "GameObject"]
    probes = [e for e in doc.entries if type(e).__name__ == "ReflectionProbe"]
    roots = [e for e in doc.entries if type(e).__name__ == "Transform" and e.m_Father["fileID"] == "0"]
    assert len(roots) == 1 and by_anchor[roots[0].m_GameObject["fileID"]].m_Name == "ReflectionProbes"
    assert len(probes) == len(want), (len(probes), len(want))
    assert len(roots[0].m_Children) == len(want)
    names = []
    for rp in probes:
        go = by_anchor[rp.m_GameObject["fileID"]]
        names.append(go.m_Name)
        w = want[go.m_Name]
        comps = [by_anchor[c["component"]["fileID"]] for c in go.m_Component]
        tr = [c for c in comps if type(c).__name__ == "Transform"][0]
        assert tr.m_Father["fileID"] == roots[0].anchor
        pos = [float(tr.m_LocalPosition[k]) for k in "xyz"]
        p = w["position"]
        # Unity is left-handed: z flips.
        close(pos, [p[0], p[1], -p[2]], tol, go.m_Name + " position")
        close([float(rp.m_BoxSize[k]) for k in "xyz"], w["size"], tol, go.m_Name + " m_BoxSize")
        off = [float(rp.m_BoxOffset[k]) for k in "xyz"]
        c = w["centre"]
        close(off, [c[0] - p[0], c[1] - p[1], -(c[2] - p[2])], tol, go.m_Name + " m_BoxOffset")
        assert rp.m_BoxProjection == "1"
        tex = rp.m_CustomBakedTexture
        exr = os.path.join(folder, w["baked"]) if w["baked"] else None
        if exr and os.path.exists(exr):
            assert rp.m_Mode == "2" and tex["fileID"] == "8900000", (rp.m_Mode, tex)
            with open(exr + ".meta", encoding="utf-8") as f:
                meta = yaml.safe_load(f)
            assert meta["guid"] == tex["guid"] and len(tex["guid"]) == 32, (meta["guid"], tex)
            assert meta["TextureImporter"]["textureShape"] == 2
        else:
            assert rp.m_Mode == "0" and tex["fileID"] == "0", (rp.m_Mode, tex)
    assert sorted(names) == sorted(want)
    print("unity: %d probes ok" % len(probes))


def check_gltf(path, want, folder, tol):
    import pygltflib
    g = pygltflib.GLTF2().load(path)
    assert g.asset.version == "2.0"
    probes = [n for n in g.nodes if n.name in want]
    assert sorted(n.name for n in probes) == sorted(want), [n.name for n in probes]
    for n in probes:
        w = want[n.name]
        close(n.translation, w["position"], tol, n.name + " translation")
        e = n.extras["probeplace"]
        close(e["position"], w["position"], tol, n.name + " extras.position")
        close(e["projection"]["min"] + e["projection"]["max"], w["min"] + w["max"], tol, n.name + " projection")
        assert "influence" in e
        if w["baked"]:
            target = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)), e["baked"]))
            assert target == os.path.normpath(os.path.join(folder, w["baked"])), (target, e["baked"])
        else:
            assert e["baked"] is None
    meshes = sum(len(m.primitives) for m in g.meshes)
    print("gltf: %d probes ok, %d meshes, %d primitives" % (len(probes), len(g.meshes), meshes))


def buffer_bytes(g, path):
    """The bytes of each buffer of a loaded glTF: the GLB chunk, a data: URI or a file beside it."""
    out = []
    for i, b in enumerate(g.buffers):
        if b.uri is None:
            out.append(g.binary_blob())
        elif b.uri.startswith("data:"):
            out.append(base64.b64decode(b.uri.split(",", 1)[1]))
        else:
            with open(os.path.join(os.path.dirname(path), urllib.parse.unquote(b.uri)), "rb") as f:
                out.append(f.read())
    return out


def view_bytes(g, bufs, view):
    v = g.bufferViews[view]
    start = v.byteOffset or 0
    return bufs[v.buffer][start:start + v.byteLength]


def accessor_bytes(g, bufs, index):
    """An accessor's elements, packed (the view's stride removed), as bytes."""
    a = g.accessors[index]
    size = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}[a.componentType]
    n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}[a.type]
    v = g.bufferViews[a.bufferView]
    data = view_bytes(g, bufs, a.bufferView)
    stride = v.byteStride or size * n
    start = a.byteOffset or 0
    return b"".join(data[start + k * stride:start + k * stride + size * n] for k in range(a.count))


def image_bytes(g, bufs, path, index):
    im = g.images[index]
    if im.bufferView is not None:
        return view_bytes(g, bufs, im.bufferView)
    if im.uri.startswith("data:"):
        return base64.b64decode(im.uri.split(",", 1)[1])
    with open(os.path.join(os.path.dirname(path), urllib.parse.unquote(im.uri)), "rb") as f:
        return f.read()


def texture_infos(material):
    """(slot, textureInfo) of a material's core textures that are set."""
    pbr = material.pbrMetallicRoughness
    slots = {"baseColorTexture": pbr.baseColorTexture if pbr else None,
             "metallicRoughnessTexture": pbr.metallicRoughnessTexture if pbr else None,
             "normalTexture": material.normalTexture, "occlusionTexture": material.occlusionTexture,
             "emissiveTexture": material.emissiveTexture}
    return {k: v for k, v in slots.items() if v is not None}


def check_gltf_source(path, source):
    """The exported glTF carries the source file's meshes, materials, UVs and images unchanged."""
    import pygltflib
    out, src = pygltflib.GLTF2().load(path), pygltflib.GLTF2().load(source)
    ob, sb = buffer_bytes(out, path), buffer_bytes(src, source)
    by_name = {m.name: m for m in out.meshes}
    texcoords = images = 0
    for sm in src.meshes:
        assert sm.name in by_name, ("mesh missing from the export", sm.name, sorted(by_name))
        om = by_name[sm.name]
        assert len(om.primitives) == len(sm.primitives), (sm.name, len(om.primitives), len(sm.primitives))
        for sp, op in zip(sm.primitives, om.primitives):
            sa = {k: v for k, v in vars(sp.attributes).items() if v is not None}
            oa = {k: v for k, v in vars(op.attributes).items() if v is not None}
            assert sorted(sa) == sorted(oa), (sm.name, sorted(sa), sorted(oa))
            for k in sa:
                assert accessor_bytes(src, sb, sa[k]) == accessor_bytes(out, ob, oa[k]), (sm.name, k)
                texcoords += k.startswith("TEXCOORD_")
            if sp.indices is not None:
                assert accessor_bytes(src, sb, sp.indices) == accessor_bytes(out, ob, op.indices), sm.name
            if sp.material is None:
                assert op.material is None
                continue
            smat, omat = src.materials[sp.material], out.materials[op.material]
            assert smat.name == omat.name, (smat.name, omat.name)
            sp_, op_ = smat.pbrMetallicRoughness, omat.pbrMetallicRoughness
            assert (sp_ is None) == (op_ is None), smat.name
            if sp_ is not None:
                assert (sp_.baseColorFactor, sp_.metallicFactor, sp_.roughnessFactor) == \
                    (op_.baseColorFactor, op_.metallicFactor, op_.roughnessFactor), smat.name
            assert smat.emissiveFactor == omat.emissiveFactor and smat.alphaMode == omat.alphaMode, smat.name
            st, ot = texture_infos(smat), texture_infos(omat)
            assert sorted(st) == sorted(ot), (smat.name, sorted(st), sorted(ot))
            for slot in st:
                assert st[slot].texCoord == ot[slot].texCoord, (smat.name, slot)
                s_img = src.textures[st[slot].index].source
                o_img = out.textures[ot[slot].index].source
                assert image_bytes(src, sb, source, s_img) == image_bytes(out, ob, path, o_img), (smat.name, slot)
                assert out.images[o_img].bufferView is not None or out.images[o_img].uri.startswith("data:")
                images += 1
    print("gltf source %s: %d meshes, %d texcoord sets, %d texture images carried" %
          (os.path.basename(source), len(src.meshes), texcoords, images))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("probes")
    ap.add_argument("--tscn")
    ap.add_argument("--prefab")
    ap.add_argument("--gltf")
    ap.add_argument("--gltf-source", action="append", default=[])
    ap.add_argument("--tol", type=float, default=1e-5)
    a = ap.parse_args()
    want, folder = expected(a.probes)
    assert want, "no probes in " + a.probes
    if a.tscn:
        check_godot(a.tscn, want, a.tol)
    if a.prefab:
        check_unity(a.prefab, want, folder, a.tol)
    if a.gltf:
        check_gltf(a.gltf, want, folder, a.tol)
        for source in a.gltf_source:
            check_gltf_source(a.gltf, source)


if __name__ == "__main__":
    sys.exit(main())
