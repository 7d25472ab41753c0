// The front shared by the command-line programs (polypipe, polypipe_bench):
// --help prints the usage; a bad command line exits 2 with the usage, an
// error of the core exits 1 naming what went wrong.
#pragma once

#include <iostream>
#include <stdexcept>
#include <string>
#include <type_traits>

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

// `parse` turns argv into arguments (throwing std::invalid_argument),
// `run` does the work and returns the exit code.
template <typename Parse, typename Run>
int main_of(int argc, char** argv, const std::string& program, const char* usage, Parse parse,
            Run run) {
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
