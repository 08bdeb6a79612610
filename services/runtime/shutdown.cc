#include "services/runtime/shutdown.h"

#include <pthread.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace quad::services {
namespace {

std::atomic<bool> g_requested{false};
std::atomic<int> g_signal{0};

// Never destroyed: the detached signal thread may still be notifying while main() returns and
// static destructors run.
struct Wakeup {
  std::mutex mutex;
  std::condition_variable cv;
};
Wakeup& wakeup() {
  static Wakeup* w = new Wakeup;  // NOLINT(cppcoreguidelines-owning-memory): intentionally leaked
  return *w;
}

void notifyAll() {
  Wakeup& w = wakeup();
  std::lock_guard<std::mutex> lock(w.mutex);
  g_requested.store(true);
  w.cv.notify_all();
}

}  // namespace

void Shutdown::install() {
  wakeup();  // created before any thread can race on it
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

bool Shutdown::requested() {
  return g_requested.load();
}

void Shutdown::request() {
  notifyAll();
}

bool Shutdown::waitFor(std::chrono::nanoseconds timeout) {
  Wakeup& w = wakeup();
  std::unique_lock<std::mutex> lock(w.mutex);
  w.cv.wait_for(lock, timeout, [] { return g_requested.load(); });
  return g_requested.load();
}

int Shutdown::signalNumber() {
  return g_signal.load();
}

}  // namespace quad::services
