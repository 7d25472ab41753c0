// Progress reporting and cancellation for long operations.
#pragma once

#include <functional>
#include <string>

namespace polypipe {

// Called with a stage name and the fraction done in [0, 1] of the whole
// operation. Returning false asks the operation to stop: it then throws
// CancelledError at the next safe point, leaving no partial result.
using ProgressCallback = std::function<bool(const std::string& stage, double fraction)>;

// Reports progress of one stage within a larger operation: fractions given to
// `report` are mapped into [begin, end] of the caller's range.
class Progress {
 public:
  Progress() = default;
  explicit Progress(ProgressCallback callback, double begin = 0.0, double end = 1.0)
      : callback_(std::move(callback)), begin_(begin), end_(end) {}

  // Throws CancelledError if the callback returns false.
  void report(const std::string& stage, double fraction) const;

  // A sub-range [a, b] (fractions of this range) for a nested stage.
  Progress sub(double a, double b) const;

 private:
  ProgressCallback callback_;
  double begin_ = 0.0;
  double end_ = 1.0;
};

}  // namespace polypipe
