#include "services/runtime/summary.h"

#include <sys/resource.h>

#include "services/runtime/clock.h"

namespace quad::services {
namespace {

std::string format(const char* fmt, int decimals, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, decimals, value);
  return buf;
}

double seconds(const timeval& tv) {
  return static_cast<double>(tv.tv_sec) + static_cast<double>(tv.tv_usec) * 1e-6;
}

}  // namespace

KeyValueSummary& KeyValueSummary::count(std::string_view key, uint64_t value) {
  return text(key, std::to_string(value));
}

KeyValueSummary& KeyValueSummary::fixed(std::string_view key, double value, int decimals) {
  return text(key, format("%.*f", decimals, value));
}

KeyValueSummary& KeyValueSummary::exact(std::string_view key, double value) {
  return text(key, format("%.*g", 17, value));
}

KeyValueSummary& KeyValueSummary::text(std::string_view key, std::string_view value) {
  out_.append(key).append("=").append(value).append("\n");
  return *this;
}

KeyValueSummary& KeyValueSummary::lines(std::string_view key_value_lines) {
  out_.append(key_value_lines);
  return *this;
}

void KeyValueSummary::print(std::FILE* out) const {
  std::fputs(out_.c_str(), out);
  std::fflush(out);
}

ResourceUsage::ResourceUsage() : start_ns_(steadyNowNs()) {}

void ResourceUsage::addTo(KeyValueSummary* summary) const {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double user = seconds(ru.ru_utime);
  const double sys = seconds(ru.ru_stime);
  const double wall = static_cast<double>(steadyNowNs() - start_ns_) * 1e-9;
  summary->fixed("cpu_user_s", user, 3)
      .fixed("cpu_system_s", sys, 3)
      .fixed("wall_s", wall, 3)
      .fixed("cpu_percent_of_one_core", wall > 0 ? 100.0 * (user + sys) / wall : 0.0, 2);
}

}  // namespace quad::services
