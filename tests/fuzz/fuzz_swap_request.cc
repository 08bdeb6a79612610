// libFuzzer target: the controller's swap-request validation (ControlLoop::requestSwap, the
// supervisor path every quad/swap_request sample reaches), followed by one control-path step so
// that an accepted law is also installed and run. The input is read as a request: law name,
// whether weights come with it, and the nine weight diagonals as raw doubles (any bit pattern:
// NaN, infinities, denormals, negative). Contract: requestSwap never throws; a rejection carries a
// message; after any sequence of requests the running law still answers a hover state with a
// finite control.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include "common/config/system_config.h"
#include "services/controller/control_loop.h"

namespace {

using quad::controller::ControlLoop;
using quad::controller::SwapOutcome;
using quad::controller::WeightDiagonals;

class Input {
 public:
  Input(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  double real() {
    uint64_t bits = 0;
    for (int i = 0; i < 8; ++i) bits = (bits << 8) | byte();
    double v = 0.0;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  std::string text(size_t max) {
    const size_t n = std::min<size_t>(byte(), max);
    std::string s;
    for (size_t i = 0; i < n; ++i) s.push_back(static_cast<char>(byte()));
    return s;
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "swap-request contract violated: %s\n", what);
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const quad::config::SystemConfig config = quad::config::defaultSystemConfig();
  // One loop for the whole run, like one controller receiving request after request.
  static ControlLoop loop(config.params, config.controller.altitude,
                          quad::control::ControllerKind::kClassic,
                          WeightDiagonals{config.controller.q_diag, config.controller.r_diag});
  static uint64_t request_id = 0;
  static uint64_t seq = 0;

  Input in(data, size);
  // Names: mostly the two valid ones, sometimes arbitrary bytes.
  const uint8_t selector = in.byte();
  std::string name = selector % 3 == 0 ? "classic" : selector % 3 == 1 ? "modified" : in.text(64);
  std::optional<WeightDiagonals> weights;
  if ((in.byte() & 1) != 0) {
    WeightDiagonals w;
    for (double& q : w.first) q = in.real();
    for (double& r : w.second) r = in.real();
    weights = w;
  }
  const SwapOutcome o = loop.requestSwap(++request_id, name, weights);
  if (o.result == SwapOutcome::Result::kRejected) check(!o.message.empty(), "rejection names why");

  quad::controller::StepResult result;
  const quad::model::State hover = quad::model::State::Zero();
  check(loop.step(++seq, hover, &result), "the running law answers the hover state");
  check(result.u.allFinite(), "the control is finite");
  return 0;
}
