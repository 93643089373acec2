// Exception types that main() maps to the exit codes of docs/design.md#command-line-and-exit-codes.
#pragma once
#include <stdexcept>
#include <string>

namespace pp {

/// Bad input or usage: a scene, image, option or file that is not as expected. Exit code 2.
/// The message names the file, the field and what was expected.
struct InputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

/// No usable OpenCL device, or a kernel that does not build (with its build log). Exit code 3.
struct DeviceError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

} // namespace pp
