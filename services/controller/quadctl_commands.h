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
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "idl/controller_swap.h"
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
};

int runStatus(const QuadctlOptions& o, eprosima::fastdds::dds::DataReader* status_reader);
int runSwap(const QuadctlOptions& o, eprosima::fastdds::dds::DataReader* status_reader,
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
