// quad_flood: floods a DDS domain with short-lived participants, as a discovery or handshake
// flood would (a benchmark tool: docs/benchmarks.md, Participants that come and go).
//
// Every 1/--rate seconds it creates one participant through services::DdsNode (no endpoints):
// with --keystore DIR the identity of --role from that keystore (a foreign CA's keystore makes
// every one a refused handshake with each secure participant of the domain), with --insecure
// none (an unauthenticated participant, which a secure domain ignores). Each is deleted
// --lifetime seconds after its creation; at most --max-alive live at once (a creation that would
// pass it is skipped and counted). Stops after --duration seconds or on SIGINT/SIGTERM.
//
// stdout: key=value lines at exit: participants_created, creations_skipped, create_failures,
// unauthorized_participants (the refusals the flood's participants saw, summed). Exit 0, 1 if
// no participant could be created, 2 for bad usage.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <string>
#include <thread>
#include <utility>

#include <spdlog/spdlog.h>

#include "services/dds/dds_node.h"
#include "services/runtime/cli.h"
#include "services/runtime/shutdown.h"
#include "services/runtime/startup.h"
#include "services/runtime/summary.h"

namespace {

using quad::services::UsageError;
using Clock = std::chrono::steady_clock;

int run(int argc, char** argv) {
  std::string rate_text = "25", lifetime_text = "0.5", duration_text = "10", max_alive_text = "50",
              role_text = "monitor";
  const quad::services::CommonFlags common{false, true, "warn"};
  quad::services::Startup startup(
      "quad_flood",
      "quad_flood: floods a DDS domain with short-lived participants (a benchmark tool)\n"
      "usage: quad_flood [--domain N] [--profiles FILE] [--keystore DIR | --insecure]\n"
      "                  [--rate HZ] [--lifetime S] [--duration S] [--max-alive N] [--role R]\n"
      "  --rate HZ       new participants per second, (0, 1000] (default 25)\n"
      "  --lifetime S    each one is deleted S s after its creation, [0, 60] (default 0.5)\n"
      "  --duration S    flood for S s, (0, 3600] (default 10)\n"
      "  --max-alive N   at most N participants at once, [1, 1000] (default 50)\n"
      "  --role R        the keystore identity: plant, controller, monitor or operator\n"
      "                  (default monitor)\n"
      "stdout: participants_created=, creations_skipped=, create_failures=,\n"
      "unauthorized_participants= at exit. Exit 0, 1 if no participant could be created, 2 bad\n"
      "usage.\n" +
          quad::services::commonFlagsHelp(common),
      common);
  auto& args = startup.args();
  args.option("--rate", &rate_text);
  args.option("--lifetime", &lifetime_text);
  args.option("--duration", &duration_text);
  args.option("--max-alive", &max_alive_text);
  args.option("--role", &role_text);
  startup.parse(argc, argv);

  using quad::services::parseNumber;
  const double rate = parseNumber("--rate", rate_text, 0.0, 1000.0, "a rate in (0, 1000] Hz");
  if (rate <= 0.0) throw UsageError("--rate '" + rate_text + "': must be a rate in (0, 1000] Hz");
  const double lifetime_s =
      parseNumber("--lifetime", lifetime_text, 0.0, 60.0, "seconds in [0, 60]");
  const double duration_s =
      parseNumber("--duration", duration_text, 0.0, 3600.0, "seconds in (0, 3600]");
  if (duration_s <= 0.0) {
    throw UsageError("--duration '" + duration_text + "': must be seconds in (0, 3600]");
  }
  const double max_alive_d =
      parseNumber("--max-alive", max_alive_text, 1.0, 1000.0, "an integer in [1, 1000]");
  const auto max_alive = static_cast<std::size_t>(max_alive_d);
  if (static_cast<double>(max_alive) != max_alive_d) {
    throw UsageError("--max-alive '" + max_alive_text + "': must be an integer in [1, 1000]");
  }
  const auto role = quad::services::roleOfName(role_text);
  if (!role) {
    throw UsageError("--role '" + role_text + "': allowed plant, controller, monitor, operator");
  }
  const quad::services::DdsOptions options = quad::services::ddsOptions(startup, *role);

  const auto seconds = [](double s) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
  };
  struct Live {
    Clock::time_point until;
    std::unique_ptr<quad::services::DdsNode> node;
  };
  std::deque<Live> live;  // in creation order, so in order of deletion time
  uint64_t created = 0, skipped = 0, failures = 0, unauthorized = 0;
  const auto retire = [&](Live& l) {
    unauthorized += l.node->unauthorizedParticipants();
    l.node->shutdown();
    l.node.reset();
  };
  const auto period = seconds(1.0 / rate);
  const Clock::time_point end = Clock::now() + seconds(duration_s);
  Clock::time_point next = Clock::now();
  while (next < end && !quad::services::Shutdown::requested()) {
    while (!live.empty() && live.front().until <= Clock::now()) {
      retire(live.front());
      live.pop_front();
    }
    if (live.size() >= max_alive) {
      ++skipped;
    } else {
      try {
        live.push_back({Clock::now() + seconds(lifetime_s),
                        std::make_unique<quad::services::DdsNode>(
                            options, "quad_flood", quad::services::VehicleScope::every())});
        ++created;
      } catch (const std::exception& e) {
        if (failures++ == 0) spdlog::warn("cannot create a participant: {}", e.what());
      }
    }
    next += period;
    std::this_thread::sleep_until(std::min(next, end));
  }
  for (Live& l : live) retire(l);
  quad::services::KeyValueSummary summary;
  summary.count("participants_created", created)
      .count("creations_skipped", skipped)
      .count("create_failures", failures)
      .count("unauthorized_participants", unauthorized);
  summary.print(stdout);
  return created > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  return quad::services::runMain("quad_flood", [&] { return run(argc, argv); });
}
