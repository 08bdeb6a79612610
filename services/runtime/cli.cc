#include "services/runtime/cli.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <iostream>

namespace quad::services {

ArgParser::ArgParser(std::string program, std::string usage)
    : program_(std::move(program)), usage_(std::move(usage)) {}

void ArgParser::option(const std::string& name, std::string* target) {
  options_.push_back({name, target, nullptr});
}

void ArgParser::flag(const std::string& name, bool* target) {
  options_.push_back({name, nullptr, target});
}

void ArgParser::positional(std::vector<std::string>* target) {
  positional_ = target;
}

void ArgParser::fail(const std::string& message) const {
  throw UsageError(message);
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
      if (found == nullptr) fail("unknown argument '" + name + "'");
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

double parseNumber(const std::string& flag, const std::string& text, double min, double max,
                   const std::string& rule) {
  std::size_t used = 0;
  double value = std::nan("");
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(value) || value < min || value > max) {
    throw UsageError(flag + " '" + text + "': must be " + rule);
  }
  return value;
}

}  // namespace quad::services
