// Runs the probeplace binary as a user would and captures what it says.
#pragma once
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/wait.h>

namespace pp::test {

struct CliResult {
    int exitCode = -1;
    std::string output; ///< stdout and stderr together
};

/// args are appended to the binary, shell-quoted by the caller; env prefixes the command.
inline CliResult runCli(const std::string& args, const std::string& env = "") {
    const std::string cmd = env + " '" PROBEPLACE_BINARY "' " + args + " 2>&1";
    CliResult r;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return r;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
    const int status = pclose(p);
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

} // namespace pp::test
