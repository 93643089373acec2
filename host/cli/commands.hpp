// One function per subcommand of DESIGN.md §9; each lives in its own
// host/cli/cmd_<name>.cpp, adds its options to the app and runs when chosen.
// main() only parses, dispatches and maps exceptions to exit codes.
#pragma once
#include <CLI/CLI.hpp>
#include <string>

namespace pp::cli {

/// Options every subcommand that touches the device accepts.
struct DeviceOption {
    std::string device; ///< --device, else PROBEPLACE_DEVICE, else "cpu"-or-first
    void add(CLI::App& app);
    std::string selector() const; ///< the option, else the environment, else ""
};

void addDevicesCommand(CLI::App& app);
void addFeaturesCommand(CLI::App& app);
void addDistanceCommand(CLI::App& app);
void addRenderCommand(CLI::App& app);
void addGenerateCommand(CLI::App& app);
void addPlaceCommand(CLI::App& app);
void addEvaluateCommand(CLI::App&);
void addBenchCommand(CLI::App&);
void addExportCommand(CLI::App&);

} // namespace pp::cli
