// tools/blender/probeplace_blender.py end to end through a headless Blender:
// import a small probes.json, check what was made, edit it as an artist would
// (move one probe, delete one, add one, lock one), export the edits and check
// them in probeplace's frame. Skips when no `blender` is on PATH.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "../cli/cli_run.hpp"
#include <nlohmann/json.hpp>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string quoted(const fs::path& p) {
    return "'" + p.string() + "'";
}

bool near3(const json& v, double x, double y, double z) {
    return v.is_array() && v.size() == 3 && std::abs(v[0].get<double>() - x) < 1e-4 &&
           std::abs(v[1].get<double>() - y) < 1e-4 && std::abs(v[2].get<double>() - z) < 1e-4;
}

// Two probes in two clusters and one existing probe, three candidates; probeplace frame (+Y up).
const char* kProbes = R"({
  "scene": {"name": "tiny", "hash": "0"},
  "grid": {"min": [0, 0, 0], "spacing": 0.5, "dims": [8, 4, 8]},
  "probes": [
    {"id": 0, "position": [1.0, 0.5, 2.0], "source": "auto", "representative": "medoid", "cluster": 0,
     "members": [10, 11], "basin_size": 20, "influence": {"min": [0, 0, 0], "max": [2, 1, 4]},
     "projection": {"min": [-1, 0, 0], "max": [2, 3, 4]}},
    {"id": 1, "position": [3.0, 1.5, -1.0], "source": "auto", "representative": "lloyd", "cluster": 1,
     "members": [20], "basin_size": 12, "influence": {"min": [2, 0, -2], "max": [4, 2, 0]}},
    {"id": 2, "position": [5.0, 1.0, 1.0], "source": "existing", "representative": "existing", "cluster": -1,
     "members": [], "basin_size": 5, "influence": {"min": [5, 1, 1], "max": [5, 1, 1]}}
  ],
  "candidates": [
    {"grid_index": 10, "position": [1.0, 0.5, 2.0], "particles": 4, "cluster": 0},
    {"grid_index": 11, "position": [1.5, 0.5, 2.0], "particles": 3, "cluster": 0},
    {"grid_index": 20, "position": [3.0, 1.5, -1.0], "particles": 5, "cluster": 1}
  ]
})";

// Runs inside Blender on the imported file: checks it, then edits and saves it.
// Any failed check raises, and --python-exit-code turns that into exit 3.
const char* kEditScript = R"PY(
import bpy
def near(a, b): return all(abs(x - y) < 1e-4 for x, y in zip(a, b))
probes = {o.name: o for o in bpy.context.scene.objects if o.type == 'LIGHT_PROBE'}
assert sorted(probes) == ['probe_000', 'probe_001', 'probe_002'], sorted(probes)
# probeplace (x, y, z) -> Blender (x, -z, y)
assert near(probes['probe_000'].location, (1.0, -2.0, 0.5)), tuple(probes['probe_000'].location)
assert near(probes['probe_001'].location, (3.0, 1.0, 1.5)), tuple(probes['probe_001'].location)
assert near(probes['probe_002'].location, (5.0, -1.0, 1.0)), tuple(probes['probe_002'].location)
assert probes['probe_001']['probeplace_id'] == 1 and probes['probe_001']['probeplace_cluster'] == 1
assert probes['probe_002']['probeplace_source'] == 'existing'
assert probes['probe_000'].data.influence_distance >= 0.5 - 1e-6
# The projection box (probe 1 has none: its influence box) as the custom parallax box: a unit box
# scaled to reach the farther face on each axis, probeplace (x, y, z) extents -> Blender (x, z, y).
for name, scale, lo, hi in (('probe_000', (2, 2, 2.5), (-1, 0, 0), (2, 3, 4)),
                            ('probe_001', (1, 1, 1.5), (2, 0, -2), (4, 2, 0))):
    o = probes[name]
    assert o.data.use_custom_parallax and o.data.parallax_type == 'BOX', name
    assert abs(o.data.parallax_distance - 1) < 1e-6, o.data.parallax_distance
    assert near(o.scale, scale), (name, tuple(o.scale))
    assert near(o['probeplace_projection_min'], lo) and near(o['probeplace_projection_max'], hi), name
# --glyphs draws the exact box: centre (0.5, 1.5, 2) -> Blender (0.5, -2, 1.5), half sizes (1.5, 2, 1.5).
g = bpy.data.objects['projection_000']
assert near(g.location, (0.5, -2, 1.5)) and near(g.scale, (1.5, 2, 1.5)), (tuple(g.location), tuple(g.scale))
names = {c.name: c for c in bpy.data.collections}
for n in ('cluster_0', 'cluster_1', 'existing', 'candidates'):
    assert n in names, (n, sorted(names))
assert [o.name for o in names['cluster_0'].objects] == ['probe_000']
assert [o.name for o in names['existing'].objects] == ['probe_002']
cands = names['candidates'].objects
assert len(cands) == 3 and all(o.type == 'EMPTY' for o in cands), [(o.name, o.type) for o in cands]
# The artist's edits.
probes['probe_000'].location.x += 0.5
probes['probe_000'].location.z += 0.25
bpy.data.objects.remove(probes['probe_001'], do_unlink=True)
probes['probe_002']['probeplace_lock'] = True
items = [e.identifier for e in bpy.data.lightprobes.bl_rna.functions['new'].parameters['type'].enum_items]
kind = next(t for t in ('CUBE', 'CUBEMAP', 'SPHERE') if t in items)
obj = bpy.data.objects.new('my_probe', bpy.data.lightprobes.new('my_probe', kind))
obj.location = (2.0, -3.0, 1.0)
bpy.context.scene.collection.objects.link(obj)
bpy.ops.wm.save_mainfile()
)PY";

} // namespace

TEST_CASE("Blender add-on imports probes.json and exports the artist edits", "[tools]") {
    if (std::system("command -v blender > /dev/null 2>&1") != 0) {
        WARN("skipped: Blender is not installed");
        return;
    }
    const fs::path script = fs::path(PROBEPLACE_SOURCE_DIR) / "tools" / "blender" / "probeplace_blender.py";
    REQUIRE(fs::exists(script));
    const fs::path dir = fs::temp_directory_path() / ("pp_blender_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::ofstream(dir / "probes.json") << kProbes;
    std::ofstream(dir / "edit.py") << kEditScript;
    const std::string blender = "cd " + quoted(dir) + " && timeout 120 blender -b --factory-startup ";

    const pp::test::CliResult imp = pp::test::runCommand(
        blender + "--python " + quoted(script) + " -- --import " + quoted(dir / "probes.json") + " --save " +
        quoted(dir / "level.blend") + " --glyphs");
    INFO(imp.output);
    REQUIRE(imp.exitCode == 0);
    REQUIRE(fs::exists(dir / "level.blend"));

    const pp::test::CliResult edit = pp::test::runCommand(
        blender + quoted(dir / "level.blend") + " --python-exit-code 3 --python " + quoted(dir / "edit.py"));
    INFO(edit.output);
    REQUIRE(edit.exitCode == 0);

    const pp::test::CliResult exp =
        pp::test::runCommand(blender + quoted(dir / "level.blend") + " --python " + quoted(script) +
                             " -- --export-edits " + quoted(dir / "edits.json"));
    INFO(exp.output);
    REQUIRE(exp.exitCode == 0);

    const std::string text = pp::test::readText(dir / "edits.json");
    INFO(text);
    const json doc = json::parse(text);
    CHECK(doc.at("version") == 1);
    CHECK(doc.at("scene") == "tiny");
    const json& edits = doc.at("edits");
    REQUIRE(edits.size() == 4);
    int moves = 0, deletes = 0, adds = 0, locks = 0;
    for (const json& e : edits) {
        const std::string op = e.at("op");
        if (op == "move") {
            ++moves;
            CHECK(near3(e.at("from"), 1.0, 0.5, 2.0));
            // Blender (1.5, -2, 0.75) back to probeplace (x, z, -y).
            CHECK(near3(e.at("to"), 1.5, 0.75, 2.0));
        } else if (op == "delete") {
            ++deletes;
            CHECK(near3(e.at("position"), 3.0, 1.5, -1.0));
        } else if (op == "add") {
            ++adds;
            CHECK(near3(e.at("position"), 2.0, 1.0, 3.0));
        } else if (op == "lock") {
            ++locks;
            CHECK(near3(e.at("position"), 5.0, 1.0, 1.0));
        }
    }
    CHECK(moves == 1);
    CHECK(deletes == 1);
    CHECK(adds == 1);
    CHECK(locks == 1);

    // Bad input exits 2 and names the file and the field.
    std::ofstream(dir / "bad.json") << R"({"scene": {"name": "x"}, "grid": {"spacing": 0.5},
        "probes": [{"id": 0, "position": [1, 2]}]})";
    const pp::test::CliResult bad =
        pp::test::runCommand(blender + "--python " + quoted(script) + " -- --import " +
                             quoted(dir / "bad.json") + " --save " + quoted(dir / "bad.blend"));
    INFO(bad.output);
    CHECK(bad.exitCode == 2);
    CHECK(bad.output.find("probes[0].position") != std::string::npos);

    fs::remove_all(dir);
}
