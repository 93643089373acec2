#include "output/output_set.hpp"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <system_error>
#include <unistd.h>

#include "core/errors.hpp"

namespace pp {

namespace fs = std::filesystem;

namespace {

/// ".station.probeplace-" + kind: the names of target's staging folder ("tmp-") and of an
/// old set moved aside ("old-"), each followed by the process id.
std::string siblingPrefix(const fs::path& target, const char* kind) {
    std::string s = ".";
    s += target.filename().string();
    s += ".probeplace-";
    s += kind;
    return s;
}

/// Removes staging folders (and old sets moved aside) beside target left by runs that were killed: their
/// process id no longer names a live process. A live one may be another run writing right now.
void removeOrphans(const fs::path& target) {
    const std::string prefix = siblingPrefix(target, "");
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(target.has_parent_path() ? target.parent_path() : ".", ec)) {
        const std::string name = e.path().filename().string();
        if (name.rfind(prefix, 0) != 0) continue;
        const std::string kind = name.substr(prefix.size(), 4);
        if (kind != "tmp-" && kind != "old-") continue;
        const std::string pid = name.substr(prefix.size() + 4);
        if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos || pid.size() > 9)
            continue;
        const pid_t p = pid_t(std::stol(pid));
        if (p == ::getpid() || ::kill(p, 0) == 0 || errno != ESRCH) continue;
        std::error_code rm;
        fs::remove_all(e.path(), rm);
        if (!rm)
            std::fprintf(stderr, "probeplace: removed %s (left by a run that was killed)\n",
                         e.path().c_str());
    }
}

[[noreturn]] void refuse(const fs::path& target, const std::string& what) {
    throw InputError("-o " + target.string() + ": " + what +
                     "; expected a new folder, an empty one, or an earlier output of probeplace place");
}

} // namespace

std::string safeFolderName(const std::string& name) {
    std::string out;
    for (unsigned char ch : name) {
        if (out.size() >= 100) break;
        const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                        ch == '-' || ch == '_' || ch == '.';
        out += ok ? char(ch) : '_';
    }
    const size_t first = out.find_first_not_of('.');
    out = first == std::string::npos ? "" : out.substr(first);
    return out.empty() ? "scene" : out;
}

OutputSet::OutputSet(fs::path target) {
    std::error_code ec;
    if (target.empty()) refuse(target, "empty path");
    target = target.lexically_normal();
    if (target.filename().empty()) target = target.parent_path(); // "out/x/" names out/x
    if (target.filename() == "." || target.filename() == "..")
        target = fs::absolute(target, ec).lexically_normal();
    // Step 1: what is there now. A link to a folder is followed (the set replaces the folder it
    // names, not the link); a dangling one is refused.
    const fs::file_status link = fs::symlink_status(target, ec);
    if (fs::is_symlink(link)) {
        const fs::path real = fs::canonical(target, ec);
        if (ec) refuse(target, "is a link to nothing (" + fs::read_symlink(target, ec).string() + ")");
        target = real;
    }
    const fs::file_status st = fs::status(target, ec);
    if (fs::exists(st)) {
        if (!fs::is_directory(st)) refuse(target, "exists and is not a folder");
        const bool empty = fs::is_empty(target, ec);
        if (ec) refuse(target, std::string("cannot be read (") + ec.message() + ")");
        if (!empty && !fs::is_regular_file(target / "probes.json", ec))
            refuse(target, "holds files but no probes.json (it would be replaced whole)");
    }
    target_ = target;

    // Step 2: the staging folder, made now so that a parent where nothing can be written fails
    // before any work rather than after the whole computation.
    const fs::path parent = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
    fs::create_directories(parent, ec);
    if (ec || !fs::is_directory(parent))
        refuse(target_, "its parent folder cannot be made (" + (ec ? ec.message() : "not a folder") + ")");
    removeOrphans(target_);
    staging_ = parent / (siblingPrefix(target_, "tmp-") + std::to_string(::getpid()));
    fs::remove_all(staging_, ec);
    if (!fs::create_directory(staging_, ec) || ec)
        refuse(target_, "no folder can be made beside it (" + ec.message() + ")");
    if (::access(staging_.c_str(), W_OK) != 0) {
        fs::remove_all(staging_, ec);
        refuse(target_, std::string("its parent is not writable (") + std::strerror(errno) + ")");
    }
}

OutputSet::~OutputSet() {
    if (committed_) return;
    std::error_code ec;
    fs::remove_all(staging_, ec);
}

void OutputSet::commit() {
    std::error_code ec;
    // The target may have appeared or changed since the check (another run): checked again.
    if (fs::exists(fs::symlink_status(target_, ec))) {
        if (!fs::is_directory(fs::symlink_status(target_, ec)))
            throw InputError("-o " + target_.string() +
                             ": is no longer a folder; the new set is not written");
        // One atomic swap: at every instant the target is the old set or the new one.
        if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
            committed_ = true;
            fs::remove_all(staging_, ec); // now the old set
            return;
        }
        // File systems without RENAME_EXCHANGE: move the old set aside first (a kill between the
        // two renames leaves the new set in staging and the old beside it, never a mixture).
        const fs::path old =
            staging_.parent_path() / (siblingPrefix(target_, "old-") + std::to_string(::getpid()));
        fs::remove_all(old, ec);
        fs::rename(target_, old);
        fs::rename(staging_, target_);
        committed_ = true;
        fs::remove_all(old, ec);
        return;
    }
    fs::rename(staging_, target_);
    committed_ = true;
}

} // namespace pp
