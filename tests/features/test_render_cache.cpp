// render-cache: shards from --shard and from the schedulers' environments, a real mpirun over
// two processes, a shard killed half-way and re-run, and place naming the shards it lacks.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <regex>

#include <nlohmann/json.hpp>
#include <unistd.h>

#include "../cli/cli_run.hpp"
#include "../fixture.hpp"
#include "core/errors.hpp"
#include "features/render_cache.hpp"

using namespace pp;
namespace fs = std::filesystem;

namespace {

const std::string kScene = "'" PROBEPLACE_SOURCE_DIR "/scenes/two_rooms.json'";
const std::string kRender = " --resolution 32x16 --spp 2";

fs::path scratch(const std::string& name) {
    const fs::path dir =
        fs::temp_directory_path() / ("probeplace-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    return dir;
}

std::string renderCache(const fs::path& cache, const std::string& extra = "") {
    return "render-cache " + kScene + kRender + " --cache '" + cache.string() + "'" + extra;
}

// place's probes and candidates with the cache (or without one): what the shards must not change.
nlohmann::json placed(const fs::path& out, const std::string& cacheArgs, test::CliResult* result = nullptr) {
    const test::CliResult r = test::runCli("place " + kScene + kRender + " --bake-resolution 0x0 -o '" +
                                           out.string() + "' " + cacheArgs);
    if (result) *result = r;
    if (r.exitCode != 0) return {};
    const nlohmann::json j = nlohmann::json::parse(test::readText(out / "probes.json"));
    return {{"probes", j.at("probes")},
            {"candidates", j.at("candidates")},
            {"counts", j.at("counts").at("rendered")}};
}

void clearSchedulerEnvironment() {
    for (const char* v : {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_MIN",
                          "JOB_COMPLETION_INDEX", "OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"})
        ::unsetenv(v);
}

} // namespace

TEST_CASE("the shard comes from --shard, else from Slurm, Kubernetes or Open MPI", "[cache][shards]") {
    clearSchedulerEnvironment();
    ShardSpec s = shardFromEnvironment("1/4", std::nullopt);
    CHECK((s.index == 1 && s.count == 4 && s.source == "--shard"));
    CHECK_THROWS_AS(shardFromEnvironment("4/4", std::nullopt), InputError);
    CHECK_THROWS_WITH(shardFromEnvironment("a/4", std::nullopt), Catch::Contains("expected I/N"));
    CHECK_THROWS_WITH(shardFromEnvironment("", std::nullopt), Catch::Contains("SLURM_ARRAY_TASK_ID"));

    ::setenv("SLURM_ARRAY_TASK_ID", "5", 1);
    ::setenv("SLURM_ARRAY_TASK_COUNT", "8", 1);
    ::setenv("SLURM_ARRAY_TASK_MIN", "1", 1); // sbatch --array=1-8
    s = shardFromEnvironment("", std::nullopt);
    CHECK((s.index == 4 && s.count == 8 && s.source == "SLURM_ARRAY_TASK_ID"));
    CHECK(shardFromEnvironment("0/2", std::nullopt).source == "--shard"); // the option wins
    ::setenv("SLURM_ARRAY_TASK_COUNT", "x", 1);
    CHECK_THROWS_WITH(shardFromEnvironment("", std::nullopt), Catch::Contains("SLURM_ARRAY_TASK_COUNT"));
    clearSchedulerEnvironment();

    ::setenv("JOB_COMPLETION_INDEX", "2", 1);
    CHECK_THROWS_WITH(shardFromEnvironment("", std::nullopt), Catch::Contains("--shard-count"));
    s = shardFromEnvironment("", size_t(3));
    CHECK((s.index == 2 && s.count == 3 && s.source == "JOB_COMPLETION_INDEX"));
    CHECK_THROWS_AS(shardFromEnvironment("", size_t(2)), InputError);
    clearSchedulerEnvironment();

    ::setenv("OMPI_COMM_WORLD_RANK", "1", 1);
    ::setenv("OMPI_COMM_WORLD_SIZE", "2", 1);
    s = shardFromEnvironment("", std::nullopt);
    CHECK((s.index == 1 && s.count == 2 && s.source == "OMPI_COMM_WORLD_RANK"));
    clearSchedulerEnvironment();

    // From the command line: no shard at all, or one past the count, exits 2 before any work.
    const fs::path dir = scratch("noshard");
    for (const char* bad : {"", " --shard 2/2", " --shard 1/2 --shard-count 3"}) {
        const test::CliResult r = test::runCli(renderCache(dir, bad));
        INFO(bad << ": " << r.output);
        CHECK(r.exitCode == 2);
        CHECK(r.output.find("expected") != std::string::npos);
    }
    CHECK_FALSE(fs::exists(dir));
}

TEST_CASE("mpirun -np 2 over render-cache gives place the single process's probes", "[cache][shards]") {
    if (test::runCommand("command -v mpirun").exitCode != 0) {
        WARN("skipped: no mpirun (scripts/setup installs openmpi-bin)");
        return;
    }
    const fs::path dir = scratch("mpirun");
    const nlohmann::json alone = placed(dir / "alone", "--no-cache");
    REQUIRE_FALSE(alone.is_null());
    // As root Open MPI needs both variables; --oversubscribe lets two ranks share fewer cores.
    const test::CliResult mpi = test::runCommand("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                                                 "mpirun -np 2 --oversubscribe '" PROBEPLACE_BINARY "' " +
                                                 renderCache(dir / "cache"));
    INFO(mpi.output);
    REQUIRE(mpi.exitCode == 0);
    CHECK(mpi.output.find("shard 0/2 (from OMPI_COMM_WORLD_RANK)") != std::string::npos);
    CHECK(mpi.output.find("shard 1/2 (from OMPI_COMM_WORLD_RANK)") != std::string::npos);
    test::CliResult r;
    const nlohmann::json sharded = placed(dir / "sharded", "--cache '" + (dir / "cache").string() + "'", &r);
    INFO(r.output);
    REQUIRE_FALSE(sharded.is_null());
    CHECK(sharded.at("counts") == 0); // rendered nothing
    CHECK(sharded.at("probes") == alone.at("probes"));
    CHECK(sharded.at("candidates") == alone.at("candidates"));
    fs::remove_all(dir);
}

TEST_CASE("a shard killed half-way is named by place, and its re-run completes the cache",
          "[cache][shards]") {
    const fs::path dir = scratch("killed"), cache = dir / "cache";
    // Two shards at once; shard 1 is killed (SIGKILL) after writing two of its files.
    const test::CliResult both = test::runCommand(
        "(PROBEPLACE_TEST_KILL_AFTER_FILES=2 '" PROBEPLACE_BINARY "' " + renderCache(cache, " --shard 1/2") +
        "; echo \"shard1=$?\") 2>&1 & '" PROBEPLACE_BINARY "' " + renderCache(cache, " --shard 0/2") +
        "; wait");
    INFO(both.output);
    REQUIRE(both.exitCode == 0);
    CHECK(both.output.find("shard1=137") != std::string::npos); // 128 + SIGKILL

    test::CliResult r;
    CHECK(placed(dir / "early", "--cache '" + cache.string() + "'", &r).is_null());
    CHECK(r.exitCode == 2);
    CHECK(r.output.find("shard(s) 1/2") != std::string::npos);
    CHECK(r.output.find("0/2") == std::string::npos);

    // An orphan temporary of a killed writer, old enough to be one, is removed by the re-run.
    const fs::path folder = fs::directory_iterator(cache)->path();
    const fs::path orphan = folder / ".shard-00000700-00000720.tmp999999-0.bin";
    test::runCommand("echo partial > '" + orphan.string() + "'");
    fs::last_write_time(orphan, fs::file_time_type::clock::now() - std::chrono::hours(2));
    const test::CliResult again = test::runCli(renderCache(cache, " --shard 1/2"));
    INFO(again.output);
    REQUIRE(again.exitCode == 0);
    std::smatch m;
    REQUIRE(std::regex_search(again.output, m, std::regex(R"(of (\d+), (\d+) rendered)")));
    const size_t valid = std::stoul(m[1]), rendered = std::stoul(m[2]);
    CHECK(rendered > 0);
    CHECK(rendered < valid / 2); // the two files the killed run wrote are kept
    CHECK_FALSE(fs::exists(orphan));
    // Idempotent: once more renders nothing.
    CHECK(test::runCli(renderCache(cache, " --shard 1/2")).output.find("(already complete)") !=
          std::string::npos);
    // Another shard count in the same folder is refused, naming plan.bin.
    const test::CliResult other = test::runCli(renderCache(cache, " --shard 0/3"));
    CHECK(other.exitCode == 2);
    CHECK(other.output.find("plan.bin") != std::string::npos);

    const nlohmann::json sharded = placed(dir / "sharded", "--cache '" + cache.string() + "'", &r);
    INFO(r.output);
    REQUIRE_FALSE(sharded.is_null());
    CHECK(sharded.at("counts") == 0);
    const nlohmann::json alone = placed(dir / "alone", "--no-cache");
    CHECK(sharded.at("probes") == alone.at("probes"));
    CHECK(sharded.at("candidates") == alone.at("candidates"));
    fs::remove_all(dir);
}
