#pragma once

// The one start-up path of every executable: the common flags (--config --domain --profiles
// --keystore --insecure --log-level --help), logging on stderr, the system config (file or built-in defaults, the
// command-line overrides applied to the config message before its one validation), and the exit
// statuses: 0 done, 1 runtime failure, 2 bad command line or config.

#include <functional>
#include <string>
#include <vector>

#include "common/config/system_config.h"
#include "services/runtime/cli.h"

namespace quad::services {

/// Which common flags an executable takes.
struct CommonFlags {
  bool config = true;                      ///< --config FILE (system config)
  bool dds = true;                         ///< --domain N, --profiles FILE
  const char* default_log_level = "info";  ///< nullptr: no --log-level, no logger set up
};

/// The --help lines of the common flags in `flags` (--help itself included).
std::string commonFlagsHelp(const CommonFlags& flags = {});

/// A flag that changes one config field: `apply` edits the parsed config message before the
/// validation, which then checks the new value like any other. `flag` and `value` name the
/// override in the error message's source ("<file> with --duration 0.5: plant.duration_s ...").
struct ConfigOverride {
  std::string flag;
  std::string value;
  std::function<void(config::pb::SystemConfig*)> apply;
};

class Startup {
 public:
  /// `usage`: the whole --help text; the common flags are registered on args().
  Startup(std::string program, std::string usage, CommonFlags flags = {});

  /// Register the executable's own options here before parse().
  ArgParser& args() { return args_; }

  /// Parses argv (prints the usage and exits 0 on --help) and sets up the logger
  /// ("[time] [program] [level] message" on stderr). Throws UsageError.
  void parse(int argc, char** argv);

  /// The system config: --config FILE, else the built-in defaults, with `overrides` applied in
  /// order, validated once. Throws config::ConfigError naming the source and every bad field,
  /// and for a FILE that sets no field (empty or only comments: omit --config for the defaults).
  config::SystemConfig systemConfig(const std::vector<ConfigOverride>& overrides = {});
  /// The config file's text as read by systemConfig() ("" for the built-in defaults).
  const std::string& configText() const { return config_text_; }
  /// "--config" value, "" when not given.
  const std::string& configPath() const { return config_path_; }
  /// Where the config came from, for error messages: the --config path, or "<defaults>".
  std::string configSource() const { return config_path_.empty() ? "<defaults>" : config_path_; }
  /// "--domain" / "--profiles" values, "" when not given.
  const std::string& domainFlag() const { return domain_; }
  const std::string& profilesFlag() const { return profiles_; }
  /// "--keystore" value ("" when not given) and whether --insecure was given.
  const std::string& keystoreFlag() const { return keystore_; }
  bool insecureFlag() const { return insecure_; }
  const std::string& program() const { return args_.program(); }

 private:
  CommonFlags flags_;
  ArgParser args_;
  std::string config_path_, domain_, profiles_, keystore_, log_level_;
  bool insecure_ = false;
  std::string config_text_;
};

/// How an executable meets SIGINT/SIGTERM.
enum class Signals {
  kShutdown,  ///< a service: the signal-waiting thread of shutdown.h asks it to stop cleanly
  kDefault,   ///< a batch tool: the signal ends the process (the system's default action)
};

/// Runs `body` as an executable's main and returns its exit status. With Signals::kShutdown it
/// first blocks SIGINT/SIGTERM for the signal-waiting thread (shutdown.h), before any thread
/// exists. An exception out of body becomes: UsageError ->
/// "<program>: <what>" and "(see <program> --help)", status 2; config::ConfigError ->
/// "<program>: invalid config:" and the message, status 2; any other std::exception ->
/// "<program>: <what>", status 1. All on stderr.
int runMain(const std::string& program, const std::function<int()>& body,
            Signals signals = Signals::kShutdown);

}  // namespace quad::services
