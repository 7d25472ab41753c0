// The front shared by the command-line programs (polypipe, polypipe_bench):
// --help prints the usage; a bad command line exits 2 with the usage, an
// error of the core exits 1 naming what went wrong.
#pragma once

#include <cstdlib>
#include <cstring>
#include <iostream>
#include <stdexcept>
#include <string>
#include <type_traits>

#if defined(__linux__) && defined(__GLIBC__)
#include <sys/auxv.h>
#include <unistd.h>
#endif

#include "polypipe/errors.h"

namespace polypipe::cli {

// The number in an option's value; std::invalid_argument naming the option
// when it is not one.
template <typename Number>
Number number_of(const std::string& option, const std::string& text) {
  std::size_t used = 0;
  try {
    const Number n = std::is_integral_v<Number> ? static_cast<Number>(std::stoll(text, &used))
                                                : static_cast<Number>(std::stod(text, &used));
    if (used == text.size()) return n;
  } catch (const std::logic_error&) {  // invalid_argument, out_of_range
  }
  throw std::invalid_argument(option + " needs a number, not '" + text + "'");
}

// Starts the program again with glibc's malloc asking for transparent huge
// pages (GLIBC_TUNABLES=glibc.malloc.hugetlb=1, read only at start-up), unless
// the tunable is set already. Where THP is `madvise` only, a run otherwise
// takes its memory 4 kB at a time, each page a fault (about 10 us in a VM):
// bunny00 to 10,000 quads, a fresh process, 18,300 -> 6,200 page faults and
// 0.1-0.2 s less CPU. The outputs are the same (only where memory comes
// from changes). Any glibc.malloc.hugetlb setting is left alone (=0 keeps the
// run in this process), and so is a run under valgrind, which cannot follow
// the exec, and a set-user-ID one (glibc drops the variable there, so it
// would start again and again). Where exec fails the program just runs on.
inline void restart_with_huge_pages(char** argv) {
#if defined(__linux__) && defined(__GLIBC__)
  if (getauxval(AT_SECURE)) return;
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables && std::strstr(tunables, "glibc.malloc.hugetlb")) return;
  const char* preload = std::getenv("LD_PRELOAD");
  if (preload && std::strstr(preload, "vgpreload")) return;
  const std::string before = tunables ? tunables : "";
  const std::string value = (before.empty() ? "" : before + ":") + "glibc.malloc.hugetlb=1";
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // exec failed: leave the environment as it was
  if (tunables) setenv("GLIBC_TUNABLES", before.c_str(), 1);
  else unsetenv("GLIBC_TUNABLES");
#else
  (void)argv;
#endif
}

// `parse` turns argv into arguments (throwing std::invalid_argument),
// `run` does the work and returns the exit code.
template <typename Parse, typename Run>
int main_of(int argc, char** argv, const std::string& program, const char* usage, Parse parse,
            Run run) {
  restart_with_huge_pages(argv);
  if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::cout << usage;
    return 0;
  }
  try {
    return run(parse(argc, argv));
  } catch (const std::invalid_argument& e) {
    std::cerr << program << ": " << e.what() << "\n" << usage;
    return 2;
  } catch (const polypipe::Error& e) {
    std::cerr << "\n" << program << ": error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace polypipe::cli
