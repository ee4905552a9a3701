#pragma once
/// @file
/// FFTW's planner is not thread-safe: fftw_plan_* and fftw_destroy_plan must not run in two
/// threads at once (fftw_execute and the new-array fftw_execute_dft_* may). Every plan the
/// project makes or destroys is made under this lock.

#include <mutex>

namespace flexarm {

inline std::mutex& fftwPlannerMutex() {
  static std::mutex m;
  return m;
}

}  // namespace flexarm
