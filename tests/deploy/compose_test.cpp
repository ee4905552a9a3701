// deploy/: the compose files are valid for Debian's docker-compose (`docker-compose config`
// parses and interpolates them without an engine), every service runs a binary that this
// build produces (or fast-discovery-server, from fastdds-tools), with files and profiles that
// exist, and the Dockerfile copies every source folder the build needs.
#include <gtest/gtest.h>

#include <unistd.h>
#include <yaml-cpp/yaml.h>
#include <algorithm>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const std::string kDeploy = FLEXARM_SOURCE_DIR "/deploy";

struct Result {
  int status = -1;
  std::string out;
};

Result run(const std::string& cmd) {
  Result r;
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.out.append(buf, n);
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

bool haveDockerCompose() { return run("command -v docker-compose").status == 0; }

std::string readFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `docker-compose config` of the given files, with the FLEXARM_* settings unset so that the
// defaults written in the files are what is checked.
YAML::Node composeConfig(const std::vector<std::string>& files, std::string& log) {
  std::string cmd =
      "cd " + kDeploy +
      " && env -u FLEXARM_DOMAIN -u FLEXARM_PARTICIPANT_PROFILE "
      "-u FLEXARM_DISCOVERY_SERVER -u FLEXARM_INTERFACE -u FLEXARM_CONFIG "
      "-u FLEXARM_CLOCK -u FLEXARM_RESULTS -u FLEXARM_IMAGE "
      "-u FLEXARM_MONITOR_PROFILE -u FLEXARM_DISCOVERY_LISTEN -u FLEXARM_DISCOVERY_PORT "
      "docker-compose";
  for (const std::string& f : files) cmd += " -f " + f;
  cmd += " config";
  const Result r = run(cmd);
  log = r.out;
  if (r.status != 0) return YAML::Node();
  return YAML::Load(r.out);
}

std::set<std::string> participantProfiles() {
  const std::string xml = readFile(kDeploy + "/profiles/flexarm.xml");
  std::set<std::string> names;
  const std::regex re("<participant profile_name=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), re); it != std::sregex_iterator();
       ++it) {
    names.insert((*it)[1]);
  }
  return names;
}

// An image path /opt/flexarm/deploy/... is the source tree's deploy/...
fs::path sourceOf(const std::string& image_path) {
  const std::string prefix = "/opt/flexarm/deploy/";
  if (image_path.rfind(prefix, 0) != 0) return {};
  return fs::path(kDeploy) / image_path.substr(prefix.size());
}

void checkServices(const YAML::Node& config, const std::string& which) {
  SCOPED_TRACE(which);
  ASSERT_TRUE(config["services"].IsMap());
  const std::set<std::string> profiles = participantProfiles();
  for (const auto& entry : config["services"]) {
    const std::string name = entry.first.as<std::string>();
    SCOPED_TRACE("service " + name);
    const YAML::Node s = entry.second;
    ASSERT_TRUE(s["command"].IsSequence() && s["command"].size() > 0);
    std::vector<std::string> argv;
    for (const auto& a : s["command"]) argv.push_back(a.as<std::string>());
    const std::string& exe = argv[0];
    if (exe == "fast-discovery-server") {
      EXPECT_EQ(run("command -v fast-discovery-server").status, 0)
          << "fast-discovery-server (fastdds-tools) is not installed";
    } else {
      EXPECT_EQ(exe.rfind("flexarm-", 0), 0u) << exe;
      const fs::path bin = fs::path(FLEXARM_BIN_DIR) / exe;
      EXPECT_TRUE(fs::exists(bin) && access(bin.c_str(), X_OK) == 0)
          << exe << " is not a binary of this build (" << bin << ")";
    }
    // Files the command names inside the image come from deploy/.
    for (std::size_t i = 0; i + 1 < argv.size(); ++i) {
      if (argv[i] == "--config") {
        EXPECT_TRUE(fs::exists(sourceOf(argv[i + 1]))) << argv[i + 1];
      }
      if (argv[i] == "-x") {
        const std::string& arg = argv[i + 1];
        const std::size_t at = arg.find('@');
        ASSERT_NE(at, std::string::npos) << arg;
        const fs::path xml = sourceOf(arg.substr(at + 1));
        ASSERT_TRUE(fs::exists(xml)) << arg;
        EXPECT_NE(readFile(xml).find("profile_name=\"" + arg.substr(0, at) + "\""),
                  std::string::npos)
            << arg;
      }
    }
    // The participant profile it is given exists.
    if (s["environment"]["FLEXARM_PARTICIPANT_PROFILE"]) {
      const std::string p = s["environment"]["FLEXARM_PARTICIPANT_PROFILE"].as<std::string>();
      EXPECT_EQ(profiles.count(p), 1u) << "participant profile " << p;
    }
    // Shared memory needs the host's IPC namespace along with its network.
    EXPECT_EQ(s["network_mode"].as<std::string>(""), "host");
    EXPECT_EQ(s["ipc"].as<std::string>(""), "host");
  }
}

TEST(DeployCompose, BaseFileIsValidAndEveryServiceRunsABuiltBinary) {
  if (!haveDockerCompose()) GTEST_SKIP() << "docker-compose is not installed (tools/lab deps)";
  std::string log;
  const YAML::Node config = composeConfig({"docker-compose.yml"}, log);
  ASSERT_TRUE(config) << log;
  checkServices(config, "docker-compose.yml");
  // One service per process, and the discovery server.
  for (const char* s : {"discovery", "plant", "controller", "estimator", "supervisor", "learner",
                        "recorder", "bridge", "monitor"}) {
    EXPECT_TRUE(config["services"][s]) << s;
  }
  for (const char* s : {"plant", "controller", "estimator"}) {
    bool nice = false;
    for (const auto& c : config["services"][s]["cap_add"])
      nice |= c.as<std::string>() == "SYS_NICE";
    EXPECT_TRUE(nice) << s << " may not raise its scheduling priority";
  }
  // Without profiles everything but the monitor starts.
  EXPECT_FALSE(config["services"]["learner"]["profiles"]);
  // A failed service is restarted, except the supervisor (a new one would begin the
  // experiment again) and the interactive monitor.
  for (const auto& entry : config["services"]) {
    const std::string name = entry.first.as<std::string>();
    const bool restarted = name != "supervisor" && name != "monitor";
    EXPECT_EQ(entry.second["restart"].as<std::string>("no"), restarted ? "on-failure" : "no")
        << name;
  }
  // The restarted learner resumes from its state, kept on the results volume with run.db.
  std::vector<std::string> learner;
  for (const auto& a : config["services"]["learner"]["command"])
    learner.push_back(a.as<std::string>());
  const auto at = std::find(learner.begin(), learner.end(), "--state-dir");
  ASSERT_NE(at, learner.end());
  ASSERT_NE(at + 1, learner.end());
  EXPECT_EQ(at[1].rfind("/var/lib/flexarm/results/", 0), 0u) << at[1];
  ASSERT_TRUE(config["services"]["learner"]["volumes"].IsSequence());
}

TEST(DeployCompose, RemoteLearnerOverrideMovesLearnerAndRecorderOnly) {
  if (!haveDockerCompose()) GTEST_SKIP() << "docker-compose is not installed (tools/lab deps)";
  std::string log;
  const YAML::Node config =
      composeConfig({"docker-compose.yml", "docker-compose.remote-learner.yml"}, log);
  ASSERT_TRUE(config) << log;
  checkServices(config, "with docker-compose.remote-learner.yml");
  for (const auto& entry : config["services"]) {
    const std::string name = entry.first.as<std::string>();
    const YAML::Node p = entry.second["profiles"];
    if (name == "learner" || name == "recorder") {
      ASSERT_TRUE(p.IsSequence()) << name;
      EXPECT_EQ(p[0].as<std::string>(), "learner-host") << name;
    } else if (name != "monitor") {
      EXPECT_FALSE(p) << name << " would not start on the rig's PC";
    }
  }
}

TEST(DeployCompose, ABrokenFileIsRejected) {
  // The validation can fail: a service without an image or build is refused.
  if (!haveDockerCompose()) GTEST_SKIP() << "docker-compose is not installed (tools/lab deps)";
  const fs::path dir = fs::path(::testing::TempDir()) / "flexarm_compose_broken";
  fs::create_directories(dir);
  std::ofstream(dir / "docker-compose.yml") << "version: \"3.9\"\nservices:\n  plant:\n"
                                               "    command: [\"flexarm-plant\"]\n";
  const Result r = run("cd " + dir.string() + " && docker-compose config");
  EXPECT_NE(r.status, 0) << r.out;
}

TEST(DeployDockerfile, CopiesEverySourceFolderTheBuildAddsAndUsesTheProjectsPackages) {
  const std::string dockerfile = readFile(kDeploy + "/Dockerfile");
  const std::string cmake = readFile(FLEXARM_SOURCE_DIR "/CMakeLists.txt");
  ASSERT_FALSE(dockerfile.empty());
  EXPECT_NE(dockerfile.find("FROM debian:bookworm AS build"), std::string::npos);
  EXPECT_NE(dockerfile.find("FROM debian:bookworm-slim AS runtime"), std::string::npos);
  EXPECT_NE(dockerfile.find("tools/lab deps"), std::string::npos);
  EXPECT_NE(dockerfile.find("-DFLEXARM_BUILD_TESTS=OFF"), std::string::npos);
  const std::regex re("add_subdirectory\\((\\w+)\\)");
  int folders = 0;
  for (auto it = std::sregex_iterator(cmake.begin(), cmake.end(), re); it != std::sregex_iterator();
       ++it) {
    const std::string folder = (*it)[1];
    if (folder == "tests") continue;  // not built in the image
    ++folders;
    EXPECT_NE(dockerfile.find("COPY " + folder + " " + folder), std::string::npos)
        << "the Dockerfile does not copy " << folder << "/";
  }
  EXPECT_GE(folders, 3);
}

}  // namespace
