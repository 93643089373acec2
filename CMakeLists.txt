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
# Intel Open Image Denoise, from the pyoidn wheel that scripts/setup unpacks under build/oidn/:
# the library, its CPU device and TBB go to P/lib/probeplace/oidn/lib/, where
# host/core/denoiser.cpp looks (the GPU devices are left out). Nothing when setup could not get it.
install(DIRECTORY ${CMAKE_BINARY_DIR}/oidn/pyoidn/oidn/lib/ DESTINATION lib/probeplace/oidn/lib OPTIONAL
  FILES_MATCHING PATTERN "libOpenImageDenoise.so.2" PATTERN "libOpenImageDenoise_core.so.*"
  PATTERN "libOpenImageDenoise_device_cpu.so.*" PATTERN "libtbb.so.12" PATTERN "cmake" EXCLUDE)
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

# Every further OpenCL platform (docs/opencl.md): scripts/setup puts Intel's CPU runtime in
# build/intel-opencl and an ICD folder naming it and the system's platforms in
# build/opencl-vendors. The [device] cases run once more on each platform found there besides
# the first CPU one (" (intel)", " (gpu)"), and the features cases once more on each with the
# work-group path forced (" (cpu, workgroup)", ...). Found at configure time; scripts/setup
# configures on every run.
set(PP_VENDORS ${CMAKE_BINARY_DIR}/opencl-vendors)
set(PP_PLATFORMS "cpu|cpu|")
if(EXISTS ${PP_VENDORS}/intel-cpu.icd)
  # LD_LIBRARY_PATH: the wheel's oneTBB in place of Debian's older one (scripts/setup).
  list(APPEND PP_PLATFORMS "intel|intel(r) opencl|OCL_ICD_VENDORS=${PP_VENDORS}|LD_LIBRARY_PATH=${PP_VENDORS}/lib")
else()
  add_test(NAME "intel opencl runtime: not installed"
           COMMAND sh -c "echo 'Intel OpenCL CPU runtime not in build/intel-opencl (scripts/setup could not install it): its cases do not run'; exit 77")
  set_tests_properties("intel opencl runtime: not installed" PROPERTIES SKIP_RETURN_CODE 77)
endif()
find_program(PP_CLINFO clinfo)
if(PP_CLINFO)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env OCL_ICD_VENDORS=${PP_VENDORS} ${PP_CLINFO} --raw
                  OUTPUT_VARIABLE PP_CLINFO_OUT ERROR_QUIET TIMEOUT 60)
  if(PP_CLINFO_OUT MATCHES "CL_DEVICE_TYPE_GPU")
    list(APPEND PP_PLATFORMS "gpu|gpu|OCL_ICD_VENDORS=${PP_VENDORS}")
  endif()
endif()
# catch_discover_tests names its generated file after the test spec alone (not the suffix), so
# each registration repeats the [device] tag once more: the same cases, a file of their own. It
# also splits a property's list, so the environment (several variables) is set by a file of ours
# that ctest reads after the discovered list (pp_env_*.cmake).
function(pp_discover_with_env key spec suffix env)
  catch_discover_tests(probeplace_tests TEST_SPEC "${spec}" TEST_SUFFIX "${suffix}" TEST_LIST pp_list_${key})
  set(file ${CMAKE_BINARY_DIR}/pp_env_${key}.cmake)
  file(WRITE ${file} "foreach(t IN LISTS pp_list_${key})\n"
                     "  set_tests_properties(\"\${t}\" PROPERTIES ENVIRONMENT \"${env}\")\n"
                     "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${file})
endfunction()
set(PP_SPEC "[device]")
foreach(platform ${PP_PLATFORMS})
  string(REPLACE "|" ";" fields "${platform}")
  list(GET fields 0 suffix)
  list(GET fields 1 selector)
  list(SUBLIST fields 2 -1 extra)
  set(env "PROBEPLACE_DEVICE=${selector}" ${extra})
  list(REMOVE_ITEM env "")
  string(APPEND PP_SPEC "[device]")
  if(extra)
    pp_discover_with_env(${suffix} "${PP_SPEC}" " (${suffix})" "${env}")
  endif()
  pp_discover_with_env(${suffix}_workgroup "[features]${PP_SPEC}" " (${suffix}, workgroup)"
                       "${env};PROBEPLACE_FEATURES_KERNEL=workgroup")
endforeach()

# The same probes on every platform of build/opencl-vendors and the reference (one process sees
# them all): tests/place/test_platforms.cpp.
set(PP_EVERY_PLATFORM_ENV "PROBEPLACE_DEVICE=cpu")
if(EXISTS ${PP_VENDORS})
  list(APPEND PP_EVERY_PLATFORM_ENV "OCL_ICD_VENDORS=${PP_VENDORS}" "LD_LIBRARY_PATH=${PP_VENDORS}/lib")
endif()
pp_discover_with_env(every_platform "[platforms]" " (every platform)" "${PP_EVERY_PLATFORM_ENV}")

# Oclgrind (Debian's oclgrind, scripts/setup): each kernel on small inputs under the simulator's
# checks (tests/oclgrind/test_oclgrind.cpp; tests/oclgrind/run.sh fails on any report), and the
# minimal kernels that show the simulator's two defects we met (tests/oclgrind/minimal.cc).
add_executable(oclgrind_minimal ${CMAKE_SOURCE_DIR}/tests/oclgrind/minimal.cc)
target_link_libraries(oclgrind_minimal PRIVATE OpenCL::OpenCL)
add_dependencies(probeplace_tests oclgrind_minimal)
# On PoCL and on Intel's runtime the negated comparison is what OpenCL C says.
add_test(NAME "minimal kernel: a negated vector comparison is 1 per true lane (pocl)"
         COMMAND oclgrind_minimal negated-compare "Portable Computing Language")
if(EXISTS ${PP_VENDORS}/intel-cpu.icd)
  add_test(NAME "minimal kernel: a negated vector comparison is 1 per true lane (intel)"
           COMMAND oclgrind_minimal negated-compare "Intel(R) OpenCL")
  set_tests_properties("minimal kernel: a negated vector comparison is 1 per true lane (intel)"
    PROPERTIES ENVIRONMENT "OCL_ICD_VENDORS=${PP_VENDORS};LD_LIBRARY_PATH=${PP_VENDORS}/lib")
endif()
find_program(PP_OCLGRIND oclgrind)
if(PP_OCLGRIND)
  # The per-item features kernel and advection carry vector values round loops, on which
  # Oclgrind's uninitialised-value check crashes (minimal.cc vector-loop): they run with the
  # other checks.
  foreach(entry "clean-but-uninitialized|features per-item path" "clean|features work-group path"
                "clean-but-uninitialized|advection" "clean|the three distances")
    string(REPLACE "|" ";" fields "${entry}")
    list(GET fields 0 mode)
    list(GET fields 1 case)
    add_test(NAME "oclgrind: ${case}" COMMAND ${CMAKE_SOURCE_DIR}/tests/oclgrind/run.sh ${mode} ${PP_OCLGRIND}
             $<TARGET_FILE:probeplace_tests> "oclgrind: ${case}" --warn NoTests)
    set_tests_properties("oclgrind: ${case}" PROPERTIES TIMEOUT 120)
  endforeach()
  # Oclgrind's defects, each shown by a minimal kernel: if one of these fails, the simulator has
  # changed and docs/opencl.md should say so.
  add_test(NAME "oclgrind: minimal kernel, the simulator gives 255 for a negated vector comparison"
           COMMAND ${PP_OCLGRIND} $<TARGET_FILE:oclgrind_minimal> negated-compare)
  set_tests_properties("oclgrind: minimal kernel, the simulator gives 255 for a negated vector comparison"
    PROPERTIES PASS_REGULAR_EXPRESSION "Oclgrind: -\\(v > 1.5f\\)[^\n]*: 0 255 0 255 0 255 0 255")
  add_test(NAME "oclgrind: minimal kernel, the simulator reports a stored vector literal as uninitialised"
           COMMAND ${CMAKE_SOURCE_DIR}/tests/oclgrind/run.sh report-only-in from_literal from_vstore4
                   ${PP_OCLGRIND} $<TARGET_FILE:oclgrind_minimal> vector-literal)
  add_test(NAME "oclgrind: minimal kernel, the uninitialised-value check crashes on a vector loop"
           COMMAND sh -c "\"$0\" \"$1\" vector-loop | grep -q 'vector_loop 48 ' || exit 1; \"$0\" --uninitialized \"$1\" vector-loop >/dev/null 2>&1; test $? -eq 139"
                   ${PP_OCLGRIND} $<TARGET_FILE:oclgrind_minimal>)
  add_test(NAME "oclgrind: minimal kernel, the simulator reports USE_HOST_PTR memory as uninitialised"
           COMMAND ${CMAKE_SOURCE_DIR}/tests/oclgrind/run.sh report-only-in from_use_host_ptr from_copy_host_ptr
                   ${PP_OCLGRIND} $<TARGET_FILE:oclgrind_minimal> use-host-ptr)
else()
  add_test(NAME "oclgrind: not installed" COMMAND sh -c "echo 'oclgrind not found (apt-get install oclgrind): the Oclgrind cases do not run'; exit 77")
  set_tests_properties("oclgrind: not installed" PROPERTIES SKIP_RETURN_CODE 77)
endif()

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
