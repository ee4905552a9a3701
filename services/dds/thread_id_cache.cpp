#include "dds/thread_id_cache.hpp"

#include <dlfcn.h>
#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cstdarg>

namespace {

using SyscallFn = long (*)(long, ...);

thread_local long t_thread_id = 0;  // 0: not asked yet in this thread

SyscallFn nextSyscall() noexcept {
  static const SyscallFn next = [] {
    // The forked child's thread is a new thread: its id is asked anew.
    pthread_atfork(nullptr, nullptr, [] { t_thread_id = 0; });
    return reinterpret_cast<SyscallFn>(dlsym(RTLD_NEXT, "syscall"));
  }();
  return next;
}

}  // namespace

// The C library's syscall(long number, ...): six register-sized arguments at most, which are
// passed on as they came (the x86-64 and AArch64 calling conventions pass the first ones in
// registers whatever their number, as the C library's own syscall() reads them).
extern "C" long syscall(long number, ...) {
  if (number == SYS_gettid) {
    if (t_thread_id == 0) t_thread_id = nextSyscall()(SYS_gettid);
    return t_thread_id;
  }
  va_list args;
  va_start(args, number);
  const long a1 = va_arg(args, long), a2 = va_arg(args, long), a3 = va_arg(args, long);
  const long a4 = va_arg(args, long), a5 = va_arg(args, long), a6 = va_arg(args, long);
  va_end(args);
  return nextSyscall()(number, a1, a2, a3, a4, a5, a6);
}

namespace flexarm::dds {

bool thread_id_cache_installed() noexcept {
  return reinterpret_cast<void*>(dlsym(RTLD_DEFAULT, "syscall")) ==
         reinterpret_cast<void*>(&::syscall);
}

}  // namespace flexarm::dds
