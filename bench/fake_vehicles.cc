// fake_vehicles: publishes samples of many vehicle ids on the four topics the monitor reads
// (docs/benchmarks.md, Monitor memory per vehicle; bench/monitor_memory.sh runs it).
//   fake_vehicles --domain N [--ids K] [--rounds R]
// K distinct ids per topic (state 1000.., control 2000.., status 3000.., report 4000..), R samples
// of each 20 ms apart, once a reader of each topic is matched (up to 20 s). Exit 0, 1 if no
// reader matched, 2 on bad arguments.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>

#include "idl/control_command.h"
#include "idl/controller_swap.h"
#include "idl/plant_report.h"
#include "idl/vehicle_state.h"
#include "services/dds/dds_node.h"
#include "services/runtime/cli.h"
#include "services/runtime/startup.h"

namespace {

using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;

constexpr const char* kUsage = R"(usage: fake_vehicles --domain N [--ids K] [--rounds R]

Publishes R samples (20 ms apart) for each of K vehicle ids on each of quad/vehicle_state,
quad/control_command, quad/controller_status and quad/plant_report (distinct ids per topic:
4 K fake vehicles), once a reader of each is matched.

  --domain N   DDS domain id in [0, 232]
  --ids K      ids per topic, in [1, 1000] (default 10)
  --rounds R   samples per id, in [1, 100000] (default 20)
)";

int run(int argc, char** argv) {
  quad::services::Startup startup("fake_vehicles", kUsage, {false, true, "warn"});
  std::string ids_flag = "10", rounds_flag = "20";
  startup.args().option("--ids", &ids_flag);
  startup.args().option("--rounds", &rounds_flag);
  startup.parse(argc, argv);
  auto integer = [](const char* flag, const std::string& text, double max) {
    const std::string rule = "an integer in [1, " + std::to_string(static_cast<long>(max)) + "]";
    const double v = quad::services::parseNumber(flag, text, 1, max, rule);
    if (v != std::floor(v)) {
      throw quad::services::UsageError(std::string(flag) + " '" + text + "': must be " + rule);
    }
    return static_cast<unsigned>(v);
  };
  const unsigned ids = integer("--ids", ids_flag, 1000);
  const unsigned rounds = integer("--rounds", rounds_flag, 100000);
  quad::services::DdsNode node(quad::services::ddsOptions(startup, quad::services::DdsRole::kPlant),
                               "fake_vehicles", quad::services::VehicleScope::every());
  fdds::DataWriter* writers[4] = {node.createWriter(quad::services::kVehicleStateTopic),
                                  node.createWriter(quad::services::kControlCommandTopic),
                                  node.createWriter(quad::services::kControllerStatusTopic),
                                  node.createWriter(quad::services::kPlantReportTopic)};
  const auto end = std::chrono::steady_clock::now() + 20s;
  for (int matched = 0; matched < 4;) {
    if (std::chrono::steady_clock::now() > end) {
      std::fprintf(stderr, "fake_vehicles: no reader of every topic within 20 s\n");
      return 1;
    }
    std::this_thread::sleep_for(20ms);
    matched = 0;
    for (auto* w : writers) {
      fdds::PublicationMatchedStatus st;
      w->get_publication_matched_status(st);
      matched += st.current_count > 0 ? 1 : 0;
    }
  }
  std::this_thread::sleep_for(500ms);
  quad::msg::VehicleState state;
  quad::msg::ControlCommand control;
  quad::msg::ControllerStatus status;
  quad::msg::PlantReport report;
  status.active_controller("classic");
  for (unsigned k = 0; k < rounds; ++k) {
    for (unsigned v = 0; v < ids; ++v) {
      state.vehicle_id(1000 + v);
      state.seq(k);
      writers[0]->write(&state);
      control.vehicle_id(2000 + v);
      control.state_seq(k);
      writers[1]->write(&control);
      status.vehicle_id(3000 + v);
      writers[2]->write(&status);
      report.vehicle_id(4000 + v);
      report.report_index(k);
      writers[3]->write(&report);
    }
    std::this_thread::sleep_for(20ms);
  }
  std::this_thread::sleep_for(1s);  // best effort: let the last samples go out
  node.shutdown();
  std::printf("ids_per_topic=%u\nrounds=%u\n", ids, rounds);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain(
      "fake_vehicles", [&] { return run(argc, argv); }, quad::services::Signals::kDefault);
}
