// CRC-32C (Castagnoli, the iSCSI polynomial 0x1EDC6F41, reflected), as the TFRecord framing
// of TensorBoard event files uses it, and that framing's "masked" form.
#ifndef RMARL_OBS_CRC32C_H_
#define RMARL_OBS_CRC32C_H_

#include <cstddef>
#include <cstdint>

#include "absl/strings/string_view.h"

namespace rmarl::obs {

// The CRC-32C of `data`, continuing from `crc` (0 for a fresh computation).
uint32_t Crc32c(absl::string_view data, uint32_t crc = 0);

// TFRecord's masked CRC: rotate right by 15 bits and add 0xa282ead8.
inline uint32_t MaskCrc(uint32_t crc) { return ((crc >> 15) | (crc << 17)) + 0xa282ead8u; }
inline uint32_t UnmaskCrc(uint32_t masked) {
  const uint32_t rot = masked - 0xa282ead8u;
  return (rot >> 17) | (rot << 15);
}

}  // namespace rmarl::obs

#endif  // RMARL_OBS_CRC32C_H_
