// Typed errors of the PolyPipe core. Each maps to its own Python exception in
// the bindings, so the add-on can tell bad input from a cancelled run.
#pragma once

#include <stdexcept>
#include <string>

namespace polypipe {

// Base of every error the core throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The input mesh cannot be used (empty, open, non-manifold, NaN, ...).
class MeshError : public Error {
 public:
  using Error::Error;
};

// The skeleton cannot be used. `bone()` names the offending bone when one is
// to blame (empty otherwise), so a UI can select it.
class SkeletonError : public Error {
 public:
  SkeletonError(const std::string& message, std::string bone = {})
      : Error(message), bone_(std::move(bone)) {}
  const std::string& bone() const { return bone_; }

 private:
  std::string bone_;
};

// Several models cannot be made compatible (skeletons differ).
class CompatibilityError : public Error {
 public:
  using Error::Error;
};

// The caller's progress callback asked to stop.
class CancelledError : public Error {
 public:
  CancelledError() : Error("cancelled") {}
};

}  // namespace polypipe
