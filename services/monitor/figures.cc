#include "services/monitor/figures.h"

#include "common/control/controller.h"

namespace quad::monitor {
namespace {

constexpr std::array<FigureInfo, kFigureCount> kFigures = {{
    {"loop", "loop latency (plant steady clock)", false},
    {"ctl_ow_plant*", "control one-way @plant", true},
    {"state_ow_ctl*", "state one-way @controller", true},
    {"state_ow_mon*", "state one-way @monitor", true},
    {"ctl_ow_mon*", "control one-way @monitor", true},
    {"solve", "solve time (controller steady clock)", false},
    {"to_ctl", "one-way plant->controller (clock offset removed)", false},
    {"to_plant", "one-way controller->plant (clock offset removed)", false},
}};

}  // namespace

const FigureInfo& figureInfo(Figure figure) {
  return kFigures.at(static_cast<std::size_t>(figure));
}

const char* controllerName(int controller) {
  return control::toString(contract::lawFromCode(static_cast<uint32_t>(lawIndex(controller)))
                               .value_or(control::ControllerKind::kClassic));
}

int controllerIndex(const std::string& name) {
  for (int c = 0; c < contract::kLawCount; ++c) {
    if (name == controllerName(c)) return c;
  }
  return -1;
}

void VehicleFigures::record(int controller, Figure figure, int64_t value_ns) {
  const std::size_t c = lawIndex(controller);
  const auto f = static_cast<std::size_t>(figure);
  total[c][f].record(value_ns);
  window[c][f].record(value_ns);
}

void VehicleFigures::attribute(int controller) {
  by_law[lawIndex(controller)] += counters - attributed;
  attributed = counters;
}

void VehicleFigures::startWindow() {
  window_start = counters;
  for (auto& per_law : window) {
    for (auto& h : per_law) h.reset();
  }
}

}  // namespace quad::monitor
