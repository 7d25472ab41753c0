#include "polypipe/progress.h"

#include <algorithm>

#include "polypipe/errors.h"

namespace polypipe {

void Progress::report(const std::string& stage, double fraction) const {
  if (!callback_) return;
  const double f = begin_ + (end_ - begin_) * std::clamp(fraction, 0.0, 1.0);
  if (!callback_(stage, f)) throw CancelledError();
}

Progress Progress::sub(double a, double b) const {
  return Progress(callback_, begin_ + (end_ - begin_) * a, begin_ + (end_ - begin_) * b);
}

}  // namespace polypipe
