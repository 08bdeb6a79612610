#include "services/dds/pending_authentications.h"

#include <stdexcept>

namespace quad::services {

PendingAuthentications::PendingAuthentications(std::size_t capacity) : capacity_(capacity) {
  if (capacity_ == 0) throw std::invalid_argument("PendingAuthentications: capacity must be >= 1");
}

void PendingAuthentications::discovered(const WriterId& participant) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (pending_.count(participant) != 0) return;
  if (pending_.size() >= capacity_) {
    ++untracked_;
    return;
  }
  pending_.insert(participant);
}

void PendingAuthentications::ended(const WriterId& participant) {
  std::lock_guard<std::mutex> lock(mutex_);
  pending_.erase(participant);
}

bool PendingAuthentications::left(const WriterId& participant) {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_.erase(participant) != 0;
}

std::size_t PendingAuthentications::pending() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pending_.size();
}

uint64_t PendingAuthentications::untracked() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return untracked_;
}

}  // namespace quad::services
