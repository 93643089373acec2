// Runs the probeplace binary as a user would and captures what it says.
#pragma once
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <sys/wait.h>

namespace pp::test {

struct CliResult {
    int exitCode = -1;
    std::string output; ///< stdout and stderr together
};

/// Runs a shell command with stdout and stderr captured, so a passing run prints nothing.
inline CliResult runCommand(const std::string& command) {
    const std::string cmd = command + " 2>&1";
    CliResult r;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return r;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0)
        r.output.append(buf, n);
    const int status = pclose(p);
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

/// The probeplace binary with args (shell-quoted by the caller); env prefixes the command.
inline CliResult runCli(const std::string& args, const std::string& env = "") {
    return runCommand(env + " '" PROBEPLACE_BINARY "' " + args);
}

/// A whole file as text ("" when it cannot be read).
inline std::string readText(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
}

} // namespace pp::test
