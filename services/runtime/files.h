#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

namespace quad::services {

/// Creates the folder `path` and its parents if missing. Throws std::runtime_error naming the
/// path and the reason when it cannot, or when `path` exists and is not a folder.
inline void createDirectories(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw std::runtime_error("cannot create folder '" + path + "': " + ec.message());
  if (!std::filesystem::is_directory(path)) {
    throw std::runtime_error("'" + path + "' is not a folder");
  }
}

}  // namespace quad::services
