// quadctl: command-line client of the controller service. `status` prints the current
// ControllerStatus; `swap` asks for another control law (and optionally new weights) and waits
// until the controller has applied or rejected it.

#include <cstdio>
#include <string>
#include <vector>

#include "services/controller/quadctl_commands.h"
#include "services/dds/dds_node.h"
#include "services/runtime/startup.h"

namespace {

using quad::services::UsageError;

std::string usage() {
  return std::string(R"(usage: quadctl [common flags] [--vehicle ID] [--timeout S] status
       quadctl [common flags] [--vehicle ID] [--timeout S] swap NAME [--q LIST] [--r LIST]

Client of quad_controller over DDS.
  status            print the controller's current status (quad/controller_status) as
                    key=value lines
  swap NAME         ask the controller to run law NAME (classic or modified; the controller
                    checks it) from the next state on, and wait for its answer:
                    applied -> "applied: NAME from seq N" and the status, exit 0;
                    rejected -> "rejected: <why>" on stderr, exit 3;
                    superseded (another request arrived before this one took effect, and
                    its law is the one that applies) -> "superseded: ..." on stderr, exit 4
  --q LIST          new diagonal of Q over [phi phidot theta thetadot psi psidot]: 6
                    comma-separated values, or 1 for all six (angles > 0, rates >= 0)
  --r LIST          new diagonal of R over [u2 u3 u4]: 3 values, or 1 for all three (> 0)
                    With only one of --q/--r the other keeps the running value; with neither
                    the law keeps the running weights.
  --vehicle ID      vehicle to address (default: the config's vehicle_id, else 1)
  --timeout S       give up after S seconds, in (0, 3600] (default 5)
  --config FILE     system configuration (vehicle_id and discovery are used)
)") + quad::services::commonFlagsHelp({true, true, "warn"}) +
         R"(
Exit status: 0 done, 1 no answer within the timeout (or a runtime failure), 2 bad arguments,
3 swap rejected by the controller, 4 swap superseded by a newer request. More: docs/services.md.
)";
}

quad::controller::QuadctlOptions commandOf(const std::vector<std::string>& words,
                                           const std::string& q, const std::string& r) {
  quad::controller::QuadctlOptions o;
  if (words.empty()) throw UsageError("missing command: status or swap NAME");
  o.command = words[0];
  if (o.command == "status") {
    if (words.size() > 1) throw UsageError("status takes no argument (got '" + words[1] + "')");
    if (!q.empty() || !r.empty()) throw UsageError("--q and --r are only valid with swap");
  } else if (o.command == "swap") {
    if (words.size() < 2) throw UsageError("swap needs a controller NAME (classic or modified)");
    if (words.size() > 2) throw UsageError("swap takes one NAME (got also '" + words[2] + "')");
    o.name = words[1];
    if (o.name.size() > 32) {
      throw UsageError("swap NAME '" + o.name + "' is longer than 32 characters");
    }
    if (!q.empty() && !(o.q = quad::controller::parseList<6>(q))) {
      throw UsageError("--q '" + q + "': expected 6 comma-separated numbers, or 1 for all six");
    }
    if (!r.empty() && !(o.r = quad::controller::parseList<3>(r))) {
      throw UsageError("--r '" + r + "': expected 3 comma-separated numbers, or 1 for all three");
    }
  } else {
    throw UsageError("unknown command '" + o.command + "': allowed status, swap");
  }
  return o;
}

int run(int argc, char** argv) {
  quad::services::Startup startup("quadctl", usage(), {true, true, "warn"});
  std::string vehicle, timeout, q, r;
  std::vector<std::string> words;
  startup.args().option("--vehicle", &vehicle);
  startup.args().option("--timeout", &timeout);
  startup.args().option("--q", &q);
  startup.args().option("--r", &r);
  startup.args().positional(&words);
  startup.parse(argc, argv);

  quad::controller::QuadctlOptions o = commandOf(words, q, r);
  if (!timeout.empty()) {
    o.timeout_s = quad::services::parseNumber("--timeout", timeout, 0.0, 3600.0,
                                              "a number of seconds in (0, 3600]");
    if (o.timeout_s <= 0.0) {
      throw UsageError("--timeout '" + timeout + "': must be a number of seconds in (0, 3600]");
    }
  }
  std::vector<quad::services::ConfigOverride> overrides;
  if (!vehicle.empty()) {
    const double v = quad::services::parseNumber("--vehicle", vehicle, 0.0, 2147483647.0,
                                                 "an integer in [0, 2^31)");
    if (v != static_cast<double>(static_cast<uint32_t>(v)) ||
        vehicle.find_first_not_of("0123456789") != std::string::npos) {
      throw UsageError("--vehicle '" + vehicle + "': must be an integer in [0, 2^31)");
    }
    overrides.push_back({"--vehicle", vehicle, [v](quad::config::pb::SystemConfig* c) {
                           c->set_vehicle_id(static_cast<uint32_t>(v));
                         }});
  }
  const quad::config::SystemConfig config = startup.systemConfig(overrides);
  o.vehicle = config.vehicle_id;
  o.dds = quad::services::ddsOptions(startup, quad::services::DdsRole::kOperator, config);

  quad::services::DdsNode node(o.dds, "quadctl", quad::services::VehicleScope::of(o.vehicle));
  o.control_writers = node.controlWriters();
  auto* status_reader = node.createReader(quad::services::kControllerStatusTopic);
  // The plant's reports name the controller in command (exclusive ownership).
  auto* report_reader = node.createReader(quad::services::kPlantReportTopic);
  int status = 0;
  if (o.command == "status") {
    status = quad::controller::runStatus(o, status_reader, report_reader);
  } else {
    auto* swap_writer = node.createWriter(quad::services::kSwapRequestTopic);
    status = quad::controller::runSwap(o, status_reader, report_reader, swap_writer);
  }
  // Said on stderr (stdout carries the status lines): what was dropped or refused on the way.
  if (const uint64_t n = node.malformedSamples(); n > 0) {
    std::fprintf(stderr, "quadctl: %llu malformed controller status samples dropped\n",
                 static_cast<unsigned long long>(n));
  }
  if (const uint64_t n = node.contractMismatches(); n > 0) {
    std::fprintf(stderr, "quadctl: %llu participants of another IDL contract ignored\n",
                 static_cast<unsigned long long>(n));
  }
  // A failure with nobody discovered at all: the network, not the domain or the keystore.
  if (const std::string hint = node.aloneHint(); status != 0 && !hint.empty()) {
    std::fprintf(stderr, "quadctl: %s\n", hint.substr(2).c_str());  // without the leading "; "
  }
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain("quadctl", [&] { return run(argc, argv); });
}
