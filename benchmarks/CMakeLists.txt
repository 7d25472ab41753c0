add_executable(polypipe_bench pipeline_bench.cpp)
target_link_libraries(polypipe_bench PRIVATE polypipe_core)
# The command-line front it shares with the polypipe program.
target_include_directories(polypipe_bench PRIVATE ${PROJECT_SOURCE_DIR}/native/cli)
target_compile_definitions(polypipe_bench PRIVATE
  POLYPIPE_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  POLYPIPE_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

# `cmake --build BUILD --target bench` runs the default benchmark and
# rewrites docs/benchmarks.md; never part of ALL or of ctest.
add_custom_target(bench
  COMMAND polypipe_bench --out ${PROJECT_SOURCE_DIR}/docs/benchmarks.md
  DEPENDS polypipe_bench
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  USES_TERMINAL
  COMMENT "Benchmarking the pipeline on the CGAL models (docs/benchmarks.md)")

# `cmake --build BUILD --target bench_quadriflow`: scripts/bench.sh with this
# build's add-on (PolyPipe and QuadriFlow in Blender, scaling; rewrites
# docs/benchmarks-quadriflow.md). Never part of ALL or of ctest.
if(TARGET polypipe_native)
  add_custom_target(bench_quadriflow
    COMMAND ${CMAKE_COMMAND} -E env BUILD_DIR=${CMAKE_BINARY_DIR} bash ${PROJECT_SOURCE_DIR}/scripts/bench.sh
    DEPENDS polypipe_native
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    USES_TERMINAL
    COMMENT "PolyPipe and QuadriFlow side by side in Blender (docs/benchmarks-quadriflow.md)")
endif()
