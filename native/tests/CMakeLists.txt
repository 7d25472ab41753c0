find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB POLYPIPE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(polypipe_tests ${POLYPIPE_TEST_SOURCES})
target_link_libraries(polypipe_tests PRIVATE polypipe_core GTest::gtest_main TBB::tbb)
target_compile_definitions(polypipe_tests PRIVATE POLYPIPE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
gtest_discover_tests(polypipe_tests DISCOVERY_TIMEOUT 60)

# The job arena's tests again with jemalloc preloaded, as Blender links it (job_arena.h).
find_library(JEMALLOC_LIBRARY NAMES libjemalloc.so.2 jemalloc)
if(JEMALLOC_LIBRARY)
  add_test(NAME JobArena.UnderJemalloc COMMAND polypipe_tests --gtest_filter=JobArena.*)
  set_tests_properties(JobArena.UnderJemalloc PROPERTIES
    ENVIRONMENT "LD_PRELOAD=${JEMALLOC_LIBRARY};POLYPIPE_EXPECT_JEMALLOC=1")
endif()
