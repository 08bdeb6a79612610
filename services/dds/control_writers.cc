#include "services/dds/control_writers.h"

#include <algorithm>
#include <cstdio>

namespace quad::services {

std::string writerIdText(const WriterId& id) {
  std::string out;
  out.reserve(40);
  char buf[4];
  for (std::size_t i = 0; i < id.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%02x", id[i]);
    out += buf;
    if (i == 11) out += '|';
  }
  return out;
}

std::string controlWriterUserData(std::string_view name, uint32_t vehicle_id) {
  std::string out = kControllerUserDataPrefix;
  out += name.substr(0, kMaxControllerNameLength);
  out += ";vehicle=";
  out += std::to_string(vehicle_id);
  return out;
}

std::optional<ControlWriterIdentity> parseControlWriterUserData(std::string_view user_data) {
  const std::string_view prefix = kControllerUserDataPrefix;
  if (user_data.substr(0, prefix.size()) != prefix) return std::nullopt;
  const std::string_view rest = user_data.substr(prefix.size());
  const std::string_view separator = ";vehicle=";
  const std::size_t at = rest.rfind(separator);
  if (at == std::string_view::npos || at == 0) return std::nullopt;
  const std::string_view digits = rest.substr(at + separator.size());
  if (digits.empty() || digits.size() > 10) return std::nullopt;
  uint64_t vehicle = 0;
  for (const char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    vehicle = vehicle * 10 + static_cast<uint64_t>(c - '0');
  }
  if (vehicle > UINT32_MAX) return std::nullopt;
  ControlWriterIdentity out;
  out.name = std::string(rest.substr(0, std::min(at, kMaxControllerNameLength)));
  out.vehicle_id = static_cast<uint32_t>(vehicle);
  return out;
}

std::vector<StrengthConflict> ControlWriterRegistry::add(const ControlWriterInfo& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = std::find_if(writers_.begin(), writers_.end(),
                         [&](const ControlWriterInfo& w) { return w.id == info.id; });
  std::vector<StrengthConflict> found;
  bool was_conflicting_with = false;
  if (it != writers_.end()) {
    // A QoS change: a conflict already counted with the same strength is not counted again.
    was_conflicting_with = it->strength == info.strength;
    *it = info;
  } else if (writers_.size() >= kMaxWriters) {
    ++overflows_;
    return found;
  } else {
    writers_.push_back(info);
    ++seen_;
  }
  if (!info.has_vehicle || was_conflicting_with) return found;
  for (const ControlWriterInfo& w : writers_) {
    if (w.id == info.id || !w.has_vehicle) continue;
    if (w.vehicle_id == info.vehicle_id && w.strength == info.strength) {
      found.push_back({w.name, info.name, info.vehicle_id, info.strength});
      ++conflicts_;
    }
  }
  return found;
}

void ControlWriterRegistry::remove(const WriterId& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  writers_.erase(std::remove_if(writers_.begin(), writers_.end(),
                                [&](const ControlWriterInfo& w) { return w.id == id; }),
                 writers_.end());
}

std::optional<ControlWriterInfo> ControlWriterRegistry::find(const WriterId& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const ControlWriterInfo& w : writers_) {
    if (w.id == id) return w;
  }
  return std::nullopt;
}

std::string ControlWriterRegistry::nameOf(const WriterId& id) const {
  if (auto w = find(id)) return w->name;
  return writerIdText(id);
}

std::vector<ControlWriterInfo> ControlWriterRegistry::writers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return writers_;
}

uint64_t ControlWriterRegistry::seen() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return seen_;
}

uint64_t ControlWriterRegistry::conflicts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return conflicts_;
}

uint64_t ControlWriterRegistry::overflows() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return overflows_;
}

}  // namespace quad::services
