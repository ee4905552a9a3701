// LogRelay: what a growing file gains reaches the stream, whole lines while it runs.
#include "run/log_relay.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace fs = std::filesystem;
using flexarm::run::LogRelay;

namespace {

// The contents of a tmpfile() stream.
std::string contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string out;
  char buf[256];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
  std::fseek(f, 0, SEEK_END);
  return out;
}

void append(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::app) << text << std::flush;
}

}  // namespace

TEST(LogRelay, CopiesWholeLinesFromTheEndItFoundAndTheRestAtStop) {
  const fs::path log = fs::path(::testing::TempDir()) / "log_relay_existing.log";
  std::ofstream(log) << "of an earlier run\n";
  std::FILE* to = std::tmpfile();
  ASSERT_NE(to, nullptr);
  {
    LogRelay relay(log, to, std::chrono::hours(1));  // its thread copies nothing in this test
    append(log, "trial 0 of 2\ntrial 1 of");
    EXPECT_EQ(relay.pump(), 13u);  // "trial 0 of 2\n": the unfinished line waits
    EXPECT_EQ(contents(to), "trial 0 of 2\n");
    append(log, " 2\n");
    EXPECT_EQ(relay.pump(), 13u);
    append(log, "giving up");
    relay.stop();  // the unfinished last line too
    EXPECT_EQ(relay.pump(), 0u);
  }
  EXPECT_EQ(contents(to), "trial 0 of 2\ntrial 1 of 2\ngiving up");
  std::fclose(to);
}

TEST(LogRelay, FollowsAFileCreatedLaterOnItsThread) {
  const fs::path log = fs::path(::testing::TempDir()) / "log_relay_later.log";
  fs::remove(log);
  std::FILE* to = std::tmpfile();
  ASSERT_NE(to, nullptr);
  LogRelay relay(log, to, std::chrono::milliseconds(5));
  append(log, "all services up\n");
  // The thread copies it within its period; 5 s allows for a loaded machine.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (contents(to).empty() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  relay.stop();
  EXPECT_EQ(contents(to), "all services up\n");
  std::fclose(to);
}

// With a prefix every line copied begins with it, also a line finished by a later pump and
// the unfinished last line copied at stop().
TEST(LogRelay, PrefixesEveryLineOnce) {
  const fs::path log = fs::path(::testing::TempDir()) / "log_relay_prefix.log";
  fs::remove(log);
  std::FILE* to = std::tmpfile();
  ASSERT_NE(to, nullptr);
  {
    LogRelay relay(log, to, std::chrono::hours(1), "[rig 2] ");
    append(log, "trial 0 of 2\ntrial 1\n");
    EXPECT_EQ(relay.pump(), 21u);  // bytes of the file, not of the prefixed copy
    append(log, "giving up");
    relay.stop();
  }
  EXPECT_EQ(contents(to), "[rig 2] trial 0 of 2\n[rig 2] trial 1\n[rig 2] giving up");
  std::fclose(to);
}
