// See data_dir.hpp.
#include "core/data_dir.hpp"

#include <cstdlib>
#include <system_error>

namespace pp {

std::filesystem::path executableDir() {
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::filesystem::path(".") : exe.parent_path();
}

std::filesystem::path dataDir() {
    if (const char* d = std::getenv("PROBEPLACE_DATA_DIR"); d && *d) return d;
    const std::filesystem::path exe = executableDir();
    const std::filesystem::path installed = exe.parent_path() / "share" / "probeplace";
    std::error_code ec;
    if (std::filesystem::is_directory(installed / "scenes", ec)) return installed;
    return exe / "share" / "probeplace";
}

std::filesystem::path shippedScenesDir() {
    return dataDir() / "scenes";
}

} // namespace pp
