#pragma once

#include <sys/resource.h>

#include <chrono>
#include <cstdio>

namespace quad::services {

/// CPU use of this process since start, for the services' final key=value summaries (the
/// latency benchmark reads it): cpu_user_s, cpu_system_s [s of CPU], wall_s [s] and
/// cpu_percent_of_one_core = 100 (user + system) / wall.
class ResourceUsage {
 public:
  ResourceUsage() : start_(std::chrono::steady_clock::now()) {}

  void print(std::FILE* out) const {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    const double user = static_cast<double>(ru.ru_utime.tv_sec) +
                        static_cast<double>(ru.ru_utime.tv_usec) * 1e-6;
    const double sys = static_cast<double>(ru.ru_stime.tv_sec) +
                       static_cast<double>(ru.ru_stime.tv_usec) * 1e-6;
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(out, "cpu_user_s=%.3f\ncpu_system_s=%.3f\nwall_s=%.3f\n", user, sys, wall);
    std::fprintf(out, "cpu_percent_of_one_core=%.2f\n", wall > 0 ? 100.0 * (user + sys) / wall : 0.0);
    std::fflush(out);
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace quad::services
