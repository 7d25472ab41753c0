// Replays every input the fuzzer once crashed on (native/fuzz/regressions/,
// one file each, named for the bug) through the harness's own entry point:
// each must now end in a polypipe::Error or a result, never a crash.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "../fuzz/fuzz_input.h"
#include "test_data.h"

namespace polypipe {
namespace {

std::string regression_dir() { return testing::data_path("../native/fuzz/regressions"); }

TEST(FuzzRegressions, EveryKeptCaseRunsCleanly) {
  int replayed = 0;
  for (const auto& entry : std::filesystem::directory_iterator(regression_dir())) {
    if (!entry.is_regular_file() || entry.path().filename() == "README.md") continue;
    SCOPED_TRACE(entry.path().filename().string());
    std::ifstream in(entry.path(), std::ios::binary);
    std::stringstream buffer;
    buffer << in.rdbuf();
    const std::string bytes = buffer.str();
    EXPECT_NO_THROW(fuzz::run_input(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
    ++replayed;
  }
  EXPECT_GT(replayed, 0) << "no regression cases in " << regression_dir();
}

}  // namespace
}  // namespace polypipe
