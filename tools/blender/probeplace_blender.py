# probeplace <-> Blender: import a placement (probes.json) as EEVEE reflection
# probes, export the artist's changes as an edits file (docs/edits.md).
#
# As an add-on: File > Import > probeplace probes.json, File > Export >
# probeplace edits. From the command line (docs/blender.md):
#
#   blender -b --python probeplace_blender.py -- --import probes.json --save level.blend [--glyphs]
#   blender -b level.blend --python probeplace_blender.py -- --export-edits edits.json
#
# Pure Python standard library + bpy. Works with Blender 3.4 (Debian 12) and
# newer: the probe type is looked up in what bpy.data.lightprobes.new accepts
# ('CUBE' in 3.x, 'SPHERE' in 4.x) and optional probe settings are guarded.
#
# Frames: probeplace is right-handed, +Y up, metres; Blender is right-handed,
# +Z up. probeplace (x, y, z) -> Blender (x, -z, y), a +90 degree rotation
# about X; back: Blender (X, Y, Z) -> probeplace (X, Z, -Y).

bl_info = {
    "name": "probeplace probes",
    "author": "probeplace",
    "version": (1, 0, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > probeplace probes.json, File > Export > probeplace edits",
    "description": "Import probeplace's reflection probes as EEVEE light probes; export edits",
    "category": "Import-Export",
}

import json
import math
import os
import sys

import bpy

EDITS_VERSION = 1
MOVE_TOLERANCE = 1e-3  # metres: a probe that moved less than this has not moved
ROUND_DIGITS = 6       # positions written to the edits file are rounded to a micrometre

# Custom property names (on objects and on the scene).
P_KIND = "probeplace_kind"          # "probe" | "candidate" | "influence" | "projection"
P_ID = "probeplace_id"
P_SOURCE = "probeplace_source"
P_REPR = "probeplace_representative"
P_CLUSTER = "probeplace_cluster"
P_POS = "probeplace_position"       # original position, probeplace frame
P_INFL_MIN = "probeplace_influence_min"
P_INFL_MAX = "probeplace_influence_max"
P_PROJ_MIN = "probeplace_projection_min"  # the box an engine projects onto, probeplace frame
P_PROJ_MAX = "probeplace_projection_max"
P_LOCK = "probeplace_lock"
P_GRID_INDEX = "probeplace_grid_index"
S_SCENE = "probeplace_scene"        # scene name from probes.json
S_SPACING = "probeplace_spacing"    # grid spacing, metres
S_ORIGINALS = "probeplace_originals"  # JSON: [{"id", "position"}] as imported
S_SOURCE_FILE = "probeplace_source_file"

ROOT_COLLECTION = "probeplace"


class ProbeplaceError(Exception):
    """Bad input: the message names the file and the field."""


# --- frames ---------------------------------------------------------------

def to_blender(p):
    x, y, z = (float(v) for v in p)
    return (x, -z, y)


def to_probeplace(p):
    x, y, z = (float(v) for v in p)
    return (x, z, -y)


def _rounded(p):
    return [round(float(v), ROUND_DIGITS) + 0.0 for v in p]  # + 0.0 turns -0.0 into 0.0


# --- Blender version differences -----------------------------------------

def reflection_probe_type():
    """The identifier bpy.data.lightprobes.new takes for a reflection cubemap."""
    try:
        items = bpy.data.lightprobes.bl_rna.functions["new"].parameters["type"].enum_items
        accepted = [e.identifier for e in items]
    except (KeyError, AttributeError):
        accepted = []
    for t in ("CUBE", "CUBEMAP", "SPHERE"):  # 3.x function enum, 3.x property enum, 4.x
        if t in accepted:
            return t
    return "SPHERE" if bpy.app.version >= (4, 0, 0) else "CUBE"


def is_reflection_probe(obj):
    return (obj.type == "LIGHT_PROBE" and obj.data is not None
            and getattr(obj.data, "type", "") in ("CUBE", "CUBEMAP", "SPHERE"))


def _set_enum(data, prop, value):
    try:
        if prop in data.bl_rna.properties and value in [e.identifier for e in data.bl_rna.properties[prop].enum_items]:
            setattr(data, prop, value)
            return True
    except (AttributeError, TypeError):
        pass
    return False


def _set(data, prop, value):
    if hasattr(data, prop):
        try:
            setattr(data, prop, value)
            return True
        except (AttributeError, TypeError, ValueError):
            pass
    return False


# --- probes.json ----------------------------------------------------------

def _vec3(v, where):
    if not isinstance(v, (list, tuple)) or len(v) != 3 or not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in v):
        raise ProbeplaceError("%s: expected an array of 3 numbers" % where)
    if not all(math.isfinite(c) for c in v):
        raise ProbeplaceError("%s: expected finite numbers" % where)
    return [float(c) for c in v]


def load_probes(path):
    try:
        with open(path, "r", encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        raise ProbeplaceError("%s: cannot read: %s" % (path, e.strerror or e))
    except ValueError as e:
        raise ProbeplaceError("%s: not JSON: %s" % (path, e))
    if not isinstance(doc, dict):
        raise ProbeplaceError("%s: expected an object at the top level" % path)
    scene = doc.get("scene")
    name = scene.get("name") if isinstance(scene, dict) else scene
    if not isinstance(name, str):
        raise ProbeplaceError("%s: scene.name: expected a string" % path)
    grid = doc.get("grid")
    spacing = grid.get("spacing") if isinstance(grid, dict) else None
    if not isinstance(spacing, (int, float)) or isinstance(spacing, bool) or not spacing > 0:
        raise ProbeplaceError("%s: grid.spacing: expected a positive number" % path)
    probes = doc.get("probes")
    if not isinstance(probes, list):
        raise ProbeplaceError("%s: probes: expected an array" % path)
    out = []
    seen = set()
    for k, p in enumerate(probes):
        where = "%s: probes[%d]" % (path, k)
        if not isinstance(p, dict):
            raise ProbeplaceError("%s: expected an object" % where)
        pid = p.get("id", k)
        if not isinstance(pid, int) or isinstance(pid, bool) or pid < 0:
            raise ProbeplaceError("%s.id: expected a non-negative integer" % where)
        if pid in seen:
            raise ProbeplaceError("%s.id: %d appears twice" % (where, pid))
        seen.add(pid)
        cluster = p.get("cluster", -1)
        if not isinstance(cluster, int) or isinstance(cluster, bool):
            raise ProbeplaceError("%s.cluster: expected an integer" % where)
        infl = p.get("influence")
        imin = imax = None
        if infl is not None:
            if not isinstance(infl, dict):
                raise ProbeplaceError("%s.influence: expected {min, max}" % where)
            imin = _vec3(infl.get("min"), where + ".influence.min")
            imax = _vec3(infl.get("max"), where + ".influence.max")
        # The projection box (fitted to the walls) when probes.json has one, else the influence box.
        proj = p.get("projection")
        pmin, pmax = imin, imax
        if proj is not None:
            if not isinstance(proj, dict):
                raise ProbeplaceError("%s.projection: expected {min, max}" % where)
            pmin = _vec3(proj.get("min"), where + ".projection.min")
            pmax = _vec3(proj.get("max"), where + ".projection.max")
            if any(a > b for a, b in zip(pmin, pmax)):
                raise ProbeplaceError("%s.projection: expected min <= max on every axis" % where)
        out.append({
            "id": pid,
            "position": _vec3(p.get("position"), where + ".position"),
            "source": str(p.get("source", "auto")),
            "representative": str(p.get("representative", "")),
            "cluster": cluster,
            "influence_min": imin,
            "influence_max": imax,
            "projection_min": pmin,
            "projection_max": pmax,
        })
    cands = doc.get("candidates", [])
    if not isinstance(cands, list):
        raise ProbeplaceError("%s: candidates: expected an array" % path)
    cand_out = []
    for k, c in enumerate(cands):
        where = "%s: candidates[%d]" % (path, k)
        if not isinstance(c, dict):
            raise ProbeplaceError("%s: expected an object" % where)
        gi = c.get("grid_index", k)
        cl = c.get("cluster", -1)
        if not isinstance(gi, int) or isinstance(gi, bool):
            raise ProbeplaceError("%s.grid_index: expected an integer" % where)
        if not isinstance(cl, int) or isinstance(cl, bool):
            raise ProbeplaceError("%s.cluster: expected an integer" % where)
        cand_out.append({"grid_index": gi, "position": _vec3(c.get("position"), where + ".position"), "cluster": cl})
    return {"scene": name, "spacing": float(spacing), "probes": out, "candidates": cand_out}


def parallax_half_extents(probe, spacing):
    """Half extents, probeplace axes, of the smallest probe-centred box holding the projection box.

    EEVEE's custom parallax volume is a box centred on the probe object and scaled with it, so a
    box that is not centred on the probe cannot be set exactly: the object's scale makes each half
    extent reach the farther face of the projection box on its axis (at least a tenth of a grid
    spacing). The exact box stays in the custom properties and is drawn with --glyphs.
    """
    lo, hi, p = probe["projection_min"], probe["projection_max"], probe["position"]
    if lo is None or hi is None:
        return [spacing] * 3
    return [max(c - a, b - c, 0.1 * spacing) for a, b, c in zip(lo, hi, p)]


def influence_radius(probe, spacing, half=(1.0, 1.0, 1.0)):
    """The radius, in the object's scaled space, of an ellipsoid that holds the influence box.

    EEVEE's probe influence is centred on the probe, probeplace's box is not (it bounds the
    points the probe serves), so an exact box cannot be set; the ellipsoid reaches every corner
    of the box, and at least one grid spacing. `half` is the object's scale (probeplace axes).
    """
    lo, hi, p = probe["influence_min"], probe["influence_max"], probe["position"]
    r = spacing / max(half)
    if lo is not None and hi is not None:
        for k in range(8):
            corner = [(lo, hi)[(k >> i) & 1][i] for i in range(3)]
            r = max(r, math.sqrt(sum(((c - q) / h) ** 2 for c, q, h in zip(corner, p, half))))
    return r


# --- import ----------------------------------------------------------------

def _new_collection(name, parent):
    coll = bpy.data.collections.new(name)
    parent.children.link(coll)
    if coll.name != name:  # a stray datablock held the name: take it over
        other = bpy.data.collections.get(name)
        if other is not None and other is not coll:
            other.name = name + ".old"
        coll.name = name
    return coll


def _remove_previous_import():
    """A second import replaces the first: drop what an earlier import created."""
    for obj in list(bpy.data.objects):
        if P_KIND in obj.keys():
            data = obj.data
            bpy.data.objects.remove(obj, do_unlink=True)
            if data is not None and data.users == 0 and isinstance(data, bpy.types.LightProbe):
                bpy.data.lightprobes.remove(data)
    root = bpy.data.collections.get(ROOT_COLLECTION)
    if root is not None:
        stack = [root]
        todo = []
        while stack:
            c = stack.pop()
            todo.append(c)
            stack.extend(c.children)
        for c in todo:
            if len(c.all_objects) == 0:
                bpy.data.collections.remove(c)


def import_probes(path, glyphs=False, context=None):
    """Create the probes, candidates (and with glyphs the influence and projection boxes) in the current scene."""
    data = load_probes(path)
    context = context or bpy.context
    scene = context.scene
    spacing = data["spacing"]
    _remove_previous_import()

    root = _new_collection(ROOT_COLLECTION, scene.collection)
    colls = {}

    def cluster_collection(cluster, source):
        key = "existing" if (source == "existing" or cluster < 0) else "cluster_%d" % cluster
        if key not in colls:
            colls[key] = _new_collection(key, root)
        return colls[key]

    ptype = reflection_probe_type()
    originals = []
    for p in sorted(data["probes"], key=lambda q: q["id"]):
        name = "probe_%03d" % p["id"]
        lp = bpy.data.lightprobes.new(name, ptype)
        half = parallax_half_extents(p, spacing)
        radius = influence_radius(p, spacing, half)
        _set_enum(lp, "influence_type", "ELIPSOID")
        _set(lp, "influence_distance", radius)
        # The projection box as EEVEE's custom parallax: a unit box scaled by the object.
        _set(lp, "use_custom_parallax", True)
        _set_enum(lp, "parallax_type", "BOX")
        _set(lp, "parallax_distance", 1.0)
        _set(lp, "clip_start", min(0.05, 0.1 * spacing))
        _set(lp, "clip_end", max(40.0, 4.0 * radius * max(half)))
        _set(lp, "show_influence", True)
        _set(lp, "show_parallax", True)
        obj = bpy.data.objects.new(name, lp)
        obj.location = to_blender(p["position"])
        obj.scale = (half[0], half[2], half[1])  # probeplace (x, y, z) extents -> Blender (x, z, y)
        obj[P_KIND] = "probe"
        obj[P_ID] = p["id"]
        obj[P_SOURCE] = p["source"]
        obj[P_REPR] = p["representative"]
        obj[P_CLUSTER] = p["cluster"]
        obj[P_POS] = list(p["position"])
        if p["influence_min"] is not None:
            obj[P_INFL_MIN] = list(p["influence_min"])
            obj[P_INFL_MAX] = list(p["influence_max"])
        if p["projection_min"] is not None:
            obj[P_PROJ_MIN] = list(p["projection_min"])
            obj[P_PROJ_MAX] = list(p["projection_max"])
        obj[P_LOCK] = False
        cluster_collection(p["cluster"], p["source"]).objects.link(obj)
        originals.append({"id": p["id"], "position": p["position"], "name": obj.name})

    if data["candidates"]:
        cand_coll = _new_collection("candidates", root)
        for c in data["candidates"]:
            obj = bpy.data.objects.new("candidate_%d" % c["grid_index"], None)
            obj.empty_display_type = "PLAIN_AXES"
            obj.empty_display_size = 0.15 * spacing
            obj.location = to_blender(c["position"])
            obj[P_KIND] = "candidate"
            obj[P_GRID_INDEX] = c["grid_index"]
            obj[P_CLUSTER] = c["cluster"]
            cand_coll.objects.link(obj)

    if glyphs:
        # The glyphs probes.json has the data for: each probe's influence and projection boxes, as
        # wire cubes (the projection box exactly, where the parallax volume can only be centred).
        for kind, key in (("influence", "influence"), ("projection", "projection")):
            coll = _new_collection(kind, root)
            for p in data["probes"]:
                lo, hi = p[key + "_min"], p[key + "_max"]
                if lo is None:
                    continue
                bmin = to_blender(lo)
                bmax = to_blender(hi)
                a = [min(u, v) for u, v in zip(bmin, bmax)]
                b = [max(u, v) for u, v in zip(bmin, bmax)]
                obj = bpy.data.objects.new("%s_%03d" % (kind, p["id"]), None)
                obj.empty_display_type = "CUBE"
                obj.empty_display_size = 1.0
                obj.location = [(u + v) * 0.5 for u, v in zip(a, b)]
                obj.scale = [max((v - u) * 0.5, 1e-4) for u, v in zip(a, b)]
                obj[P_KIND] = kind
                obj[P_ID] = p["id"]
                obj.hide_select = True
                coll.objects.link(obj)

    scene[S_SCENE] = data["scene"]
    scene[S_SPACING] = spacing
    scene[S_ORIGINALS] = json.dumps(originals)
    scene[S_SOURCE_FILE] = os.path.abspath(path)
    return data


# --- export ----------------------------------------------------------------

def _truthy(v):
    try:
        return bool(v)
    except (TypeError, ValueError):
        return False


def compute_edits(scene):
    """Compare the scene's probes with what was imported; return the edits document."""
    if S_ORIGINALS not in scene.keys():
        raise ProbeplaceError("scene '%s' holds no probeplace import (custom property %s): "
                              "import a probes.json first" % (scene.name, S_ORIGINALS))
    try:
        originals = json.loads(scene[S_ORIGINALS])
    except (TypeError, ValueError):
        raise ProbeplaceError("scene '%s': custom property %s is not valid JSON" % (scene.name, S_ORIGINALS))
    orig_by_id = {int(o["id"]): o for o in originals}

    probes = [o for o in scene.objects if is_reflection_probe(o)]
    # Objects that claim an original id; a duplicate (Shift+D copies custom
    # properties) is an add, the copy nearest the original position is the original.
    claims = {}
    added = []
    for obj in probes:
        pid = obj.get(P_ID)
        if isinstance(pid, int) and pid in orig_by_id and obj.get(P_KIND) == "probe":
            claims.setdefault(pid, []).append(obj)
        else:
            added.append(obj)

    deletes, moves, adds, locks = [], [], [], []
    for pid in sorted(orig_by_id):
        orig = orig_by_id[pid]["position"]
        objs = claims.get(pid, [])
        if not objs:
            deletes.append({"op": "delete", "position": _rounded(orig)})
            continue

        def dist(o):
            q = to_probeplace(o.matrix_world.translation)
            return math.sqrt(sum((a - b) ** 2 for a, b in zip(q, orig)))

        objs.sort(key=lambda o: (dist(o), o.name))
        keep = objs[0]
        added.extend(objs[1:])
        now = to_probeplace(keep.matrix_world.translation)
        pos = _rounded(orig)
        if dist(keep) > MOVE_TOLERANCE:
            pos = _rounded(now)
            moves.append({"op": "move", "from": _rounded(orig), "to": pos})
        if _truthy(keep.get(P_LOCK, False)):
            locks.append({"op": "lock", "position": pos})

    for obj in sorted(added, key=lambda o: o.name):
        pos = _rounded(to_probeplace(obj.matrix_world.translation))
        adds.append({"op": "add", "position": pos})
        if _truthy(obj.get(P_LOCK, False)):
            locks.append({"op": "lock", "position": pos})

    return {"version": EDITS_VERSION, "scene": str(scene.get(S_SCENE, "")),
            "edits": deletes + moves + adds + locks}


def write_json_atomic(path, doc):
    path = os.path.abspath(path)
    tmp = path + ".tmp%d" % os.getpid()
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(format_edits(doc))
    os.replace(tmp, path)


def format_edits(doc):
    """One edit per line: small diffs, easy to read."""
    lines = ['{"version": %d, "scene": %s, "edits": [' % (doc["version"], json.dumps(doc["scene"]))]
    edits = doc["edits"]
    for k, e in enumerate(edits):
        lines.append("  " + json.dumps(e) + ("," if k + 1 < len(edits) else ""))
    lines.append("]}")
    return "\n".join(lines) + "\n"


def export_edits(path, context=None):
    context = context or bpy.context
    try:
        context.view_layer.update()  # matrix_world of objects moved by a script since the last update
    except (AttributeError, RuntimeError):
        pass
    doc = compute_edits(context.scene)
    write_json_atomic(path, doc)
    return doc


# --- add-on: operators and menus -------------------------------------------

from bpy.props import BoolProperty, StringProperty  # noqa: E402
from bpy_extras.io_utils import ExportHelper, ImportHelper  # noqa: E402


class PROBEPLACE_OT_import_probes(bpy.types.Operator, ImportHelper):
    """Import probeplace's probes.json as EEVEE reflection probes"""
    bl_idname = "import_scene.probeplace_probes"
    bl_label = "Import probeplace probes.json"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})
    glyphs: BoolProperty(name="Influence and projection boxes", default=False,
                         description="Also draw each probe's influence and projection boxes as wire cubes")

    def execute(self, context):
        try:
            data = import_probes(self.filepath, glyphs=self.glyphs, context=context)
        except ProbeplaceError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "probeplace: %d probes, %d candidates from %s"
                    % (len(data["probes"]), len(data["candidates"]), self.filepath))
        return {"FINISHED"}


class PROBEPLACE_OT_export_edits(bpy.types.Operator, ExportHelper):
    """Write the changes made to imported probeplace probes as an edits file"""
    bl_idname = "export_scene.probeplace_edits"
    bl_label = "Export probeplace edits"

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        try:
            doc = export_edits(self.filepath, context=context)
        except (ProbeplaceError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "probeplace: %d edits written to %s" % (len(doc["edits"]), self.filepath))
        return {"FINISHED"}


def _menu_import(self, context):
    self.layout.operator(PROBEPLACE_OT_import_probes.bl_idname, text="probeplace probes.json (.json)")


def _menu_export(self, context):
    self.layout.operator(PROBEPLACE_OT_export_edits.bl_idname, text="probeplace edits (.json)")


_classes = (PROBEPLACE_OT_import_probes, PROBEPLACE_OT_export_edits)


def register():
    for c in _classes:
        bpy.utils.register_class(c)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)
    bpy.types.TOPBAR_MT_file_export.append(_menu_export)


def unregister():
    bpy.types.TOPBAR_MT_file_export.remove(_menu_export)
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)


# --- command line ------------------------------------------------------------

USAGE = """usage:
  blender -b [level.blend] --python probeplace_blender.py -- --import probes.json --save out.blend [--glyphs]
  blender -b level.blend --python probeplace_blender.py -- --export-edits edits.json
  blender --python probeplace_blender.py            (registers the add-on in this session)"""


def main(argv):
    import argparse

    class Parser(argparse.ArgumentParser):
        def error(self, message):
            raise ProbeplaceError("usage: " + message + "\n" + USAGE)

    ap = Parser(prog="probeplace_blender.py", add_help=False)
    ap.add_argument("--import", dest="import_path")
    ap.add_argument("--save")
    ap.add_argument("--glyphs", action="store_true")
    ap.add_argument("--export-edits", dest="export_path")
    ap.add_argument("--help", "-h", action="store_true")
    args = ap.parse_args(argv)
    if args.help:
        print(USAGE)
        return 0
    if not args.import_path and not args.export_path:
        if bpy.app.background:
            raise ProbeplaceError("nothing to do: give --import or --export-edits\n" + USAGE)
        register()
        return None  # interactive session: stay open with the add-on registered
    if args.import_path:
        if bpy.app.background and not args.save:
            raise ProbeplaceError("--import needs --save FILE.blend in background mode")
        data = import_probes(args.import_path, glyphs=args.glyphs)
        print("probeplace: imported %d probes and %d candidates from %s"
              % (len(data["probes"]), len(data["candidates"]), args.import_path))
        if args.save:
            bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save))
    if args.export_path:
        doc = export_edits(args.export_path)
        print("probeplace: wrote %d edits to %s" % (len(doc["edits"]), args.export_path))
    return 0


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        code = main(argv)
    except ProbeplaceError as e:
        print("probeplace_blender: error: %s" % e, file=sys.stderr)
        sys.exit(2)
    except Exception as e:  # noqa: BLE001 - Blender would otherwise exit 0 after a traceback
        import traceback
        traceback.print_exc()
        print("probeplace_blender: error: %s" % e, file=sys.stderr)
        sys.exit(1)
    if code is not None and bpy.app.background:
        sys.exit(code)
