#pragma once

// A small command-line parser shared by the services: --flag VALUE options and switches,
// --help text, and errors that name the flag (exit status 2).

#include <functional>
#include <string>
#include <vector>

namespace quad::services {

class ArgParser {
 public:
  /// program: name in messages; usage: the whole --help text (printed to stdout, exit 0).
  ArgParser(std::string program, std::string usage);

  /// --name VALUE; the value is stored in *target. Repeating a flag overrides.
  void option(const std::string& name, std::string* target);
  /// --name without a value.
  void flag(const std::string& name, bool* target);
  /// Non-flag arguments, in order (e.g. quadctl's command words).
  void positional(std::vector<std::string>* target);

  /// Parses argv. On -h/--help prints usage and exits 0; on an unknown flag, a missing value or
  /// unexpected positional arguments prints "<program>: <what>" and "(see <program> --help)" to
  /// stderr and exits 2.
  void parse(int argc, char** argv);

  /// Prints "<program>: <message>" and the --help hint to stderr, exits 2.
  [[noreturn]] void fail(const std::string& message) const;

 private:
  struct Option {
    std::string name;
    std::string* value = nullptr;
    bool* flag = nullptr;
  };
  std::string program_;
  std::string usage_;
  std::vector<Option> options_;
  std::vector<std::string>* positional_ = nullptr;
};

/// Sets up spdlog's default logger for a service ("[time] [service] [level] message" on stderr)
/// with level from "trace|debug|info|warn|error|off" (default info). Throws
/// std::invalid_argument naming the allowed levels.
void setupLogging(const std::string& service, const std::string& level);

/// The flags every service shares, documented once for the --help texts.
inline constexpr const char* kCommonFlagsHelp =
    R"(  --domain N        DDS domain id in [0, 232] (default $QUAD_DDS_DOMAIN, else 0); separate
                    runs on one network must use different domains
  --profiles FILE   Fast DDS XML QoS profiles (default $QUAD_DDS_PROFILES, else the installed
                    deploy/dds/quad_qos.xml)
  --log-level L     trace, debug, info, warn, error or off (default info)
  -h, --help        this text
)";

}  // namespace quad::services
