// probeplace: parse the command line, run one subcommand, map exceptions to
// the exit codes (0 done, 2 bad input, 3 device, 1 other; docs/design.md).
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "cli/commands.hpp"
#include "core/errors.hpp"

int main(int argc, char** argv) {
    CLI::App app{"probeplace: proposes where a level needs reflection probes, and shows why"};
    app.require_subcommand(1);
    app.set_version_flag("--version", PROBEPLACE_VERSION);
    pp::cli::addPlaceCommand(app);
    pp::cli::addRenderCacheCommand(app);
    pp::cli::addEvaluateCommand(app);
    pp::cli::addBenchCommand(app);
    pp::cli::addRenderCommand(app);
    pp::cli::addDevicesCommand(app);
    pp::cli::addFeaturesCommand(app);
    pp::cli::addDistanceCommand(app);
    pp::cli::addGenerateCommand(app);
    pp::cli::addExportCommand(app);
    pp::cli::addPreviewCommand(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return 2;
    } catch (const pp::InputError& e) {
        std::fprintf(stderr, "probeplace: error: %s\n", e.what());
        return 2;
    } catch (const pp::DeviceError& e) {
        std::fprintf(stderr, "probeplace: device error: %s\n", e.what());
        return 3;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "probeplace: internal error: %s\n", e.what());
        return 1;
    }
    return 0;
}
