// The output folder as one set (host/output/output_set.hpp): the scene name cannot leave out/,
// a re-run replaces the whole set (no stale probe images), a killed run leaves the old set and
// its staging folder is removed by the next run, and a folder that is not ours is refused.
#include <catch2/catch.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#include "../cli/cli_run.hpp"
#include "../fixture.hpp"
#include "core/errors.hpp"
#include "output/output_set.hpp"

namespace fs = std::filesystem;
using namespace pp;

namespace {

struct TempDir : pp::test::TempDir {
    TempDir() : pp::test::TempDir("pp_output_set_") {}
};

void touch(const fs::path& p, const std::string& text = "x") {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
}

size_t entries(const fs::path& dir) {
    size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir))
        ++n;
    return n;
}

} // namespace

TEST_CASE("a scene name becomes one safe folder name", "[output]") {
    const std::vector<std::string> names{"../../../x",
                                         "/abs/path",
                                         "..",
                                         ".",
                                         "a/b\\c",
                                         "",
                                         "....",
                                         ".hidden",
                                         std::string(300, 'n'),
                                         std::string("nul\0byte", 8),
                                         "caf\xc3\xa9"};
    for (const std::string& name : names) {
        const std::string f = safeFolderName(name);
        INFO("name '" << name << "' -> '" << f << "'");
        CHECK(!f.empty());
        CHECK(f.size() <= 100);
        CHECK(f.find('/') == std::string::npos);
        CHECK(f.find('\\') == std::string::npos);
        CHECK(f[0] != '.');
        CHECK(fs::path("out") / f == (fs::path("out") / f).lexically_normal());
        CHECK((fs::path("out") / f).parent_path() == "out");
    }
    CHECK(safeFolderName("two_rooms") == "two_rooms");
    CHECK(safeFolderName("station-2.1") == "station-2.1");
}

TEST_CASE("an output set replaces the old one whole, and a set never committed leaves nothing", "[output]") {
    TempDir t;
    const fs::path target = t.path / "out" / "level";
    {
        OutputSet first(target);
        touch(first.staging() / "probes.json", "first");
        for (int k = 0; k < 27; ++k)
            touch(first.staging() / "probes" / (std::to_string(k) + ".exr"));
        first.commit();
    }
    REQUIRE(fs::is_regular_file(target / "probes.json"));
    CHECK(entries(target / "probes") == 27);
    {
        // A run that fails (throws) before commit: the old set stays, the staging folder goes.
        OutputSet failed(target);
        touch(failed.staging() / "probes.json", "failed");
    }
    CHECK(pp::test::readText(target / "probes.json") == "first");
    CHECK(entries(target.parent_path()) == 1);
    {
        OutputSet second(target);
        touch(second.staging() / "probes.json", "second");
        for (int k = 0; k < 2; ++k)
            touch(second.staging() / "probes" / (std::to_string(k) + ".exr"));
        second.commit();
    }
    CHECK(pp::test::readText(target / "probes.json") == "second");
    CHECK(entries(target / "probes") == 2); // no stale images of the 27-probe run
    CHECK(entries(target.parent_path()) == 1);
}

TEST_CASE("a killed run leaves the old set, and the next run removes its staging folder", "[output]") {
    TempDir t;
    const fs::path target = t.path / "level";
    {
        OutputSet first(target);
        touch(first.staging() / "probes.json", "old");
        first.commit();
    }
    // A child process stages a new set and is killed before it commits.
    const pid_t child = ::fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        OutputSet s(target);
        touch(s.staging() / "probes.json", "half");
        ::kill(::getpid(), SIGKILL);
        ::_exit(0);
    }
    int status = 0;
    ::waitpid(child, &status, 0);
    REQUIRE(WIFSIGNALED(status));
    CHECK(pp::test::readText(target / "probes.json") == "old");
    CHECK(entries(t.path) == 2); // the set and the orphan staging folder
    {
        OutputSet next(target);
        CHECK(entries(t.path) == 2); // the set and this run's own staging folder
    }
    CHECK(entries(t.path) == 1);
}

TEST_CASE("an output folder that cannot be ours is refused before any work", "[output]") {
    TempDir t;
    touch(t.path / "file.txt");
    CHECK_THROWS_AS(OutputSet(t.path / "file.txt"), InputError);
    fs::create_symlink(t.path / "nowhere", t.path / "dangling");
    CHECK_THROWS_AS(OutputSet(t.path / "dangling"), InputError);
    touch(t.path / "home" / "notes.txt");
    CHECK_THROWS_WITH(OutputSet(t.path / "home"), Catch::Contains("no probes.json"));
    CHECK_THROWS_AS(OutputSet("/proc/probeplace-test/out"), InputError);
    CHECK(pp::test::readText(t.path / "home" / "notes.txt") == "x");
    // A link to a folder: the set replaces the folder it names; the link stays a link.
    fs::create_directories(t.path / "real");
    fs::create_symlink(t.path / "real", t.path / "link");
    {
        OutputSet s(t.path / "link");
        touch(s.staging() / "probes.json", "via link");
        s.commit();
    }
    CHECK(fs::is_symlink(t.path / "link"));
    CHECK(pp::test::readText(t.path / "real" / "probes.json") == "via link");
}

TEST_CASE("place: a scene name cannot write outside out/", "[output][cli]") {
    TempDir t;
    std::ofstream(t.path / "escape.json") << R"({"name": "../../../escaped",
      "shapes": [{"type": "room", "min": [0, 0, 0], "max": [2, 2, 2]}],
      "lights": [{"type": "point", "position": [1, 1.5, 1]}],
      "grid": {"min": [0.5, 0.5, 0.5], "max": [1.5, 1.5, 1.5], "spacing": 1},
      "render": {"resolution": [8, 4], "spp": 1, "bounces": 0}})";
    fs::create_directories(t.path / "a" / "b" / "c");
    const auto r = pp::test::runCommand("cd '" + (t.path / "a" / "b" / "c").string() +
                                        "' && PROBEPLACE_DEVICE=reference '" PROBEPLACE_BINARY
                                        "' place ../../../escape.json --no-cache --bake-resolution 0x0");
    INFO(r.output);
    REQUIRE(r.exitCode == 0);
    const fs::path out = t.path / "a" / "b" / "c" / "out";
    REQUIRE(fs::is_directory(out));
    REQUIRE(entries(out) == 1);
    const fs::path set = fs::directory_iterator(out)->path();
    CHECK(fs::is_regular_file(set / "probes.json"));
    CHECK(!fs::exists(t.path / "escaped"));
    CHECK(entries(t.path) == 2); // escape.json and a/
}
