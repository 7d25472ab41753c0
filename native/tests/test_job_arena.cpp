#include <dlfcn.h>
#include <sys/resource.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include "polypipe/job_arena.h"
#include "polypipe/pipeline.h"
#include "test_data.h"

// ctest runs the JobArena tests twice: as they are (glibc's malloc: the work
// runs as it is) and with jemalloc preloaded (POLYPIPE_EXPECT_JEMALLOC=1), as
// in Blender.
namespace polypipe {
namespace {

using Mallctl = int (*)(const char*, void*, std::size_t*, void*, std::size_t);

Mallctl jemalloc() { return reinterpret_cast<Mallctl>(dlsym(RTLD_DEFAULT, "mallctl")); }

// The jemalloc arena index the calling thread allocates from.
unsigned thread_arena() {
  unsigned arena = 0;
  std::size_t size = sizeof arena;
  jemalloc()("thread.arena", &arena, &size, nullptr, 0);
  return arena;
}

// The index of the jemalloc arena `p` was allocated from.
unsigned owning_arena(const void* p) {
  unsigned arena = 0;
  std::size_t size = sizeof arena;
  jemalloc()("arenas.lookup", &arena, &size, &p, sizeof p);
  return arena;
}

// The job arena's index, or why the test cannot run: skipped under glibc,
// a failure where jemalloc was preloaded on purpose.
int job_arena_or_skip() {
  const int index = job_arena_index();
  if (index < 0 && std::getenv("POLYPIPE_EXPECT_JEMALLOC"))
    ADD_FAILURE() << "jemalloc was preloaded but no job arena was made";
  return index;
}

struct Placements {
  std::mutex mutex;
  std::set<unsigned> thread_arenas, block_arenas;
  void record(const void* block) {
    const std::lock_guard<std::mutex> lock(mutex);
    thread_arenas.insert(thread_arena());
    block_arenas.insert(owning_arena(block));
  }
};

// Allocations on every thread of a parallel loop, and the arenas they came from.
void allocate_in_parallel(Placements& out) {
  tbb::parallel_for(0, 256, [&](int) {
    std::vector<double> block(4096, 1.0);
    out.record(block.data());
  });
}

TEST(JobArena, RunsTheWorkOnceAndPassesItsExceptionsOn) {
  for (const bool enabled : {true, false}) {
    int runs = 0;
    run_in_job_arena([&] { ++runs; }, JobArenaOptions{enabled});
    EXPECT_EQ(runs, 1);
    EXPECT_THROW(run_in_job_arena([] { throw std::runtime_error("cancelled"); }, JobArenaOptions{enabled}),
                 std::runtime_error);
  }
}

TEST(JobArena, TheJobsThreadsAllocateFromItAndOnlyWhileTheyWorkForIt) {
  const int index = job_arena_or_skip();
  if (index < 0) GTEST_SKIP() << "the process's malloc is not jemalloc";
  const unsigned before = thread_arena();
  Placements inside, after, disabled;
  run_in_job_arena([&] { allocate_in_parallel(inside); });
  EXPECT_EQ(thread_arena(), before);  // the calling thread is unbound again
  allocate_in_parallel(after);        // the workers too, once they left the job
  run_in_job_arena([&] { allocate_in_parallel(disabled); }, JobArenaOptions{false});
  EXPECT_EQ(inside.thread_arenas, std::set<unsigned>{unsigned(index)});
  EXPECT_EQ(inside.block_arenas, std::set<unsigned>{unsigned(index)});
  EXPECT_EQ(after.block_arenas.count(index), 0u);
  EXPECT_EQ(after.thread_arenas.count(index), 0u);
  EXPECT_EQ(disabled.block_arenas.count(index), 0u);
}

TEST(JobArena, UnbindsTheThreadWhenTheWorkThrows) {
  const int index = job_arena_or_skip();
  if (index < 0) GTEST_SKIP() << "the process's malloc is not jemalloc";
  const unsigned before = thread_arena();
  EXPECT_THROW(run_in_job_arena([] { throw std::runtime_error("cancelled"); }), std::runtime_error);
  EXPECT_EQ(thread_arena(), before);
}

bool transparent_huge_pages_off() {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string modes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return modes.empty() || modes.find("[never]") != std::string::npos;
}

long minor_faults_of_this_thread() {
  rusage usage{};
  getrusage(RUSAGE_THREAD, &usage);
  return usage.ru_minflt;
}

// 64 MB in blocks of 4 MB (below jemalloc's 8 MB oversize threshold, whose
// allocations go to its huge arena whatever the thread's arena), written
// once: 16,384 faults on 4 kB pages, 32 on huge ones.
TEST(JobArena, ItsPagesAreHuge) {
  if (job_arena_or_skip() < 0) GTEST_SKIP() << "the process's malloc is not jemalloc";
  if (transparent_huge_pages_off()) GTEST_SKIP() << "transparent huge pages are off";
  constexpr std::size_t kBlock = std::size_t(4) << 20, kBlocks = 16;
  long faults = 0;
  run_in_job_arena([&] {
    std::vector<void*> blocks;
    const long start = minor_faults_of_this_thread();
    for (std::size_t i = 0; i < kBlocks; ++i) blocks.push_back(std::memset(std::malloc(kBlock), 1, kBlock));
    faults = minor_faults_of_this_thread() - start;
    for (void* b : blocks) std::free(b);
  });
  EXPECT_LT(faults, long(kBlocks * kBlock / 4096 / 8));
}

// Where the memory comes from changes nothing computed: the man's quads are
// the same bit for bit in the job arena and outside it.
TEST(JobArena, SameQuadsInTheJobArenaAsOutside) {
  const ModelInput model = testing::fixture_model("man", "man.json");
  QuadrangulateOptions options;
  options.resample.target_quads = 3000;
  options.compute_metrics = false;
  QuadrangulationResult inside, outside;
  run_in_job_arena([&] { inside = quadrangulate(model, options); });
  run_in_job_arena([&] { outside = quadrangulate(model, options); }, JobArenaOptions{false});
  ASSERT_GT(inside.quads.mesh.Q.rows(), 0);
  EXPECT_TRUE(inside.quads.mesh.Q == outside.quads.mesh.Q);
  EXPECT_TRUE(inside.quads.mesh.V == outside.quads.mesh.V);
}

}  // namespace
}  // namespace polypipe
