"""Renders a probeplace probe with Blender Cycles, an independent renderer, and compares it to ours.

    blender -b --factory-startup --python tools/cycles_probe.py -- SCENE.json --at X,Y,Z
        [--resolution WxH] [--spp N] [--bounces N] [-o cycles.exr] [--compare probe.exr]
        [--json report.json]

The scene file may hold mesh shapes (.gltf, read by this script, not by our loader: triangles,
the first texture coordinate set, repeat or clamp samplers, images decoded by Blender), quad
lights and a sky (docs/scene-format.md); anything else is refused (exit 2, naming the field).
How our conventions map onto Cycles' (docs/renderer.md, "An independent renderer"):

- frames: probeplace (x, y, z), +Y up, is Blender (x, -z, y), as the glTF importer converts;
- the equirect mapping of docs/design.md#conventions: an equirectangular panoramic camera
  turned so that column 0 looks along +X and the top row along +Y;
- materials: the glTF base colour (texture x factor, decoded from sRGB by Blender before its
  bilinear filter) feeds a Diffuse BSDF (Lambertian, like ours); the emission (texture x factor
  x strength) emits from the front side only, as ours; a quad light is an emitting mesh quad of radiance L
  (Cycles' Emission shader of strength 1 emits radiance = its colour) facing u x v, black behind;
- the sky is the world's background colour; bounces: Cycles' diffuse and total bounce limits
  count as ours do (design.md#conventions); the pixel filter is a box one pixel wide, as our
  jitter inside the pixel; no denoising, no clamping.

With --compare, prints (and writes with --json) the relative error of ours against Cycles per
pixel: median and 95th percentile over the pixels where Cycles is above 1 % of its mean
luminance, and the mean luminance of each. Exit 0 done, 2 bad input, 1 anything else.
"""
import json
import math
import os
import sys

import bpy  # noqa: E402  (Blender's module)


class InputError(Exception):
    pass


def parse_args(argv):
    args = argv[argv.index("--") + 1:] if "--" in argv else []
    opt = {"resolution": (128, 64), "spp": 256, "bounces": 1, "out": "cycles.exr", "compare": None,
           "json": None, "at": None, "scene": None}
    k = 0
    while k < len(args):
        a = args[k]
        def value():
            if k + 1 >= len(args):
                raise InputError("option %s: expected a value after it" % a)
            return args[k + 1]
        if a == "--at":
            try:
                opt["at"] = tuple(float(x) for x in value().split(","))
            except ValueError:
                opt["at"] = ()
            if len(opt["at"]) != 3 or not all(math.isfinite(x) for x in opt["at"]):
                raise InputError("--at %s: expected X,Y,Z (three finite numbers)" % value())
            k += 2
        elif a == "--resolution":
            try:
                w, h = (int(x) for x in value().lower().split("x"))
            except ValueError:
                w = h = 0
            if w < 1 or h < 1:
                raise InputError("--resolution %s: expected WxH with positive integers" % value())
            opt["resolution"] = (w, h)
            k += 2
        elif a in ("--spp", "--bounces"):
            try:
                n = int(value())
            except ValueError:
                n = -1
            if n < (1 if a == "--spp" else 0):
                raise InputError("%s %s: expected an integer of at least %d" % (a, value(), 1 if a == "--spp" else 0))
            opt[a[2:]] = n
            k += 2
        elif a in ("-o", "--compare", "--json"):
            opt["out" if a == "-o" else a[2:]] = value()
            k += 2
        elif opt["scene"] is None and not a.startswith("-"):
            opt["scene"] = a
            k += 1
        else:
            raise InputError("unknown argument %s" % a)
    if opt["scene"] is None or opt["at"] is None:
        raise InputError("usage: cycles_probe.py SCENE.json --at X,Y,Z [options]")
    return opt


def to_blender(p):
    """probeplace (x, y, z), +Y up, as Blender (x, -z, y), +Z up."""
    return (p[0], -p[2], p[1])


def vec3(scene_file, where, v):
    if not isinstance(v, list) or len(v) != 3 or not all(isinstance(x, (int, float)) for x in v):
        raise InputError("%s: %s: expected an array of 3 numbers" % (scene_file, where))
    return [float(x) for x in v]


def read_scene(path):
    try:
        with open(path) as f:
            scene = json.load(f)
    except (OSError, ValueError) as e:
        raise InputError("%s: cannot read it as JSON (%s)" % (path, e))
    meshes, quads = [], []
    for k, s in enumerate(scene.get("shapes", [])):
        if s.get("type") != "mesh":
            raise InputError("%s: shapes[%d].type: %r is not supported by this tool; expected \"mesh\""
                             % (path, k, s.get("type")))
        for key in s:
            if key not in ("type", "file", "material"):
                raise InputError("%s: shapes[%d].%s: not supported by this tool" % (path, k, key))
        f = os.path.join(os.path.dirname(os.path.abspath(path)), s.get("file", ""))
        if not f.lower().endswith(".gltf") or not os.path.isfile(f):
            raise InputError("%s: shapes[%d].file: expected an existing .gltf file" % (path, k))
        meshes.append(f)
    for k, l in enumerate(scene.get("lights", [])):
        if l.get("type") != "quad":
            raise InputError("%s: lights[%d].type: %r is not supported by this tool; expected \"quad\""
                             % (path, k, l.get("type")))
        quads.append({name: vec3(path, "lights[%d].%s" % (k, name), l.get(name))
                      for name in ("corner", "u", "v", "radiance")})
    sky = scene.get("sky", {}).get("radiance", [0.0, 0.0, 0.0])
    return meshes, quads, vec3(path, "sky.radiance", sky)


def read_gltf(path):
    """A .gltf file as Blender meshes and materials, read here (Blender 3.4's own importer needs
    numpy, which Debian's blender package does not pull in): triangles with their first texture
    coordinate set, nodes without transforms, buffers as data: URIs or files, images as files."""
    import base64
    import struct
    try:
        with open(path) as f:
            g = json.load(f)
    except (OSError, ValueError) as e:
        raise InputError("%s: cannot read it as glTF JSON (%s)" % (path, e))
    base = os.path.dirname(os.path.abspath(path))
    buffers = []
    for k, b in enumerate(g.get("buffers", [])):
        uri = b.get("uri", "")
        if uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            try:
                with open(os.path.join(base, uri), "rb") as f:
                    buffers.append(f.read())
            except OSError:
                raise InputError("%s: buffers[%d].uri: expected a data: URI or a file beside it" % (path, k))

    def accessor(k, comps):
        a = g["accessors"][k]
        view = g["bufferViews"][a["bufferView"]]
        data = buffers[view["buffer"]]
        off = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        fmt = {5126: "f", 5125: "I", 5123: "H", 5121: "B"}.get(a["componentType"])
        if fmt is None:
            raise InputError("%s: accessors[%d].componentType: %d not supported" % (path, k, a["componentType"]))
        size = struct.calcsize(fmt)
        stride = view.get("byteStride", size * comps)
        return [struct.unpack_from("<%d%s" % (comps, fmt), data, off + i * stride) for i in range(a["count"])]

    images = []
    for k, im in enumerate(g.get("images", [])):
        if "uri" not in im:
            raise InputError("%s: images[%d]: expected a uri (embedded images are not supported here)" % (path, k))
        f = os.path.join(base, im["uri"])
        if not os.path.isfile(f):
            raise InputError("%s: images[%d].uri: %s does not exist" % (path, k, im["uri"]))
        images.append(bpy.data.images.load(f, check_existing=True))
    materials = [material(path, g, k, images) for k in range(len(g.get("materials", [])))]
    for n, node in enumerate(g.get("nodes", [])):
        for key in ("matrix", "translation", "rotation", "scale", "children"):
            if key in node:
                raise InputError("%s: nodes[%d].%s: node transforms are not supported here" % (path, n, key))
        if "mesh" not in node:
            continue
        for p, prim in enumerate(g["meshes"][node["mesh"]]["primitives"]):
            if prim.get("mode", 4) != 4:
                raise InputError("%s: meshes[%d].primitives[%d].mode: expected triangles" % (path, node["mesh"], p))
            pos = accessor(prim["attributes"]["POSITION"], 3)
            uv = accessor(prim["attributes"]["TEXCOORD_0"], 2) if "TEXCOORD_0" in prim["attributes"] else None
            idx = [i[0] for i in accessor(prim["indices"], 1)] if "indices" in prim else list(range(len(pos)))
            mesh = bpy.data.meshes.new("mesh_%d_%d" % (n, p))
            mesh.from_pydata([to_blender(v) for v in pos], [],
                             [tuple(idx[t:t + 3]) for t in range(0, len(idx) - 2, 3)])
            if uv:
                layer = mesh.uv_layers.new(name="UV0")
                for loop in mesh.loops:  # glTF's (0, 0) is the image's top-left, Blender's its bottom-left
                    u, v = uv[loop.vertex_index]
                    layer.data[loop.index].uv = (u, 1.0 - v)
            if "material" in prim:
                mesh.materials.append(materials[prim["material"]])
            obj = bpy.data.objects.new(mesh.name, mesh)
            bpy.context.scene.collection.objects.link(obj)


def texture_node(nt, path, g, info, images, colour_space):
    """An Image Texture node of a glTF textureInfo on UV0, with its sampler's wrap mode."""
    tex = g["textures"][info["index"]]
    node = nt.nodes.new("ShaderNodeTexImage")
    node.image = images[tex["source"]]
    node.image.colorspace_settings.name = colour_space
    node.interpolation = "Linear"
    sampler = g.get("samplers", [{}])[tex["sampler"]] if "sampler" in tex else {}
    wraps = {sampler.get("wrapS", 10497), sampler.get("wrapT", 10497)}
    if len(wraps) != 1 or wraps.pop() not in (10497, 33071):
        raise InputError("%s: textures[%d].sampler: only repeat or clamp, the same on both axes, is supported here"
                         % (path, info["index"]))
    node.extension = "REPEAT" if sampler.get("wrapS", 10497) == 10497 else "EXTEND"
    uvmap = nt.nodes.new("ShaderNodeUVMap")
    uvmap.uv_map = "UV0"
    nt.links.new(uvmap.outputs["UV"], node.inputs["Vector"])
    return node.outputs["Color"]


def scaled(nt, colour, factor):
    """colour x factor (RGB), as a MixRGB multiply node, or the factor alone."""
    if colour is None:
        return None
    mul = nt.nodes.new("ShaderNodeMixRGB")
    mul.blend_type = "MULTIPLY"
    mul.inputs["Fac"].default_value = 1.0
    nt.links.new(colour, mul.inputs["Color1"])
    mul.inputs["Color2"].default_value = (factor[0], factor[1], factor[2], 1.0)
    return mul.outputs["Color"]


def bare_material(name):
    """A node material with nothing but its output node: (material, node tree, output node)."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        if n.type != "OUTPUT_MATERIAL":
            nt.nodes.remove(n)
    return mat, nt, nt.nodes[0]


def material(path, g, k, images):
    """glTF material k as a Diffuse BSDF (Lambertian, as ours) of base colour texture x factor,
    clamped below 0.99 as our loader does, plus its emission (texture x factor) from the front only."""
    m = g["materials"][k]
    pbr = m.get("pbrMetallicRoughness", {})
    mat, nt, out = bare_material(m.get("name", "material_%d" % k))
    factor = [min(0.99, x) for x in pbr.get("baseColorFactor", [1, 1, 1, 1])[:3]]
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (factor[0], factor[1], factor[2], 1.0)
    if "baseColorTexture" in pbr:
        tex = texture_node(nt, path, g, pbr["baseColorTexture"], images, "sRGB")
        nt.links.new(scaled(nt, tex, factor), diffuse.inputs["Color"])
    shader = diffuse.outputs["BSDF"]
    strength = m.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
    efactor = [x * strength for x in m.get("emissiveFactor", [0, 0, 0])]
    if max(efactor) > 0.0:
        em = nt.nodes.new("ShaderNodeEmission")
        em.inputs["Strength"].default_value = 1.0
        em.inputs["Color"].default_value = (efactor[0], efactor[1], efactor[2], 1.0)
        if "emissiveTexture" in m:
            tex = texture_node(nt, path, g, m["emissiveTexture"], images, "sRGB")
            nt.links.new(scaled(nt, tex, efactor), em.inputs["Color"])
        geo = nt.nodes.new("ShaderNodeNewGeometry")
        none = nt.nodes.new("ShaderNodeEmission")
        none.inputs["Strength"].default_value = 0.0
        side = nt.nodes.new("ShaderNodeMixShader")  # front: the emission, back: none
        nt.links.new(geo.outputs["Backfacing"], side.inputs["Fac"])
        nt.links.new(em.outputs["Emission"], side.inputs[1])
        nt.links.new(none.outputs["Emission"], side.inputs[2])
        add = nt.nodes.new("ShaderNodeAddShader")
        nt.links.new(diffuse.outputs["BSDF"], add.inputs[0])
        nt.links.new(side.outputs["Shader"], add.inputs[1])
        shader = add.outputs["Shader"]
    nt.links.new(shader, out.inputs["Surface"])
    return mat


def quad_light(k, q):
    """An emitting quad of radiance q.radiance facing u x v, black and opaque behind."""
    c, u, v = q["corner"], q["u"], q["v"]
    pts = [c, [c[i] + u[i] for i in range(3)], [c[i] + u[i] + v[i] for i in range(3)], [c[i] + v[i] for i in range(3)]]
    mesh = bpy.data.meshes.new("quad_light_%d" % k)
    mesh.from_pydata([to_blender(p) for p in pts], [], [(0, 1, 2, 3)])  # winding: normal u x v
    obj = bpy.data.objects.new(mesh.name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    mat, nt, out = bare_material(mesh.name)
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = (q["radiance"][0], q["radiance"][1], q["radiance"][2], 1.0)
    em.inputs["Strength"].default_value = 1.0
    black = nt.nodes.new("ShaderNodeBsdfDiffuse")
    black.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    geo = nt.nodes.new("ShaderNodeNewGeometry")
    side = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(geo.outputs["Backfacing"], side.inputs["Fac"])
    nt.links.new(em.outputs["Emission"], side.inputs[1])
    nt.links.new(black.outputs["BSDF"], side.inputs[2])
    nt.links.new(side.outputs["Shader"], out.inputs["Surface"])
    mesh.materials.append(mat)


def build(opt):
    meshes, quads, sky = read_scene(opt["scene"])
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    for f in meshes:
        read_gltf(f)
    for k, q in enumerate(quads):
        quad_light(k, q)
    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (sky[0], sky[1], sky[2], 1.0)
    bg.inputs["Strength"].default_value = 1.0
    scene.world = world

    # The camera: equirectangular, turned so that the image is our mapping (column 0 along +X,
    # columns turning towards +Z, the top row along +Y; in Blender +X, -Y and +Z).
    cam_data = bpy.data.cameras.new("probe")
    cam_data.type = "PANO"
    if hasattr(cam_data, "panorama_type"):
        cam_data.panorama_type = "EQUIRECTANGULAR"
    else:
        cam_data.cycles.panorama_type = "EQUIRECTANGULAR"
    cam_data.clip_start = 1e-4
    cam_data.clip_end = 1e6
    cam = bpy.data.objects.new("probe", cam_data)
    scene.collection.objects.link(cam)
    cam.location = to_blender(opt["at"])
    cam.rotation_mode = "XYZ"
    cam.rotation_euler = (math.pi / 2, 0.0, math.pi / 2)
    scene.camera = cam

    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = opt["spp"]
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.max_bounces = opt["bounces"]
    c.diffuse_bounces = opt["bounces"]
    c.glossy_bounces = c.transmission_bounces = c.volume_bounces = c.transparent_max_bounces = 0
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    c.caustics_reflective = c.caustics_refractive = False
    c.blur_glossy = 0.0
    c.pixel_filter_type = "BOX"
    c.filter_width = 1.0
    c.seed = 1
    scene.view_settings.view_transform = "Standard"
    scene.render.resolution_x, scene.render.resolution_y = opt["resolution"]
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.filepath = os.path.abspath(opt["out"])


def load_exr(path):
    img = bpy.data.images.load(os.path.abspath(path), check_existing=False)
    w, h = img.size
    px = list(img.pixels[:])
    ch = img.channels
    rows = []  # rows from the top, RGB
    for j in range(h):
        src = h - 1 - j  # Blender's pixels start at the bottom row
        rows.append([tuple(px[(src * w + i) * ch + c] for c in range(3)) for i in range(w)])
    bpy.data.images.remove(img)
    return w, h, rows


def compare(cycles_path, ours_path):
    wc, hc, a = load_exr(cycles_path)
    wo, ho, b = load_exr(ours_path)
    if (wc, hc) != (wo, ho):
        raise InputError("%s: %dx%d; expected the resolution of the Cycles render, %dx%d" % (ours_path, wo, ho, wc, hc))
    lum = lambda p: 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
    ya = [[lum(p) for p in row] for row in a]
    yb = [[lum(p) for p in row] for row in b]
    # Solid-angle weights of the rows, as every sum over a probe (design.md#conventions).
    wrow = [math.cos(math.pi * j / hc) - math.cos(math.pi * (j + 1) / hc) for j in range(hc)]
    total = sum(wrow) * wc
    mean_a = sum(wrow[j] * sum(ya[j]) for j in range(hc)) / total
    mean_b = sum(wrow[j] * sum(yb[j]) for j in range(hc)) / total
    rel = sorted(abs(yb[j][i] - ya[j][i]) / ya[j][i] for j in range(hc) for i in range(wc)
                 if ya[j][i] > 0.01 * mean_a)
    q = lambda f: rel[min(len(rel) - 1, int(f * len(rel)))] if rel else float("nan")
    return {"pixels": len(rel), "median_rel_error": q(0.5), "p95_rel_error": q(0.95),
            "mean_luminance_cycles": mean_a, "mean_luminance_ours": mean_b,
            "mean_ratio": mean_b / mean_a if mean_a > 0 else float("nan")}


def main():
    try:
        opt = parse_args(sys.argv)
        build(opt)
        bpy.ops.render.render(write_still=True)
        print("cycles_probe: wrote %s" % opt["out"])
        if opt["compare"]:
            if not os.path.isfile(opt["compare"]):
                raise InputError("%s: no such file (--compare)" % opt["compare"])
            r = compare(opt["out"], opt["compare"])
            print("cycles_probe: " + json.dumps(r, sort_keys=True))
            if opt["json"]:
                with open(opt["json"], "w") as f:
                    json.dump(r, f, indent=1, sort_keys=True)
    except InputError as e:
        print("cycles_probe: %s" % e, file=sys.stderr)
        sys.stderr.flush()
        os._exit(2)
    except Exception as e:  # noqa: BLE001  (exit 1 with the reason, not Blender's traceback and 0)
        print("cycles_probe: %s: %s" % (type(e).__name__, e), file=sys.stderr)
        sys.stderr.flush()
        os._exit(1)
    sys.stdout.flush()
    os._exit(0)


main()
