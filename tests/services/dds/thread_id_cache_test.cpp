// thread_id_cache.cpp's syscall(): SYS_gettid gives the kernel's thread id (gettid(), which
// the C library answers without syscall()) in every thread and in a forked child, and every
// other system call goes through unchanged.
#include "dds/thread_id_cache.hpp"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <thread>
#include <vector>

namespace flexarm::dds {
namespace {

TEST(ThreadIdCache, IsTheSyscallOfThisProgram) { EXPECT_TRUE(thread_id_cache_installed()); }

TEST(ThreadIdCache, GettidIsTheKernelsInEveryThread) {
  EXPECT_EQ(syscall(SYS_gettid), static_cast<long>(gettid()));
  EXPECT_EQ(syscall(SYS_gettid), static_cast<long>(gettid())) << "asked again: the cache";
  std::vector<long> cached(4), kernel(4);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < cached.size(); ++i)
    threads.emplace_back([&, i] {
      cached[i] = syscall(SYS_gettid);
      kernel[i] = gettid();
    });
  for (std::thread& t : threads) t.join();
  for (std::size_t i = 0; i < cached.size(); ++i) {
    EXPECT_EQ(cached[i], kernel[i]) << "thread " << i;
    EXPECT_NE(cached[i], static_cast<long>(gettid())) << "not the main thread's";
  }
}

TEST(ThreadIdCache, AForkedChildGetsItsOwnThreadId) {
  ASSERT_EQ(syscall(SYS_gettid), static_cast<long>(gettid()));  // cached in the parent
  const pid_t child = fork();
  ASSERT_GE(child, 0) << std::strerror(errno);
  if (child == 0) _exit(syscall(SYS_gettid) == static_cast<long>(gettid()) ? 0 : 1);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the child saw its parent's cached thread id";
}

TEST(ThreadIdCache, OtherSystemCallsPassThroughWithTheirArguments) {
  EXPECT_EQ(syscall(SYS_getpid), static_cast<long>(getpid()));
  int fds[2];
  ASSERT_EQ(syscall(SYS_pipe2, fds, O_CLOEXEC), 0);
  const char text[] = "flexarm";
  EXPECT_EQ(syscall(SYS_write, fds[1], text, sizeof text), static_cast<long>(sizeof text));
  char back[sizeof text] = {};
  EXPECT_EQ(syscall(SYS_read, fds[0], back, sizeof back), static_cast<long>(sizeof back));
  EXPECT_STREQ(back, text);
  // Errors come back as the C library's syscall() gives them: -1 and errno.
  errno = 0;
  EXPECT_EQ(syscall(SYS_close, -1), -1);
  EXPECT_EQ(errno, EBADF);
  close(fds[0]);
  close(fds[1]);
}

}  // namespace
}  // namespace flexarm::dds
