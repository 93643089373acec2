# Fuzz targets of the input parsers (issue 11): the scene loader (with Embree and one tiny
# render after it), the EXR reader, grid.json and the edits parser. tools/fuzz/README.md says
# how to run them.
#
# PROBEPLACE_FUZZ=ON (clang): libFuzzer executables with ASan and UBSan, built from only the
# sources the targets reach, instrumented for coverage (scripts/fuzz builds them in build-fuzz/).
# Otherwise: the same targets driven by a seeded mutation loop (mutate_main.cpp), each run by
# ctest for a small fixed budget.
set(PP_FUZZ_TARGETS scene edits grid_json exr)
set(PP_FUZZ_SEEDS_scene ${CMAKE_SOURCE_DIR}/scenes ${CMAKE_SOURCE_DIR}/tests/hostile/scene_ok.json
    ${CMAKE_SOURCE_DIR}/tests/hostile/quad_u_overflow.json ${CMAKE_SOURCE_DIR}/tests/hostile/mesh_far_vertex.json)
set(PP_FUZZ_SEEDS_edits ${CMAKE_SOURCE_DIR}/tools/fuzz/seeds/edits)
set(PP_FUZZ_SEEDS_grid_json ${CMAKE_SOURCE_DIR}/tools/fuzz/seeds/grid_json)
set(PP_FUZZ_SEEDS_exr ${CMAKE_SOURCE_DIR}/tools/fuzz/seeds/exr)
# Inputs per target in the suite: about 10 s each here on 2 shared cores.
set(PP_FUZZ_RUNS_scene 2000)
set(PP_FUZZ_RUNS_edits 1500)
set(PP_FUZZ_RUNS_grid_json 1500)
set(PP_FUZZ_RUNS_exr 400)

if(PROBEPLACE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PROBEPLACE_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  set(PP_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
      -fno-omit-frame-pointer -g)
  add_library(pp_fuzz_lib STATIC
    ${CMAKE_SOURCE_DIR}/host/scene/scene_loader.cpp ${CMAKE_SOURCE_DIR}/host/place/edits.cpp
    ${CMAKE_SOURCE_DIR}/host/place/engine_probes.cpp ${CMAKE_SOURCE_DIR}/host/core/image.cpp
    ${CMAKE_SOURCE_DIR}/host/core/atomic_file.cpp ${CMAKE_SOURCE_DIR}/host/render/embree_scene.cpp
    ${CMAKE_SOURCE_DIR}/host/render/path_tracer.cpp ${CMAKE_SOURCE_DIR}/host/grid/validity.cpp
    ${CMAKE_SOURCE_DIR}/host/core/progress.cpp ${CMAKE_SOURCE_DIR}/host/core/parallel.cpp
    ${CMAKE_SOURCE_DIR}/host/scene/mesh_import.cpp ${CMAKE_SOURCE_DIR}/host/scene/shapes.cpp
    ${CMAKE_SOURCE_DIR}/host/core/texture_io.cpp ${CMAKE_SOURCE_DIR}/host/core/data_dir.cpp
    ${CMAKE_SOURCE_DIR}/host/evaluate/error.cpp
    ${PP_EMBEDDED_SCENES})
  target_include_directories(pp_fuzz_lib PUBLIC ${CMAKE_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/host)
  target_compile_definitions(pp_fuzz_lib PUBLIC GLM_FORCE_XYZW_ONLY PROBEPLACE_VERSION="${PROJECT_VERSION}"
    PROBEPLACE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_compile_options(pp_fuzz_lib PUBLIC ${PP_FUZZ_FLAGS})
  target_link_libraries(pp_fuzz_lib PUBLIC embree glm::glm nlohmann_json::nlohmann_json assimp::assimp
    Threads::Threads ${CMAKE_DL_LIBS})
  foreach(t ${PP_FUZZ_TARGETS})
    add_executable(fuzz_${t} ${CMAKE_SOURCE_DIR}/tools/fuzz/fuzz_${t}.cpp)
    target_link_libraries(fuzz_${t} PRIVATE pp_fuzz_lib)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
    add_dependencies(fuzz_${t} probeplace_imageio)
  endforeach()
else()
  foreach(t ${PP_FUZZ_TARGETS})
    add_executable(fuzz_${t} ${CMAKE_SOURCE_DIR}/tools/fuzz/fuzz_${t}.cpp ${CMAKE_SOURCE_DIR}/tools/fuzz/mutate_main.cpp)
    target_link_libraries(fuzz_${t} PRIVATE probeplace_lib)
    target_compile_definitions(fuzz_${t} PRIVATE PROBEPLACE_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    add_test(NAME "fuzz: ${t}" COMMAND fuzz_${t} --runs ${PP_FUZZ_RUNS_${t}} --seed 1 ${PP_FUZZ_SEEDS_${t}})
    set_tests_properties("fuzz: ${t}" PROPERTIES TIMEOUT 300)
  endforeach()
endif()
