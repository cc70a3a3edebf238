// Certificates made in the test (OpenSSL), so the TLS tests need no files and can build the
// odd ones: another CA, an expired leaf, a rotated server certificate.
#ifndef RMARL_TESTS_RPC_TEST_CERTS_H_
#define RMARL_TESTS_RPC_TEST_CERTS_H_

#include <string>
#include <vector>

namespace rmarl::testing {

struct Pem {
  std::string cert;
  std::string key;
};

// A self-signed CA (P-256) named `name`.
Pem MakeCa(const std::string& name);

// A leaf certificate signed by `ca`: common name `cn`, subject alternative names `dns` and
// `ips`, valid from now + not_before_s to now + not_after_s (negative: in the past).
Pem MakeLeaf(const Pem& ca, const std::string& cn, const std::vector<std::string>& dns = {"localhost"},
             const std::vector<std::string>& ips = {"127.0.0.1"}, long not_before_s = -3600,
             long not_after_s = 86400);

// Writes `text` to `path` (whole file, replaced).
void WriteFile(const std::string& path, const std::string& text);

// A bearer token "role.name.<40 times c>".
std::string TokenText(const std::string& role, const std::string& name, char c);
// A tokens file (what scripts/make-certs.sh writes: "role name sha256") for `tokens`, written
// to dir/tokens.txt; its path.
std::string TokensFile(const std::string& dir, const std::vector<std::string>& tokens);

}  // namespace rmarl::testing

#endif  // RMARL_TESTS_RPC_TEST_CERTS_H_
