#pragma once
// A Python callable as the library's ProgressCallback (magcal.Progress reports).
#include <memory>
#include <utility>

#include "bindings.h"
#include "magcal/core/progress.h"

namespace magcal::python {

/// Holds a Python callable (or None) for the duration of one call into the library, which runs
/// with the GIL released.
///
/// The library calls the callback from the thread doing the work; it takes the GIL to call the
/// function. The library's callbacks must not throw, so an exception the function raises is
/// kept: the function is not called again, the work goes on, and Rethrow() raises it once the
/// call is back in Python (a KeyboardInterrupt thus ends the call at its end, not midway).
/// Lives on the binding's stack, with the GIL held at construction and destruction.
class PythonProgress {
 public:
  explicit PythonProgress(py::object callable) : f_(std::move(callable)) {}

  /// The callback for the library; empty for None. Valid while this object lives.
  ProgressCallback Callback() {
    if (f_.is_none()) return {};
    return [this](const Progress& p) {
      py::gil_scoped_acquire gil;
      if (error_) return;
      try {
        f_(p);
      } catch (py::error_already_set& e) {
        error_ = std::make_unique<py::error_already_set>(std::move(e));
      }
    };
  }

  /// With the GIL held, after the call: raises what the function raised, if anything.
  void Rethrow() {
    if (!error_) return;
    py::error_already_set e = std::move(*error_);
    error_.reset();
    throw e;
  }

 private:
  py::object f_;
  std::unique_ptr<py::error_already_set> error_;
};

}  // namespace magcal::python
