#include "core/atomic_file.hpp"

#include <atomic>
#include <fstream>
#include <stdexcept>
#include <unistd.h>

namespace pp {

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
    if (target_.has_parent_path()) std::filesystem::create_directories(target_.parent_path());
    temp_ = target_;
    // Keep the extension last: OpenImageIO picks the format from it.
    // Process id and a counter: threads of one process may write beside each other (the baked
    // probes are written on all cores), even to the same target.
    static std::atomic<unsigned> counter{0};
    temp_.replace_filename("." + target_.stem().string() + ".tmp" + std::to_string(::getpid()) + "-" +
                           std::to_string(counter++) + target_.extension().string());
}

AtomicFile::~AtomicFile() {
    if (!committed_) {
        std::error_code ec;
        std::filesystem::remove(temp_, ec);
    }
}

void AtomicFile::commit() {
    std::filesystem::rename(temp_, target_);
    committed_ = true;
}

void writeFileAtomic(const std::filesystem::path& file, const std::string& text) {
    AtomicFile out(file);
    {
        std::ofstream f(out.temporary(), std::ios::binary);
        f << text;
        if (!f) throw std::runtime_error(file.string() + ": cannot write");
    }
    out.commit();
}

void copyFileAtomic(const std::filesystem::path& from, const std::filesystem::path& to) {
    AtomicFile out(to);
    std::error_code ec;
    std::filesystem::copy_file(from, out.temporary(), std::filesystem::copy_options::overwrite_existing, ec);
    if (ec) throw std::runtime_error(to.string() + ": cannot copy " + from.string() + ": " + ec.message());
    out.commit();
}

} // namespace pp
