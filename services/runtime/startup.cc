#include "services/runtime/startup.h"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "common/config/config_error.h"
#include "services/runtime/shutdown.h"

namespace quad::services {
namespace {

void setupLogging(const std::string& program, const std::string& level) {
  const auto parsed = spdlog::level::from_str(level);
  if (parsed == spdlog::level::off && level != "off") {
    throw UsageError("--log-level '" + level + "': allowed trace, debug, info, warn, error, off");
  }
  auto logger = spdlog::stderr_logger_mt(program);
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%l] %v");
  logger->set_level(parsed);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

}  // namespace

std::string commonFlagsHelp(const CommonFlags& flags) {
  std::string help;
  if (flags.dds) {
    help +=
        "  --domain N        DDS domain id in [0, 232] (default $QUAD_DDS_DOMAIN, else 0)\n"
        "  --profiles FILE   Fast DDS XML QoS profiles (default $QUAD_DDS_PROFILES, else\n"
        "                    deploy/dds/quad_qos.xml)\n"
        "  --keystore DIR    DDS-Security keystore made by deploy/make_keystore.sh (default\n"
        "                    $QUAD_DDS_KEYSTORE); DDS-Security is on unless --insecure\n"
        "  --insecure        run without DDS-Security (also $QUAD_DDS_INSECURE=1): any\n"
        "                    participant on the domain can then read and command\n";
  }
  if (flags.default_log_level != nullptr) {
    help += "  --log-level L     trace, debug, info, warn, error or off (default " +
            std::string(flags.default_log_level) + ")\n";
  }
  help += "  -h, --help        this text\n";
  return help;
}

Startup::Startup(std::string program, std::string usage, CommonFlags flags)
    : flags_(flags), args_(std::move(program), std::move(usage)) {
  if (flags_.config) args_.option("--config", &config_path_);
  if (flags_.dds) {
    args_.option("--domain", &domain_);
    args_.option("--profiles", &profiles_);
    args_.option("--keystore", &keystore_);
    args_.flag("--insecure", &insecure_);
  }
  if (flags_.default_log_level != nullptr) args_.option("--log-level", &log_level_);
}

void Startup::parse(int argc, char** argv) {
  args_.parse(argc, argv);
  if (flags_.default_log_level != nullptr) {
    setupLogging(program(), log_level_.empty() ? flags_.default_log_level : log_level_);
  }
}

config::SystemConfig Startup::systemConfig(const std::vector<ConfigOverride>& overrides) {
  std::string source = configSource();
  config_text_ = config_path_.empty() ? "" : config::readSystemConfigFile(config_path_);
  config::pb::SystemConfig msg = config::parseSystemConfigText(config_text_, source);
  // A file that sets nothing is a mistake (a wrong or emptied file), not a request for the
  // defaults: those are what running without --config means.
  if (!config_path_.empty() && msg.ByteSizeLong() == 0) {
    throw config::ConfigError(config_path_ +
                              ": sets no field (empty, or only comments): give the fields to "
                              "change, or omit --config to run on the built-in defaults");
  }
  for (std::size_t i = 0; i < overrides.size(); ++i) {
    source += (i == 0 ? " with " : ", ") + overrides[i].flag + " " + overrides[i].value;
    overrides[i].apply(&msg);
  }
  return config::validateSystemConfig(msg, source);
}

int runMain(const std::string& program, const std::function<int()>& body, Signals signals) {
  if (signals == Signals::kShutdown) Shutdown::install();
  try {
    return body();
  } catch (const UsageError& e) {
    std::cerr << program << ": " << e.what() << "\n(see " << program << " --help)\n";
    return 2;
  } catch (const config::ConfigError& e) {
    std::cerr << program << ": invalid config:\n" << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace quad::services
