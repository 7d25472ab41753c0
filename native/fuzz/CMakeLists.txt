# The libFuzzer harness (POLYPIPE_BUILD_FUZZ=ON, clang only). The top-level
# CMakeLists instruments every target with ASan and fuzzer coverage then.
add_executable(polypipe_fuzz fuzz_pipeline.cpp)
target_link_libraries(polypipe_fuzz PRIVATE polypipe_core)
target_link_options(polypipe_fuzz PRIVATE -fsanitize=fuzzer,address)
