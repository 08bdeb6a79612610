#pragma once

#include <stdexcept>

namespace quad::config {

/// Syntax errors, unknown fields, out-of-range values and unreadable files, from every loader in
/// common/config. what() holds one line per problem, "<source>:<line>:<col>: <message>" for
/// syntax errors and "<source>: <field path> = <value>: <allowed range>" for validation errors.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace quad::config
