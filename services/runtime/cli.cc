#include "services/runtime/cli.h"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <cctype>
#include <cstdlib>
#include <iostream>
#include <stdexcept>

namespace quad::services {

ArgParser::ArgParser(std::string program, std::string usage)
    : program_(std::move(program)), usage_(std::move(usage)) {}

void ArgParser::option(const std::string& name, std::string* target) {
  options_.push_back({name, target, nullptr});
}

void ArgParser::flag(const std::string& name, bool* target) {
  options_.push_back({name, nullptr, target});
}

void ArgParser::positional(std::vector<std::string>* target) { positional_ = target; }

void ArgParser::fail(const std::string& message) const {
  std::cerr << program_ << ": " << message << "\n(see " << program_ << " --help)\n";
  std::exit(2);
}

void ArgParser::parse(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      std::cout << usage_;
      std::exit(0);
    }
    if (a.size() > 1 && a[0] == '-' && !(a.size() > 1 && (std::isdigit(a[1]) || a[1] == '.'))) {
      std::string name = a;
      std::string inline_value;
      bool has_inline = false;
      const auto eq = a.find('=');
      if (eq != std::string::npos) {
        name = a.substr(0, eq);
        inline_value = a.substr(eq + 1);
        has_inline = true;
      }
      const Option* found = nullptr;
      for (const auto& o : options_) {
        if (o.name == name) found = &o;
      }
      if (found == nullptr) fail("unknown option '" + name + "'");
      if (found->flag != nullptr) {
        if (has_inline) fail(name + " takes no value");
        *found->flag = true;
      } else {
        if (has_inline) {
          *found->value = inline_value;
        } else {
          if (i + 1 >= argc) fail(name + " needs a value");
          *found->value = argv[++i];
        }
        if (found->value->empty()) fail(name + " needs a non-empty value");
      }
      continue;
    }
    if (positional_ == nullptr) fail("unexpected argument '" + a + "'");
    positional_->push_back(a);
  }
}

void setupLogging(const std::string& service, const std::string& level) {
  const std::string l = level.empty() ? "info" : level;
  const auto parsed = spdlog::level::from_str(l);
  if (parsed == spdlog::level::off && l != "off") {
    throw std::invalid_argument("--log-level '" + l +
                                "': allowed trace, debug, info, warn, error, off");
  }
  auto logger = spdlog::stderr_logger_mt(service);
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%l] %v");
  logger->set_level(parsed);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

}  // namespace quad::services
