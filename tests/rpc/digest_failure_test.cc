// Issue 32, item 3, end to end: with OpenSSL's EVP_Digest failing (tests/rpc/
// evp_digest_fail_shim.c, preloaded by ctest), a wrong token must still be refused. At b094e50
// the failed digest was an empty string, which compared equal to every entry of the tokens file
// over its 0 bytes: any token naming a listed holder was let in.
#include <cstdlib>
#include <filesystem>

#include "gtest/gtest.h"
#include "rpc/security.h"
#include "tests/rpc/test_certs.h"
#include "tests/testing/temp_dir.h"

namespace rmarl {
namespace {

TEST(DigestFailureTest, AFailedDigestLetsNoTokenIn) {
  ASSERT_EQ(std::getenv("RMARL_FAIL_EVP_DIGEST"), nullptr);
  const std::string dir = rmarl::testing::FreshTestDir("rmarl_digest_failure_");
  std::filesystem::create_directories(dir);
  const std::string admin = testing::TokenText("admin", "ops", 'c');
  v1::SecurityConfig c;
  c.set_tokens_file(testing::TokensFile(dir, {admin}));
  std::unique_ptr<Authorizer> auth = *Authorizer::Create(c);
  ASSERT_TRUE(auth->CheckCredentials("Bearer " + admin, "", Roles(Role::kAdmin), "T").ok());

  ASSERT_EQ(setenv("RMARL_FAIL_EVP_DIGEST", "1", 1), 0);
  if (!Sha256Hex("probe").empty()) GTEST_SKIP() << "the shim is not preloaded (run via ctest)";
  // The right holder's name with a wrong secret, and the right token itself: neither can be
  // checked, so neither gets in.
  EXPECT_EQ(auth->CheckCredentials("Bearer " + testing::TokenText("admin", "ops", 'd'), "",
                                   Roles(Role::kAdmin), "T")
                .status()
                .code(),
            absl::StatusCode::kUnauthenticated);
  EXPECT_EQ(auth->CheckCredentials("Bearer " + admin, "", Roles(Role::kAdmin), "T").status().code(),
            absl::StatusCode::kUnauthenticated);
  unsetenv("RMARL_FAIL_EVP_DIGEST");
}

}  // namespace
}  // namespace rmarl
