// One function per subcommand; each lives in its own host/cli/cmd_<name>.cpp,
// adds its options (the shared groups of cli/options.hpp and its own) to the app
// and runs when chosen: parse, call, print. main() only parses, dispatches and
// maps exceptions to exit codes.
#pragma once
#include <CLI/CLI.hpp>
#include <string>

namespace pp::cli {

void addDevicesCommand(CLI::App& app);
void addFeaturesCommand(CLI::App& app);
void addDistanceCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addGenerateCommand(CLI::App& app);
void addPlaceCommand(CLI::App& app);
void addRenderCacheCommand(CLI::App& app);
void addEvaluateCommand(CLI::App&);
void addBenchCommand(CLI::App&);
void addExportCommand(CLI::App&);
void addPreviewCommand(CLI::App&);

} // namespace pp::cli
