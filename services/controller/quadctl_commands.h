#pragma once

// quadctl's two commands over DDS: `status` prints the controller's ControllerStatus as key=value
// lines; `swap` sends a SwapRequest and waits for the controller's answer. Each returns quadctl's
// exit status (docs/services.md): 0 done, 1 no answer in time, 3 rejected, 4 superseded.

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "idl/controller_swap.h"
#include "idl/plant_report.h"
#include "services/dds/dds_node.h"

namespace quad::controller {

struct QuadctlOptions {
  std::string command;                     ///< "status" or "swap"
  std::string name;                        ///< swap: the law asked for (the controller checks it)
  std::optional<std::array<double, 6>> q;  ///< swap: new diagonal of Q, if given
  std::optional<std::array<double, 3>> r;  ///< swap: new diagonal of R, if given
  uint32_t vehicle = 1;
  double timeout_s = 5.0;  ///< [s]
  services::DdsOptions dds;
  /// The control writers quadctl's participant discovered (DdsNode::controlWriters): how many
  /// controllers the vehicle has. May be null.
  std::shared_ptr<const services::ControlWriterRegistry> control_writers;
};

/// The controllers of one vehicle by instance name, as their statuses tell (bounded).
class ControllerRoster {
 public:
  static constexpr std::size_t kMaxControllers = 16;
  /// Adds or replaces the status of s.instance_name(); beyond kMaxControllers names, ignored.
  void add(const quad::msg::ControllerStatus& s);
  const quad::msg::ControllerStatus* find(const std::string& name) const;
  /// The status of the controller `in_command`, else of the strongest controller; null if empty.
  const quad::msg::ControllerStatus* principal(const std::string& in_command) const;
  /// "in_command", "standby", or "unknown" (no plant report named the controller in command).
  static std::string role(const quad::msg::ControllerStatus& s, const std::string& in_command);
  const std::vector<quad::msg::ControllerStatus>& controllers() const { return controllers_; }
  std::size_t size() const { return controllers_.size(); }
  bool empty() const { return controllers_.empty(); }

 private:
  std::vector<quad::msg::ControllerStatus> controllers_;
};

/// `report_reader` (quad/plant_report; may be null) names the controller in command.
int runStatus(const QuadctlOptions& o, eprosima::fastdds::dds::DataReader* status_reader,
              eprosima::fastdds::dds::DataReader* report_reader);
int runSwap(const QuadctlOptions& o, eprosima::fastdds::dds::DataReader* status_reader,
            eprosima::fastdds::dds::DataReader* report_reader,
            eprosima::fastdds::dds::DataWriter* swap_writer);

/// "v" or "v1,...,vN" -> N values; nullopt if a token is not a number or the count is wrong.
template <std::size_t N>
std::optional<std::array<double, N>> parseList(const std::string& text) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string token;
  while (std::getline(ss, token, ',')) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (token.empty() || end != token.c_str() + token.size()) return std::nullopt;
    values.push_back(v);
  }
  if (!text.empty() && text.back() == ',') return std::nullopt;
  std::array<double, N> out{};
  if (values.size() == 1) {
    out.fill(values[0]);
  } else if (values.size() == N) {
    std::copy(values.begin(), values.end(), out.begin());
  } else {
    return std::nullopt;
  }
  return out;
}

}  // namespace quad::controller
