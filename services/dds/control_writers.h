#pragma once

// The controllers' control writers of quad/control_command as discovery reports them, kept by
// every DdsNode (plant, controller, monitor): who each writer is (the controller instance name
// and vehicle from the writer's USER_DATA), its ownership strength, and whether two writers of one
// vehicle offer the same strength (an ownership conflict: Fast DDS then gives the instance to the
// writer with the lower GUID; docs/architecture.md, Exclusive ownership). Pure logic, no Fast DDS
// types; thread-safe (discovery threads add and remove, the services read).

#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace quad::services {

/// A writer's GUID (12-byte prefix then 4-byte entity id), as in SampleInfo::publication_handle.
using WriterId = std::array<uint8_t, 16>;

/// "0f01.….<entity>" hex text of a writer id (for logs of writers without a name).
std::string writerIdText(const WriterId& id);

/// Control writer USER_DATA prefix: "quad-controller=<name>;vehicle=<id>".
inline constexpr const char* kControllerUserDataPrefix = "quad-controller=";
/// Bound of a controller instance name (controller.instance_name).
inline constexpr std::size_t kMaxControllerNameLength = 48;

/// A control writer's USER_DATA for instance `name` of vehicle `vehicle_id`.
std::string controlWriterUserData(std::string_view name, uint32_t vehicle_id);

/// Name and vehicle parsed from a control writer's USER_DATA; nullopt if it is not of the form
/// above (a writer of another program: it is still registered, under its GUID text, without a
/// vehicle). The name is cut at kMaxControllerNameLength characters.
struct ControlWriterIdentity {
  std::string name;
  uint32_t vehicle_id = 0;
};
std::optional<ControlWriterIdentity> parseControlWriterUserData(std::string_view user_data);

struct ControlWriterInfo {
  WriterId id{};
  std::string name;          ///< instance name, or writerIdText(id) for an unnamed writer
  bool has_vehicle = false;  ///< the USER_DATA named the vehicle
  uint32_t vehicle_id = 0;
  uint32_t strength = 0;  ///< OWNERSHIP_STRENGTH
  bool local = false;     ///< this process's own writer
};

/// Two live writers of one vehicle with the same strength.
struct StrengthConflict {
  std::string first;   ///< the writer registered earlier
  std::string second;  ///< the writer just registered (or changed)
  uint32_t vehicle_id = 0;
  uint32_t strength = 0;
};

class ControlWriterRegistry {
 public:
  /// Writers held at most; further ones are counted (overflows()) and not held.
  static constexpr std::size_t kMaxWriters = 32;

  /// Adds a writer, or updates it when its id is known (a QoS change). Returns the conflicts it
  /// makes with the other live writers of its vehicle (same strength; writers without a vehicle
  /// conflict with none), each counted once per pair in conflicts().
  std::vector<StrengthConflict> add(const ControlWriterInfo& info);
  /// Forgets a writer (unmatched, or its participant gone). No-op for an unknown id.
  void remove(const WriterId& id);

  std::optional<ControlWriterInfo> find(const WriterId& id) const;
  /// The name of `id`, or writerIdText(id) if it is not registered.
  std::string nameOf(const WriterId& id) const;
  /// Every writer held, in registration order.
  std::vector<ControlWriterInfo> writers() const;

  uint64_t seen() const;       ///< writers registered since start (updates not counted)
  uint64_t conflicts() const;  ///< conflicting pairs found since start
  uint64_t overflows() const;  ///< writers not held because kMaxWriters were

 private:
  mutable std::mutex mutex_;
  std::vector<ControlWriterInfo> writers_;  // <= kMaxWriters
  uint64_t seen_ = 0;
  uint64_t conflicts_ = 0;
  uint64_t overflows_ = 0;
};

}  // namespace quad::services
