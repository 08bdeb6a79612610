#pragma once

// The command-line parser of every executable: --flag VALUE (or --flag=VALUE) options, switches,
// positional words, --help; errors are UsageError, which runMain (startup.h) turns into
// "<program>: <what>", the --help hint and exit status 2.

#include <stdexcept>
#include <string>
#include <vector>

namespace quad::services {

/// A bad command line. what() names the flag and what is allowed.
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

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

  /// Parses argv. On -h/--help prints the usage and exits 0. Throws UsageError on an unknown
  /// flag, a missing or empty value, or positional arguments nobody takes.
  void parse(int argc, char** argv);

  /// Throws UsageError(message).
  [[noreturn]] void fail(const std::string& message) const;

  const std::string& program() const { return program_; }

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

/// The whole of `text` as a finite number; throws UsageError "<flag> '<text>': must be <rule>"
/// when it is not one or lies outside [min, max].
double parseNumber(const std::string& flag, const std::string& text, double min, double max,
                   const std::string& rule);

}  // namespace quad::services
