// The policy export's file (policy.rmpol): a run's actor networks, framed and digested, read
// and written without LibTorch. Layout, every integer little-endian:
//   bytes 0-7    "RMARLPOL"
//   bytes 8-11   u32 format version (kPolicyExportVersion)
//   bytes 12-19  u64 payload length
//   bytes 20-51  SHA-256 of the payload
//   bytes 52-    the payload: a serialized rmarl.v1.PolicyExport (proto/rmarl/v1/policy.proto)
// docs/policy-export.md documents it for readers in other languages. A reader refuses any
// file that is not exactly this: another magic or version, a short or long file, a digest
// that does not match, a payload that does not parse, or a message whose tensors are not the
// actors its own header describes (PolicyTensorSpecs). Pure functions; thread-safe.
#ifndef RMARL_CODEC_POLICY_EXPORT_H_
#define RMARL_CODEC_POLICY_EXPORT_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "codec/weights_check.h"
#include "rmarl/v1/policy.pb.h"

namespace rmarl {

inline constexpr char kPolicyExportFile[] = "policy.rmpol";
inline constexpr char kPolicyExportMagic[] = "RMARLPOL";  // 8 bytes, no terminator on disk.
inline constexpr uint32_t kPolicyExportVersion = 1;
inline constexpr size_t kPolicyExportHeaderBytes = 8 + 4 + 8 + 32;

// The tensors agent `i` of `e` must have: "agent<i>.policy.{fc1,fc2,out}.{weight,bias}" with
// the shapes of an obs_dim -> hidden -> hidden -> action_dim MLP, in that order.
std::vector<TensorSpec> PolicyTensorSpecs(const v1::PolicyExport& e, int agent);

// InvalidArgument naming the field when `e` is not a well-formed export: format_version,
// scenario, hidden_units, an agent's dims or parts, or its tensors (MatchWeights against
// PolicyTensorSpecs: missing, duplicate, misshapen, non-finite).
absl::Status ValidatePolicyExport(const v1::PolicyExport& e);

// The file's bytes. `e` must be valid (ValidatePolicyExport); format_version is set here.
absl::StatusOr<std::string> FramePolicyExport(v1::PolicyExport e);

// Parses and validates a file's bytes; DataLoss "<path>: ..." naming what is wrong.
absl::StatusOr<v1::PolicyExport> ParsePolicyExport(std::string_view bytes,
                                                  const std::string& path);

// Lower-case hex SHA-256 of the payload of a framed file (its digest field, checked).
absl::StatusOr<std::string> PolicyExportDigest(std::string_view bytes, const std::string& path);

// Frames `e` and replaces `path` atomically (WriteFileAtomically).
absl::Status WritePolicyExport(const std::string& path, const v1::PolicyExport& e);

// NotFound when `path` does not exist; else ParsePolicyExport of its bytes.
absl::StatusOr<v1::PolicyExport> ReadPolicyExport(const std::string& path);

}  // namespace rmarl

#endif  // RMARL_CODEC_POLICY_EXPORT_H_
