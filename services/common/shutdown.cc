#include "common/shutdown.h"

#include <pthread.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace quad::services {
namespace {

std::atomic<bool> g_requested{false};
std::atomic<int> g_signal{0};
std::mutex g_mutex;
std::condition_variable g_cv;

void notifyAll() {
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_requested.store(true);
  }
  g_cv.notify_all();
}

}  // namespace

void Shutdown::install() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread([set]() {
    int sig = 0;
    while (sigwait(&set, &sig) == 0) {
      g_signal.store(sig);
      notifyAll();
    }
  }).detach();
}

bool Shutdown::requested() { return g_requested.load(); }

void Shutdown::request() { notifyAll(); }

bool Shutdown::waitFor(std::chrono::nanoseconds timeout) {
  std::unique_lock<std::mutex> lock(g_mutex);
  g_cv.wait_for(lock, timeout, [] { return g_requested.load(); });
  return g_requested.load();
}

int Shutdown::signalNumber() { return g_signal.load(); }

}  // namespace quad::services
