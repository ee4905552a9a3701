// The experiment under DDS Security: flexarm-run --secure creates the CA, identities,
// governance and permissions (tools/security/secure_init.sh) when the directory is missing,
// and every service authenticates (PKI-DH), is access-controlled and encrypts (AES-GCM).
// Domain 188.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "e2e_support.hpp"

namespace fs = std::filesystem;

namespace {

TEST(SecureE2E, SecuredRunConverges) {
  const fs::path dir = fs::path(::testing::TempDir()) / "flexarm_secure_e2e_security";
  fs::remove_all(dir);
  const flexarm::e2e::RunResult r = flexarm::e2e::runFlexarm(
      "secure_e2e", 188,
      "--skip-identify --iterations 3 --secure --security-dir " + dir.string(), 300);
  const std::string& output = r.output;
  ASSERT_EQ(r.status, 0) << output;

  // secure-init ran first: the directory holds the CA, the signed documents and identities.
  for (const char* f : {"ca.cert.pem", "governance.smime", "permissions/controller.smime",
                        "identities/learner.cert.pem"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  const nlohmann::json& summary = r.summary;
  ASSERT_TRUE(summary.is_object()) << output;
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
