// The experiment under DDS Security: flexarm-run --secure creates the CA, identities,
// governance and permissions (tools/security/secure_init.sh) when the directory is missing,
// and every service authenticates (PKI-DH), is access-controlled and encrypts (AES-GCM).
// Domain 188.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace fs = std::filesystem;

namespace {

TEST(SecureE2E, SecuredRunConverges) {
  const fs::path out = fs::path(::testing::TempDir()) / "flexarm_secure_e2e";
  const fs::path dir = fs::path(::testing::TempDir()) / "flexarm_secure_e2e_security";
  fs::remove_all(out);
  fs::remove_all(dir);
  const std::string cmd = "timeout -k 5 300 " FLEXARM_BIN_DIR "/flexarm-run --bin-dir " FLEXARM_BIN_DIR
                          " --root " FLEXARM_SOURCE_DIR " --domain 188 --skip-identify "
                          "--iterations 3 --secure --security-dir " + dir.string() +
                          " --out " + out.string() + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) output.append(buf, n);
  const int raw = pclose(pipe);
  ASSERT_TRUE(WIFEXITED(raw)) << output;
  ASSERT_EQ(WEXITSTATUS(raw), 0) << output;

  // secure-init ran first: the directory holds the CA, the signed documents and identities.
  for (const char* f : {"ca.cert.pem", "governance.smime", "permissions/controller.smime",
                        "identities/learner.cert.pem"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  std::ifstream in(out / "summary.json");
  ASSERT_TRUE(in) << output;
  const nlohmann::json summary = nlohmann::json::parse(in);
  EXPECT_TRUE(summary["completed"].get<bool>());
  const auto& t = summary["trials"];
  ASSERT_EQ(t.size(), 4u) << output;
  // Learning works as without security (the unsecured run's ratios are 28.9 %, 10.6 %, 6.0 %).
  for (std::size_t k = 1; k < t.size(); ++k) {
    EXPECT_LT(t[k]["max_error_encoder"].get<double>(), t[k - 1]["max_error_encoder"].get<double>())
        << "trial " << k;
  }
  EXPECT_LE(t[3]["ratio"].get<double>(), 0.08);
}

}  // namespace
