// libFuzzer target: the experiment config parser and validator (protobuf text format). Any input
// must either parse into a validated ExperimentConfig or be refused with ConfigError; any other
// exception, crash or sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/config/config_error.h"
#include "common/config/experiment_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)quad::config::parseExperimentConfig(text, "fuzz input");
  } catch (const quad::config::ConfigError&) {
    // Refused with a message: the contract.
  }
  return 0;
}
