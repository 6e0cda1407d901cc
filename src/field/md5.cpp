// MD5 message digest, written from the algorithm's description in RFC 1321 (R. Rivest, 1992):
// 512-bit blocks, four rounds of 16 operations with the sine-derived constants T[i] =
// floor(2^32 |sin(i + 1)|) and the per-round shift amounts of section 3.4.
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

#include "magcal/field/model_file.h"

namespace magcal::field {
namespace {

std::uint32_t RotateLeft(std::uint32_t x, int c) { return (x << c) | (x >> (32 - c)); }

struct Md5Constants {
  std::array<std::uint32_t, 64> t{};
  Md5Constants() {
    for (int i = 0; i < 64; ++i) {
      t[i] = static_cast<std::uint32_t>(std::floor(4294967296.0 * std::abs(std::sin(i + 1.0))));
    }
  }
};

void ProcessBlock(const unsigned char* block, std::array<std::uint32_t, 4>& state) {
  static const Md5Constants kConstants;
  static constexpr int kShift[4][4] = {
      {7, 12, 17, 22}, {5, 9, 14, 20}, {4, 11, 16, 23}, {6, 10, 15, 21}};
  std::uint32_t x[16];
  for (int i = 0; i < 16; ++i) {
    x[i] = std::uint32_t(block[4 * i]) | (std::uint32_t(block[4 * i + 1]) << 8) |
           (std::uint32_t(block[4 * i + 2]) << 16) | (std::uint32_t(block[4 * i + 3]) << 24);
  }
  std::uint32_t a = state[0], b = state[1], c = state[2], d = state[3];
  for (int i = 0; i < 64; ++i) {
    const int round = i / 16;
    std::uint32_t f;
    int k;
    switch (round) {
      case 0:
        f = (b & c) | (~b & d);
        k = i;
        break;
      case 1:
        f = (b & d) | (c & ~d);
        k = (5 * i + 1) % 16;
        break;
      case 2:
        f = b ^ c ^ d;
        k = (3 * i + 5) % 16;
        break;
      default:
        f = c ^ (b | ~d);
        k = (7 * i) % 16;
        break;
    }
    const std::uint32_t next = b + RotateLeft(a + f + x[k] + kConstants.t[i], kShift[round][i % 4]);
    a = d;
    d = c;
    c = b;
    b = next;
  }
  state[0] += a;
  state[1] += b;
  state[2] += c;
  state[3] += d;
}

}  // namespace

std::string Md5Hex(std::string_view bytes) {
  std::array<std::uint32_t, 4> state = {0x67452301u, 0xefcdab89u, 0x98badcfeu, 0x10325476u};
  const std::uint64_t bit_length = std::uint64_t(bytes.size()) * 8u;
  std::size_t offset = 0;
  for (; offset + 64 <= bytes.size(); offset += 64) {
    ProcessBlock(reinterpret_cast<const unsigned char*>(bytes.data() + offset), state);
  }
  // Padding: a 1 bit, zeros to 56 mod 64 bytes, then the length in bits, little-endian.
  unsigned char tail[128] = {};
  const std::size_t rest = bytes.size() % 64;  // == bytes.size() - offset
  for (std::size_t i = 0; i < rest; ++i) tail[i] = static_cast<unsigned char>(bytes[offset + i]);
  tail[rest] = 0x80;
  const std::size_t tail_len = rest < 56 ? 64 : 128;
  for (int i = 0; i < 8; ++i) tail[tail_len - 8 + i] = (bit_length >> (8 * i)) & 0xffu;
  ProcessBlock(tail, state);
  if (tail_len == 128) ProcessBlock(tail + 64, state);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (std::uint32_t word : state) {
    for (int i = 0; i < 4; ++i) {
      const unsigned byte = (word >> (8 * i)) & 0xffu;
      out += kHex[byte >> 4];
      out += kHex[byte & 0xfu];
    }
  }
  return out;
}

std::string RecognisedOfficialFile(const std::string& md5_hex) {
  // Published checksums of the official releases (IAGA V-MOD IGRF-14, Nov 2024; NOAA WMM2025).
  struct Known {
    const char* md5;
    const char* name;
  };
  static constexpr Known kKnown[] = {
      {"3606931c15c9234d9ba8e2e91b729cb0", "igrf14coeffs.txt (IGRF-14, IAGA V-MOD)"},
      {"12ca20c847385c9114103f301b898949", "IGRF14.shc (IGRF-14, IAGA V-MOD)"},
      {"a1b6402dd23658d15affb0f31babccc7", "WMM2025.COF (WMM2025, NOAA NCEI / BGS)"},
  };
  for (const auto& k : kKnown) {
    if (md5_hex == k.md5) return k.name;
  }
  return {};
}

}  // namespace magcal::field
