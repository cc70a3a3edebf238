#include "codec/policy_export.h"

#include <openssl/evp.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "base/file_util.h"

namespace rmarl {
namespace {

// Bounds that keep every shape product far from overflow and a hostile header from asking
// for an absurd allocation: far above any particle game (tens of agents, dims in the tens).
constexpr int kMaxAgents = 4096;
constexpr int kMaxDim = 1 << 20;
constexpr int kMaxHidden = 1 << 16;
constexpr uint64_t kMaxPayloadBytes = uint64_t{1} << 31;

void PutLe(std::string* out, uint64_t v, int bytes) {
  for (int k = 0; k < bytes; ++k) out->push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

uint64_t GetLe(std::string_view in, size_t at, int bytes) {
  uint64_t v = 0;
  for (int k = 0; k < bytes; ++k) v |= uint64_t{static_cast<unsigned char>(in[at + k])} << (8 * k);
  return v;
}

bool Sha256(std::string_view bytes, std::string* digest) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &length, EVP_sha256(), nullptr) != 1 ||
      length != 32) {
    return false;
  }
  digest->assign(reinterpret_cast<const char*>(md), length);
  return true;
}

// The frame checked, the payload returned (a view into `bytes`).
absl::StatusOr<std::string_view> Unframe(std::string_view bytes, const std::string& path) {
  if (bytes.size() < kPolicyExportHeaderBytes) {
    return absl::DataLossError(absl::StrCat(path, ": ", bytes.size(),
                                            " bytes, shorter than a policy export's ",
                                            kPolicyExportHeaderBytes, "-byte header"));
  }
  if (std::memcmp(bytes.data(), kPolicyExportMagic, 8) != 0) {
    return absl::DataLossError(absl::StrCat(path, ": not a policy export (magic \"",
                                            absl::CHexEscape(std::string(bytes.substr(0, 8))),
                                            "\", expected \"", kPolicyExportMagic, "\")"));
  }
  const uint64_t version = GetLe(bytes, 8, 4);
  if (version != kPolicyExportVersion) {
    return absl::DataLossError(absl::StrCat(path, ": policy export format version ", version,
                                            "; this build reads version ",
                                            kPolicyExportVersion));
  }
  const uint64_t length = GetLe(bytes, 12, 8);
  if (length != bytes.size() - kPolicyExportHeaderBytes) {
    return absl::DataLossError(absl::StrCat(path, ": the header gives a ", length,
                                            "-byte payload, the file holds ",
                                            bytes.size() - kPolicyExportHeaderBytes,
                                            " (truncated or appended to)"));
  }
  const std::string_view payload = bytes.substr(kPolicyExportHeaderBytes);
  std::string digest;
  if (!Sha256(payload, &digest)) {
    return absl::InternalError(absl::StrCat(path, ": SHA-256 failed"));
  }
  if (digest != bytes.substr(20, 32)) {
    return absl::DataLossError(absl::StrCat(
        path, ": the payload's SHA-256 is ", absl::BytesToHexString(digest), ", the header says ",
        absl::BytesToHexString(std::string(bytes.substr(20, 32))), " (the file is corrupt)"));
  }
  return payload;
}

}  // namespace

std::vector<TensorSpec> PolicyTensorSpecs(const v1::PolicyExport& e, int agent) {
  const v1::PolicyAgent& a = e.agents(agent);
  const int64_t h = e.hidden_units();
  const std::string p = absl::StrCat("agent", agent, ".policy.");
  return {{p + "fc1.weight", {h, a.obs_dim()}}, {p + "fc1.bias", {h}},
          {p + "fc2.weight", {h, h}},           {p + "fc2.bias", {h}},
          {p + "out.weight", {a.action_dim(), h}}, {p + "out.bias", {a.action_dim()}}};
}

absl::Status ValidatePolicyExport(const v1::PolicyExport& e) {
  auto bad = [](auto&&... parts) {
    return absl::InvalidArgumentError(absl::StrCat("policy export: ", parts...));
  };
  if (e.format_version() != static_cast<int32_t>(kPolicyExportVersion)) {
    return bad("format_version is ", e.format_version(), ", expected ", kPolicyExportVersion);
  }
  if (e.scenario().empty()) return bad("scenario is empty");
  if (e.hidden_units() < 1 || e.hidden_units() > kMaxHidden) {
    return bad("hidden_units is ", e.hidden_units(), ", must be in [1, ", kMaxHidden, "]");
  }
  if (e.agents_size() < 1 || e.agents_size() > kMaxAgents) {
    return bad("agents: ", e.agents_size(), ", must be in [1, ", kMaxAgents, "]");
  }
  size_t expected = 0;
  for (int i = 0; i < e.agents_size(); ++i) {
    const v1::PolicyAgent& a = e.agents(i);
    if (a.obs_dim() < 1 || a.obs_dim() > kMaxDim) {
      return bad("agents[", i, "].obs_dim is ", a.obs_dim(), ", must be in [1, ", kMaxDim, "]");
    }
    if (a.action_dim() < 1 || a.action_dim() > kMaxDim) {
      return bad("agents[", i, "].action_dim is ", a.action_dim(), ", must be in [1, ", kMaxDim,
                 "]");
    }
    int64_t parts = 0;
    for (int32_t d : a.action_parts()) {
      if (d < 1) return bad("agents[", i, "].action_parts holds ", d, ", must be >= 1");
      parts += d;
    }
    if (parts != a.action_dim()) {
      return bad("agents[", i, "].action_parts add up to ", parts, ", action_dim is ",
                 a.action_dim());
    }
    const std::vector<TensorSpec> specs = PolicyTensorSpecs(e, i);
    absl::StatusOr<std::vector<const v1::NamedTensor*>> match = MatchWeights(e.tensors(), specs);
    if (!match.ok()) return bad(match.status().message());
    expected += specs.size();
  }
  if (static_cast<size_t>(e.tensors_size()) != expected) {
    return bad("tensors: ", e.tensors_size(), " tensors, the ", e.agents_size(),
               " agents' actors have ", expected);
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> FramePolicyExport(v1::PolicyExport e) {
  e.set_format_version(static_cast<int32_t>(kPolicyExportVersion));
  if (absl::Status s = ValidatePolicyExport(e); !s.ok()) return s;
  std::string payload;
  if (!e.SerializeToString(&payload)) return absl::InternalError("policy export: serialize");
  std::string digest;
  if (!Sha256(payload, &digest)) return absl::InternalError("policy export: SHA-256 failed");
  std::string out(kPolicyExportMagic, 8);
  PutLe(&out, kPolicyExportVersion, 4);
  PutLe(&out, payload.size(), 8);
  out += digest;
  out += payload;
  return out;
}

absl::StatusOr<v1::PolicyExport> ParsePolicyExport(std::string_view bytes,
                                                  const std::string& path) {
  absl::StatusOr<std::string_view> payload = Unframe(bytes, path);
  if (!payload.ok()) return payload.status();
  if (payload->size() > kMaxPayloadBytes) {
    return absl::DataLossError(absl::StrCat(path, ": a ", payload->size(),
                                            "-byte payload, above the ", kMaxPayloadBytes,
                                            "-byte limit"));
  }
  v1::PolicyExport e;
  if (!e.ParseFromArray(payload->data(), static_cast<int>(payload->size()))) {
    return absl::DataLossError(
        absl::StrCat(path, ": the payload is not a rmarl.v1.PolicyExport message"));
  }
  if (e.format_version() != static_cast<int32_t>(kPolicyExportVersion)) {
    return absl::DataLossError(absl::StrCat(path, ": the frame says version ",
                                            kPolicyExportVersion, ", the message ",
                                            e.format_version()));
  }
  if (absl::Status s = ValidatePolicyExport(e); !s.ok()) {
    return absl::DataLossError(absl::StrCat(path, ": ", s.message()));
  }
  return e;
}

absl::StatusOr<std::string> PolicyExportDigest(std::string_view bytes, const std::string& path) {
  absl::StatusOr<std::string_view> payload = Unframe(bytes, path);
  if (!payload.ok()) return payload.status();
  return absl::BytesToHexString(std::string(bytes.substr(20, 32)));
}

absl::Status WritePolicyExport(const std::string& path, const v1::PolicyExport& e) {
  absl::StatusOr<std::string> bytes = FramePolicyExport(e);
  if (!bytes.ok()) return bytes.status();
  return WriteFileAtomically(path, *bytes);
}

absl::StatusOr<v1::PolicyExport> ReadPolicyExport(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot be opened"));
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return absl::DataLossError(absl::StrCat(path, ": read failed"));
  return ParsePolicyExport(s.str(), path);
}

}  // namespace rmarl
