// flexarm-run's account of a service that cannot go on: how it ended, the last error line of
// its log, and --service-args.
#include "run/service_failure.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace fs = std::filesystem;
using flexarm::run::Exit;
using flexarm::run::lastErrorLine;
using flexarm::run::parseServiceArgs;

namespace {

fs::path writeLog(const std::string& name, const std::string& text) {
  const fs::path p = fs::path(::testing::TempDir()) / ("service_failure_" + name + ".log");
  std::ofstream(p) << text;
  return p;
}

const std::vector<std::string> kServices = {"recorder", "learner", "supervisor"};

}  // namespace

TEST(DescribeExit, StatusOrSignal) {
  EXPECT_EQ(flexarm::run::describeExit(Exit{"learner", 2, 0}), "exit status 2");
  EXPECT_EQ(flexarm::run::describeExit(Exit{"learner", 137, 9}), "signal 9 (SIGKILL)");
  EXPECT_EQ(flexarm::run::describeExit(Exit{"learner", 143, 15}), "signal 15 (SIGTERM)");
}

TEST(LastErrorLine, TheLastLineAtErrorOrCritical) {
  const fs::path log = writeLog("levels",
                                "12:00:00.001 learner[41] info learner up\n"
                                "12:00:00.002 learner[41] error first error\n"
                                "12:00:00.003 learner[41] critical learner failed: boom\n"
                                "12:00:00.004 learner[41] warning not an error\n"
                                "12:00:00.005 learner[41] info the last line\n");
  EXPECT_EQ(lastErrorLine(log), "12:00:00.003 learner[41] critical learner failed: boom");
}

TEST(LastErrorLine, WithoutAnErrorTheLastLine) {
  const fs::path log = writeLog("no_error",
                                "12:00:00.001 learner[41] info learner up\n"
                                "12:00:00.002 learner[41] info trial 3 stored\n\n  \n");
  EXPECT_EQ(lastErrorLine(log), "12:00:00.002 learner[41] info trial 3 stored");
  // "error" in the text of an info line is not the level.
  const fs::path text = writeLog("error_word", "12:00:00.001 learner[41] info error count 0\n"
                                               "12:00:00.002 learner[41] info done\n");
  EXPECT_EQ(lastErrorLine(text), "12:00:00.002 learner[41] info done");
}

TEST(LastErrorLine, ABadCommandLineIsTheLineAboveCli11sHint) {
  const fs::path log = writeLog("cli", "The following argument was not expected: --no-such-flag\n"
                                       "Run with --help for more information.\n");
  EXPECT_EQ(lastErrorLine(log), "The following argument was not expected: --no-such-flag");
}

TEST(LastErrorLine, FailurePrefixesCountAsErrors) {
  const fs::path log =
      writeLog("supervisor",
               "all services up; starting trial 0 of 20\n"
               "12:00:01.000 supervisor[7] error could not publish\n"
               "giving up: trial 3: no trial record after 10 s (after 4 attempts)\n"
               "12:00:02.000 supervisor[7] warning not every reader acknowledged\n");
  EXPECT_EQ(lastErrorLine(log, {"giving up: "}),
            "giving up: trial 3: no trial record after 10 s (after 4 attempts)");
  EXPECT_EQ(lastErrorLine(log), "12:00:01.000 supervisor[7] error could not publish");
}

TEST(LastErrorLine, ReadsFromTheGivenOffset) {
  const std::string old = "12:00:00.001 learner[41] error of an earlier run\n";
  const fs::path log = writeLog("offset", old + "12:00:09.000 learner[52] info this run\n");
  EXPECT_EQ(lastErrorLine(log, {}, old.size()), "12:00:09.000 learner[52] info this run");
  EXPECT_EQ(lastErrorLine(log, {}, 0), "12:00:00.001 learner[41] error of an earlier run");
  // An offset past the end (the log was replaced): the whole file.
  EXPECT_EQ(lastErrorLine(log, {}, 1u << 20), "12:00:00.001 learner[41] error of an earlier run");
}

TEST(LastErrorLine, MissingOrEmptyLogIsEmpty) {
  EXPECT_EQ(lastErrorLine(fs::path(::testing::TempDir()) / "service_failure_absent.log"), "");
  EXPECT_EQ(lastErrorLine(writeLog("empty", "")), "");
}

TEST(ParseServiceArgs, SplitsAtBlanks) {
  const auto a = parseServiceArgs("learner=--security-dir  /nowhere --log-level debug", kServices);
  EXPECT_EQ(a.service, "learner");
  EXPECT_EQ(a.args, (std::vector<std::string>{"--security-dir", "/nowhere", "--log-level",
                                              "debug"}));
  // '=' inside ARGS belongs to the arguments.
  EXPECT_EQ(parseServiceArgs("recorder=--db=x.db", kServices).args,
            std::vector<std::string>{"--db=x.db"});
}

TEST(ParseServiceArgs, RefusesWhatItCannotUseNamingIt) {
  const auto message = [](const std::string& text) {
    try {
      (void)parseServiceArgs(text, kServices);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(message("learner"), "--service-args 'learner': expected SERVICE=ARGS");
  EXPECT_EQ(message("lerner=--x"),
            "--service-args 'lerner=--x': unknown service 'lerner' (one of recorder, learner, "
            "supervisor)");
  EXPECT_EQ(message("learner=  "), "--service-args 'learner=  ': no arguments after '='");
  EXPECT_EQ(message("=--x"), "--service-args '=--x': unknown service '' (one of recorder, "
                             "learner, supervisor)");
}
