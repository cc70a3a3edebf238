// Harness: a policy export's bytes (policy.rmpol, codec/policy_export.h), read by
// ParsePolicyExport. The first input byte picks a mode: odd re-frames the rest as a payload
// (magic, version, length and SHA-256 recomputed) so the message itself is fuzzed; even takes
// the rest as the file. Properties: nothing crashes; an accepted export is valid
// (ValidatePolicyExport), frames again to a file that parses to the same message, and every
// refusal names the file.
#include <openssl/evp.h>

#include <cstdint>
#include <random>

#include "codec/policy_export.h"
#include "fuzz/fuzz_util.h"

namespace rmarl::fuzz {
namespace {

// A payload framed as the format says, whatever it holds (a writer that skipped validation).
std::string FrameRaw(const std::string& payload) {
  std::string out(kPolicyExportMagic, 8);
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<char>((kPolicyExportVersion >> (8 * k)) & 0xff));
  for (int k = 0; k < 8; ++k) out.push_back(static_cast<char>((payload.size() >> (8 * k)) & 0xff));
  unsigned char md[32];
  unsigned int len = 0;
  EVP_Digest(payload.data(), payload.size(), md, &len, EVP_sha256(), nullptr);
  out.append(reinterpret_cast<const char*>(md), 32);
  return out + payload;
}

Seeds MakeSeeds() {
  v1::PolicyExport e;
  e.set_format_version(1);
  e.set_scenario("simple_push");
  e.set_hidden_units(4);
  e.set_updates(12);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  const int obs[2] = {8, 19};
  for (int i = 0; i < 2; ++i) {
    v1::PolicyAgent* a = e.add_agents();
    a->set_name("agent " + std::to_string(i));
    a->set_adversary(i == 0);
    a->set_obs_dim(obs[i]);
    a->set_action_dim(5);
    a->add_action_parts(5);
    for (const TensorSpec& s : PolicyTensorSpecs(e, i)) {
      v1::NamedTensor* t = e.add_tensors();
      t->set_name(s.name);
      int64_t n = 1;
      for (int64_t d : s.shape) {
        t->add_shape(d);
        n *= d;
      }
      std::string data(static_cast<size_t>(n) * 4, '\0');
      for (int64_t k = 0; k < n; ++k) {
        const float v = u(rng);
        std::memcpy(&data[static_cast<size_t>(k) * 4], &v, 4);
      }
      t->set_data(data);
    }
  }
  Seeds seeds;
  seeds.emplace_back("export_file", std::string("\x00", 1) + *FramePolicyExport(e));
  seeds.emplace_back("export_message", std::string("\x01", 1) + e.SerializeAsString());
  seeds.emplace_back("empty", std::string("\x00", 1));
  return seeds;
}

int TestOne(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (data[0] & 1) bytes = FrameRaw(bytes);
  absl::StatusOr<v1::PolicyExport> e = ParsePolicyExport(bytes, "fuzz/policy.rmpol");
  if (!e.ok()) {
    FUZZ_CHECK(e.status().message().find("fuzz/policy.rmpol") != std::string::npos);
    return 0;
  }
  FUZZ_CHECK(ValidatePolicyExport(*e).ok());
  absl::StatusOr<std::string> again = FramePolicyExport(*e);
  FUZZ_CHECK(again.ok());
  absl::StatusOr<v1::PolicyExport> back = ParsePolicyExport(*again, "again");
  FUZZ_CHECK(back.ok() && back->SerializeAsString() == e->SerializeAsString());
  return 0;
}

}  // namespace
}  // namespace rmarl::fuzz

RMARL_FUZZ_HARNESS(rmarl::fuzz::MakeSeeds, rmarl::fuzz::TestOne)
