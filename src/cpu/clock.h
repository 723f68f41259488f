// Milliseconds since a steady-clock instant: how every build stage is timed.
#pragma once
#include <chrono>

namespace octrace {

using Clock = std::chrono::steady_clock;

inline double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace octrace
