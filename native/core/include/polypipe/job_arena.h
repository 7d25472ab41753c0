// The memory of one core job (a pipeline run from the bindings) in a jemalloc
// arena of its own whose pages the kernel backs with transparent huge pages.
//
// Blender links jemalloc, and where transparent huge pages are `madvise` only
// (Debian's default) every 4 kB page a job touches first is a page fault of
// its own, and its scattered reads miss the TLB on small pages: the pipeline
// ran 1.5x slower inside Blender than in `polypipe_bench` (glibc's malloc with
// huge pages, command_line.h). The arena's extent hooks madvise what they map
// (MADV_HUGEPAGE); the job's threads, the calling one and the TBB workers that
// join its task arena, allocate from it while they work for the job and from
// their own arena again afterwards, so Blender's allocations are untouched.
// Without jemalloc in the process (the command-line programs, plain Python
// with glibc) the work runs as it is. Only where memory comes from changes,
// never what is computed.
#pragma once

#include <functional>

namespace polypipe {

struct JobArenaOptions {
  // Use the huge-page arena when the process runs jemalloc 5; false runs the
  // work as it is (A/B measurements).
  bool enabled = true;
};

// Runs `work` on the calling thread, its TBB parallelism in the job's task
// arena and its allocations from the job's jemalloc arena (see above).
// Exceptions from `work` propagate; threads are unbound again either way.
void run_in_job_arena(const std::function<void()>& work, const JobArenaOptions& options = {});

// The index of the job's jemalloc arena (made on first use, kept for the
// process's life: what a job returns may still live in it), or -1 when the
// process's malloc is not jemalloc 5 or the arena could not be made.
int job_arena_index();

}  // namespace polypipe
