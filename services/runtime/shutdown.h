#pragma once

#include <chrono>
#include <csignal>

namespace quad::services {

/// SIGINT / SIGTERM handling for a service: install() blocks both signals in the calling thread
/// (so in every thread created after it, DDS's included) and starts one thread that waits for
/// them with sigwait. A signal then sets the flag and wakes waitFor(); nothing runs inside a
/// signal handler. Call install() first thing in main, before any thread exists.
class Shutdown {
 public:
  static void install();
  /// True once SIGINT/SIGTERM arrived or request() was called.
  static bool requested();
  /// Asks for shutdown from inside the process (e.g. the plant's run finished).
  static void request();
  /// Sleeps until shutdown is requested or the timeout passes; returns requested().
  static bool waitFor(std::chrono::nanoseconds timeout);
  /// The signal that asked for shutdown (0 for request() or none yet).
  static int signalNumber();
};

}  // namespace quad::services
