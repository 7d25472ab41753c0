#include "polypipe/job_arena.h"

#include <dlfcn.h>
#include <sys/mman.h>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>
#include <tbb/task_scheduler_observer.h>

#include <cstddef>
#include <cstring>

namespace polypipe {
namespace {

using Mallctl = int (*)(const char*, void*, std::size_t*, void*, std::size_t);

// jemalloc 5's extent_hooks_t (jemalloc_typedefs.h), declared here because the
// core finds jemalloc at run time and does not link it.
struct ExtentHooks {
  void* (*alloc)(ExtentHooks*, void*, std::size_t, std::size_t, bool*, bool*, unsigned);
  bool (*dalloc)(ExtentHooks*, void*, std::size_t, bool, unsigned);
  void (*destroy)(ExtentHooks*, void*, std::size_t, bool, unsigned);
  bool (*commit)(ExtentHooks*, void*, std::size_t, std::size_t, std::size_t, unsigned);
  bool (*decommit)(ExtentHooks*, void*, std::size_t, std::size_t, std::size_t, unsigned);
  bool (*purge_lazy)(ExtentHooks*, void*, std::size_t, std::size_t, std::size_t, unsigned);
  bool (*purge_forced)(ExtentHooks*, void*, std::size_t, std::size_t, std::size_t, unsigned);
  bool (*split)(ExtentHooks*, void*, std::size_t, std::size_t, std::size_t, bool, unsigned);
  bool (*merge)(ExtentHooks*, void*, std::size_t, void*, std::size_t, bool, unsigned);
};

constexpr std::size_t kHugePage = std::size_t(2) << 20;

// jemalloc's default hooks with `alloc` wrapped; `hooks` first, so that the
// pointer jemalloc hands back to `alloc` is this object's.
struct HugePageHooks {
  ExtentHooks hooks;
  ExtentHooks* defaults;
};

// The default mapping, 2 MB aligned when it spans a huge page (jemalloc maps
// its arenas' memory in chunks of 2 MB and more), marked for huge pages.
void* alloc_huge_pages(ExtentHooks* hooks, void* addr, std::size_t size, std::size_t alignment,
                       bool* zero, bool* commit, unsigned arena) {
  ExtentHooks* defaults = reinterpret_cast<HugePageHooks*>(hooks)->defaults;
  if (!addr && size >= kHugePage && alignment < kHugePage) alignment = kHugePage;
  void* mapped = defaults->alloc(defaults, addr, size, alignment, zero, commit, arena);
  if (mapped) madvise(mapped, size, MADV_HUGEPAGE);  // advice only: a refusal costs speed, not memory
  return mapped;
}

bool control(Mallctl mallctl, const char* name, void* old_value, std::size_t old_size, void* new_value,
             std::size_t new_size) {
  std::size_t size = old_size;
  return mallctl(name, old_value, old_value ? &size : nullptr, new_value, new_size) == 0;
}

// Binds the thread to `arena` and returns the arena it was on before, or -1
// if it stays where it was. The thread's cache is emptied first: its blocks
// belong to the arena left.
int swap_thread_arena(Mallctl mallctl, unsigned arena) {
  control(mallctl, "thread.tcache.flush", nullptr, 0, nullptr, 0);
  unsigned previous = 0;
  return control(mallctl, "thread.arena", &previous, sizeof previous, &arena, sizeof arena)
             ? static_cast<int>(previous)
             : -1;
}

// Every thread that joins the job's task arena allocates from the job's
// jemalloc arena until it leaves (workers leave when the arena runs out of
// work, the calling thread when `execute` returns or throws).
class BindThreads : public tbb::task_scheduler_observer {
 public:
  BindThreads(tbb::task_arena& tasks, Mallctl mallctl, unsigned arena)
      : tbb::task_scheduler_observer(tasks), mallctl_(mallctl), arena_(arena) {
    observe(true);
  }
  void on_scheduler_entry(bool) override { previous_.local() = swap_thread_arena(mallctl_, arena_); }
  void on_scheduler_exit(bool) override {
    int& previous = previous_.local();
    if (previous >= 0) swap_thread_arena(mallctl_, static_cast<unsigned>(previous));
    previous = -1;
  }

 private:
  Mallctl mallctl_;
  unsigned arena_;
  tbb::enumerable_thread_specific<int> previous_{-1};  // per thread: its own arena, -1 while unbound
};

struct JobArena {
  JobArena(Mallctl mallctl, unsigned arena) : index(arena), binder(tasks, mallctl, arena) {}
  unsigned index;
  tbb::task_arena tasks;
  BindThreads binder;
};

Mallctl find_jemalloc_5() {
  const auto mallctl = reinterpret_cast<Mallctl>(dlsym(RTLD_DEFAULT, "mallctl"));
  const char* version = nullptr;
  if (!mallctl || !control(mallctl, "version", &version, sizeof version, nullptr, 0) || !version ||
      std::strncmp(version, "5.", 2) != 0)
    return nullptr;  // the hooks' layout is jemalloc 5's
  return mallctl;
}

// Made once and never destroyed: a jemalloc arena cannot be dropped while a
// job's results live in it, and the observer must see every worker leave.
JobArena* make_job_arena() {
  const Mallctl mallctl = find_jemalloc_5();
  if (!mallctl) return nullptr;
  ExtentHooks* defaults = nullptr;
  if (!control(mallctl, "arena.0.extent_hooks", &defaults, sizeof defaults, nullptr, 0) || !defaults)
    return nullptr;
  auto* hooks = new HugePageHooks{*defaults, defaults};
  hooks->hooks.alloc = alloc_huge_pages;
  ExtentHooks* table = &hooks->hooks;
  unsigned arena = 0;
  if (!control(mallctl, "arenas.create", &arena, sizeof arena, &table, sizeof table)) {
    delete hooks;
    return nullptr;
  }
  return new JobArena(mallctl, arena);
}

JobArena* job_arena() {
  static JobArena* const arena = make_job_arena();
  return arena;
}

}  // namespace

void run_in_job_arena(const std::function<void()>& work, const JobArenaOptions& options) {
  JobArena* arena = options.enabled ? job_arena() : nullptr;
  if (!arena) {
    work();
    return;
  }
  arena->tasks.execute(work);
}

int job_arena_index() {
  const JobArena* arena = job_arena();
  return arena ? static_cast<int>(arena->index) : -1;
}

}  // namespace polypipe
