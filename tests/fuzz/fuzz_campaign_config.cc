// libFuzzer target: the campaign config parser and validator (protobuf text format). Any input
// must either parse into a validated CampaignConfig or be refused with ConfigError; any other
// exception, crash or sanitizer report is a finding. The base folder is one that does not
// exist, so that a system_config path in the input is refused unless absolute.
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/config/campaign_config.h"
#include "common/config/config_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)quad::config::parseCampaignConfig(text, "fuzz input", "/nonexistent-fuzz-base");
  } catch (const quad::config::ConfigError&) {
    // Refused with a message: the contract.
  }
  return 0;
}
