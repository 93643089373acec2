cmake_minimum_required(VERSION 3.22)
project(probeplace VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# ccache, where installed, keeps rebuilds of unchanged files (other worktrees, CI's clean clone) cheap.
find_program(PP_CCACHE ccache)
if(PP_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${PP_CCACHE})
endif()

# ASan + UBSan for every target (scripts/test --sanitize builds build-sanitize/ with it).
option(PROBEPLACE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(PROBEPLACE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer targets (tools/fuzz/): clang only; scripts/fuzz builds build-fuzz/ with it.
option(PROBEPLACE_FUZZ "Build the libFuzzer targets of tools/fuzz (needs clang)" OFF)

find_package(OpenCL REQUIRED)
find_package(embree 3 REQUIRED)
# OpenImageIO's CMake package on Debian 12 names /usr/include/opencv4 even when
# OpenCV is absent; its pkg-config file has no such problem.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
# xxHash (libxxhash-dev): the checksums of the feature cache files.
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)
find_package(glm REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(assimp REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED) # the report's PNGs (host/core/image.cpp)
find_package(Catch2 2 REQUIRED)

# Kernels: kernels/*.cl are embedded into the binary at build time, with their
# #include "probeplace/..." lines resolved against include/, so the program
# runs from anywhere and the sources it builds are exactly the files here.
file(GLOB PP_KERNELS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/kernels/*.cl)
# The file lists travel to the script joined by ",": a ";" would split the command.
file(GLOB PP_SHARED_HEADERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/include/probeplace/*.h)
string(REPLACE ";" "," PP_KERNELS_ARG "${PP_KERNELS}")
set(PP_EMBEDDED ${CMAKE_BINARY_DIR}/generated/embedded_kernels.cpp)
add_custom_command(
  OUTPUT ${PP_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${PP_EMBEDDED} -DFUNC=embeddedKernels
          -DINCLUDE_DIR=${CMAKE_SOURCE_DIR}/include "-DFILES=${PP_KERNELS_ARG}"
          -P ${CMAKE_SOURCE_DIR}/cmake/EmbedKernels.cmake
  DEPENDS ${PP_KERNELS} ${PP_SHARED_HEADERS} ${CMAKE_SOURCE_DIR}/cmake/EmbedKernels.cmake
  COMMENT "Embedding OpenCL kernels" VERBATIM)
# The shipped scenes travel inside the binary too: `probeplace place` with no
# scene runs the embedded station.json.
file(GLOB PP_SCENES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/scenes/*.json)
string(REPLACE ";" "," PP_SCENES_ARG "${PP_SCENES}")
set(PP_EMBEDDED_SCENES ${CMAKE_BINARY_DIR}/generated/embedded_scenes.cpp)
add_custom_command(
  OUTPUT ${PP_EMBEDDED_SCENES}
  COMMAND ${CMAKE_COMMAND} -DOUT=${PP_EMBEDDED_SCENES} -DFUNC=embeddedScenes "-DFILES=${PP_SCENES_ARG}"
          -P ${CMAKE_SOURCE_DIR}/cmake/EmbedKernels.cmake
  DEPENDS ${PP_SCENES} ${CMAKE_SOURCE_DIR}/cmake/EmbedKernels.cmake
  COMMENT "Embedding shipped scenes" VERBATIM)
# The Blender add-on travels too, so `probeplace export --format blender` writes it anywhere.
file(GLOB PP_TOOLS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/blender/*.py)
string(REPLACE ";" "," PP_TOOLS_ARG "${PP_TOOLS}")
set(PP_EMBEDDED_TOOLS ${CMAKE_BINARY_DIR}/generated/embedded_tools.cpp)
add_custom_command(
  OUTPUT ${PP_EMBEDDED_TOOLS}
  COMMAND ${CMAKE_COMMAND} -DOUT=${PP_EMBEDDED_TOOLS} -DFUNC=embeddedTools "-DFILES=${PP_TOOLS_ARG}"
          -P ${CMAKE_SOURCE_DIR}/cmake/EmbedKernels.cmake
  DEPENDS ${PP_TOOLS} ${CMAKE_SOURCE_DIR}/cmake/EmbedKernels.cmake
  COMMENT "Embedding the Blender add-on" VERBATIM)

# Everything but main() goes into one library that the CLI, the tests and the
# benchmarks link; host/<stage>/ folders are the stages of the data flow (docs/design.md).
file(GLOB_RECURSE PP_HOST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/host/*.cpp)
list(FILTER PP_HOST_SOURCES EXCLUDE REGEX ".*/host/cli/main\\.cpp$")
list(FILTER PP_HOST_SOURCES EXCLUDE REGEX ".*_module\\.cpp$")
add_library(probeplace_lib STATIC ${PP_HOST_SOURCES} ${PP_EMBEDDED} ${PP_EMBEDDED_SCENES} ${PP_EMBEDDED_TOOLS})
target_include_directories(probeplace_lib PUBLIC ${CMAKE_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/host)
target_compile_definitions(probeplace_lib PUBLIC
  CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_HPP_ENABLE_EXCEPTIONS
  GLM_FORCE_XYZW_ONLY PROBEPLACE_VERSION="${PROJECT_VERSION}")
# The programs never read the source tree: shipped data is found from the executable
# (host/core/data_dir.hpp), in <exe>/share/probeplace here and <prefix>/share/probeplace when
# installed. The build tree links its copy to the sources, so mesh paths relative to a scene work.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/probeplace)
file(CREATE_LINK ${CMAKE_SOURCE_DIR}/scenes ${CMAKE_BINARY_DIR}/share/probeplace/scenes SYMBOLIC)
target_compile_options(probeplace_lib PUBLIC -Wall -Wextra -Wno-ignored-attributes -Wno-deprecated-declarations)
# The box lookup's direction loop vectorises only when sqrt is an instruction (no errno) and
# selects may evaluate both sides (no FP traps; nothing here enables them): host/evaluate/lookup.cpp.
set_source_files_properties(${CMAKE_SOURCE_DIR}/host/evaluate/lookup.cpp PROPERTIES
  COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
target_link_libraries(probeplace_lib PUBLIC OpenCL::OpenCL embree glm::glm
  nlohmann_json::nlohmann_json CLI11::CLI11 assimp::assimp Threads::Threads PkgConfig::XXHASH ZLIB::ZLIB ${CMAKE_DL_LIBS})

# OpenImageIO pulls in some 260 shared libraries whose symbol lookup costs ~0.2 s at every
# process start, so it lives in a module that host/core/image.cpp loads with dlopen() on the
# first image read or write (host/core/image_module.hpp). It lands beside the executables.
add_library(probeplace_imageio MODULE ${CMAKE_SOURCE_DIR}/host/core/image_oiio_module.cpp)
target_include_directories(probeplace_imageio PRIVATE ${CMAKE_SOURCE_DIR}/host)
target_link_libraries(probeplace_imageio PRIVATE PkgConfig::OIIO)
set_target_properties(probeplace_imageio PROPERTIES PREFIX "lib" OUTPUT_NAME probeplace_imageio
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR} CXX_VISIBILITY_PRESET hidden)
# Whatever links the library needs the module at run time.
add_dependencies(probeplace_lib probeplace_imageio)

add_executable(probeplace host/cli/main.cpp)
target_link_libraries(probeplace PRIVATE probeplace_lib)

# `cmake --install build --prefix P`: P/bin/probeplace, its image module in P/lib/probeplace/
# (host/core/image.cpp looks there when it is not beside the executable) and the shipped scenes
# in P/share/probeplace/scenes.
install(TARGETS probeplace RUNTIME DESTINATION bin)
install(TARGETS probeplace_imageio LIBRARY DESTINATION lib/probeplace)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/scenes/ DESTINATION share/probeplace/scenes FILES_MATCHING PATTERN "*.json")

# Benchmarks are programs, not tests.
file(GLOB PP_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
foreach(src ${PP_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE probeplace_lib)
  target_compile_definitions(${name} PRIVATE PROBEPLACE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()

# Tests: one Catch2 binary; every case runs through ctest twice, on the OpenCL
# CPU device (PoCL) and on the float64 reference.
enable_testing()
file(GLOB_RECURSE PP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
add_executable(probeplace_tests ${PP_TEST_SOURCES})
target_link_libraries(probeplace_tests PRIVATE probeplace_lib Catch2::Catch2)
target_compile_definitions(probeplace_tests PRIVATE
  PROBEPLACE_BINARY="$<TARGET_FILE:probeplace>" PROBEPLACE_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PROBEPLACE_BUILD_DIR="${CMAKE_BINARY_DIR}"
  PROBEPLACE_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared")
include(Catch)
catch_discover_tests(probeplace_tests TEST_SUFFIX " (cpu)"
  PROPERTIES ENVIRONMENT "PROBEPLACE_DEVICE=cpu")
# Only the cases tagged [device] depend on the device, so only they run twice.
catch_discover_tests(probeplace_tests TEST_SPEC "[device]" TEST_SUFFIX " (reference)"
  PROPERTIES ENVIRONMENT "PROBEPLACE_DEVICE=reference")

# The hostile corpus (tests/hostile/cases.txt): each line one ctest case that runs probeplace on
# a hand-made bad input and checks its exit code and what the message names.
file(STRINGS ${CMAKE_SOURCE_DIR}/tests/hostile/cases.txt PP_HOSTILE_LINES)
foreach(line ${PP_HOSTILE_LINES})
  if(line MATCHES "^#" OR line STREQUAL "")
    continue()
  endif()
  string(REPLACE "|" ";" fields "${line}")
  list(GET fields 0 name)
  list(GET fields 1 code)
  list(GET fields 2 text)
  list(GET fields 3 argline)
  string(STRIP "${name}" name)
  string(STRIP "${code}" code)
  string(STRIP "${text}" text)
  string(STRIP "${argline}" argline)
  separate_arguments(args UNIX_COMMAND "${argline}")
  add_test(NAME "hostile: ${name}"
           COMMAND ${CMAKE_SOURCE_DIR}/tests/hostile/expect.sh $<TARGET_FILE:probeplace>
                   ${CMAKE_SOURCE_DIR}/tests/hostile ${code} "${text}" ${args})
  set_tests_properties("hostile: ${name}" PROPERTIES ENVIRONMENT "PROBEPLACE_DEVICE=reference" TIMEOUT 120)
endforeach()

# scripts/results --quick: every section of docs/RESULTS.md is produced, on a tiny level and
# settings, placements on the float64 reference (no OpenCL program to build); the page goes to
# build/results-quick/, the committed one is untouched.
add_test(NAME "results --quick"
         COMMAND python3 ${CMAKE_SOURCE_DIR}/scripts/results --quick --device reference
                 --probeplace $<TARGET_FILE:probeplace> --bench-numerics ${CMAKE_BINARY_DIR}/bench_numerics
                 --work ${CMAKE_BINARY_DIR}/results-work-quick --out ${CMAKE_BINARY_DIR}/results-quick/RESULTS.md)
set_tests_properties("results --quick" PROPERTIES TIMEOUT 300)

include(${CMAKE_SOURCE_DIR}/tools/fuzz/fuzz.cmake)
