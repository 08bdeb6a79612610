// ThreadSanitizer builds only (CMAKE_BUILD_TYPE=Tsan): makes the timed locks of the
// uninstrumented Fast DDS library visible to ThreadSanitizer.
//
// Fast DDS takes many of its mutexes (each RTPS writer's and reader's, for example) with
// std::timed_mutex::try_lock_until, which libstdc++ 12 implements with pthread_mutex_clocklock.
// GCC 12's libtsan intercepts pthread_mutex_timedlock and pthread_cond_clockwait but not
// pthread_mutex_clocklock, so ThreadSanitizer saw only the unlock of such a lock ("unlock of an
// unlocked mutex") and none of the ordering it gives: what the lock protects looked unprotected.
// This wrapper calls the real function (dlsym RTLD_NEXT) between the annotations of a try-lock,
// keyed by the mutex address as ThreadSanitizer's own pthread interceptors are, so a lock taken
// with a deadline orders what it protects as one taken with pthread_mutex_lock.
//
// Linked into every executable of the Tsan build (the top CMakeLists.txt); the dynamic linker
// binds libfastrtps's references to these definitions before libc's.

#include <dlfcn.h>
#include <pthread.h>
#include <sanitizer/tsan_interface.h>
#include <time.h>

#include <cstdio>
#include <cstdlib>

namespace {

template <class Fn>
Fn realFunction(const char* name) {
  void* f = ::dlsym(RTLD_NEXT, name);
  if (f == nullptr) {
    std::fprintf(stderr, "tsan_timed_locks: %s not found after this library\n", name);
    std::abort();
  }
  return reinterpret_cast<Fn>(f);
}

}  // namespace

extern "C" {

int pthread_mutex_clocklock(pthread_mutex_t* mutex, clockid_t clock,
                            const struct timespec* abstime) {
  using Fn = int (*)(pthread_mutex_t*, clockid_t, const struct timespec*);
  static const Fn real = realFunction<Fn>("pthread_mutex_clocklock");
  __tsan_mutex_pre_lock(mutex, __tsan_mutex_try_lock);
  const int rc = real(mutex, clock, abstime);
  __tsan_mutex_post_lock(
      mutex, rc == 0 ? __tsan_mutex_try_lock : __tsan_mutex_try_lock | __tsan_mutex_try_lock_failed,
      0);
  return rc;
}

}  // extern "C"
