#include "mvnav/pioneer/protocol.hpp"

#include "mvnav/error.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>

namespace mvnav::pioneer {

std::uint16_t checksum(std::span<const std::uint8_t> body) noexcept {
  unsigned sum = 0;
  std::size_t i = 0;
  for (; i + 1 < body.size(); i += 2) {
    sum += (static_cast<unsigned>(body[i]) << 8) | body[i + 1];
    sum &= 0xFFFFu;
  }
  if (i < body.size()) sum ^= body[i];
  return static_cast<std::uint16_t>(sum);
}

Bytes encode(const Packet& packet) {
  // count = type + data + 2 checksum bytes must fit one byte.
  if (packet.data.size() > static_cast<std::size_t>(kMaxByteCount - 3))
    throw ConfigError(fmt::format("Pioneer packet type {}: {} data bytes, at most {} fit one packet", packet.type,
                                  packet.data.size(), kMaxByteCount - 3));
  Bytes out;
  out.reserve(packet.data.size() + 6);
  out.push_back(kHeader0);
  out.push_back(kHeader1);
  out.push_back(static_cast<std::uint8_t>(packet.data.size() + 3));
  out.push_back(packet.type);
  out.insert(out.end(), packet.data.begin(), packet.data.end());
  const std::uint16_t sum = checksum(std::span<const std::uint8_t>(out).subspan(3));
  out.push_back(static_cast<std::uint8_t>(sum >> 8));
  out.push_back(static_cast<std::uint8_t>(sum & 0xFF));
  return out;
}

Bytes encode_command(Command command) { return encode(Packet{static_cast<std::uint8_t>(command), {}}); }

Bytes encode_command(Command command, int value) {
  const int magnitude = std::abs(value);
  if (magnitude > 0x7FFF)
    throw ConfigError(fmt::format("Pioneer command {}: argument {} outside -32767..32767",
                                  static_cast<int>(command), value));
  return encode(Packet{static_cast<std::uint8_t>(command),
                       {value < 0 ? kArgNegative : kArgPositive, static_cast<std::uint8_t>(magnitude & 0xFF),
                        static_cast<std::uint8_t>(magnitude >> 8)}});
}

Bytes encode_command(Command command, std::string_view text) {
  if (text.size() > 200)
    throw ConfigError(fmt::format("Pioneer command {}: string of {} characters, at most 200",
                                  static_cast<int>(command), text.size()));
  Packet p{static_cast<std::uint8_t>(command), {kArgString, static_cast<std::uint8_t>(text.size())}};
  for (char c : text) p.data.push_back(static_cast<std::uint8_t>(c));
  return encode(p);
}

int vel2_argument(int left_units, int right_units) {
  if (left_units < -128 || left_units > 127 || right_units < -128 || right_units > 127)
    throw ConfigError(fmt::format("VEL2 wheel units ({}, {}) outside -128..127", left_units, right_units));
  // The 16-bit two's-complement word (left high, right low), read as a signed value.
  const unsigned word = (static_cast<unsigned>(left_units & 0xFF) << 8) | static_cast<unsigned>(right_units & 0xFF);
  return word >= 0x8000u ? static_cast<int>(word) - 0x10000 : static_cast<int>(word);
}

Vel2Units split_vel2_argument(int value) noexcept {
  const auto word = static_cast<unsigned>(value) & 0xFFFFu;
  const auto to_signed = [](unsigned b) { return b >= 0x80u ? static_cast<int>(b) - 0x100 : static_cast<int>(b); };
  return {to_signed(word >> 8), to_signed(word & 0xFFu)};
}

std::optional<int> int_argument(const Packet& packet) noexcept {
  if (packet.data.size() < 3) return std::nullopt;
  const int magnitude = packet.data[1] | (packet.data[2] << 8);
  if (packet.data[0] == kArgPositive) return magnitude;
  if (packet.data[0] == kArgNegative) return -magnitude;
  return std::nullopt;
}

std::optional<std::string> string_argument(const Packet& packet) {
  if (packet.data.size() < 2 || packet.data[0] != kArgString) return std::nullopt;
  const std::size_t length = packet.data[1];
  if (packet.data.size() < 2 + length) return std::nullopt;
  return std::string(packet.data.begin() + 2, packet.data.begin() + 2 + static_cast<std::ptrdiff_t>(length));
}

void PacketParser::feed(std::span<const std::uint8_t> bytes) { buffer_.insert(buffer_.end(), bytes.begin(), bytes.end()); }

std::optional<Packet> PacketParser::next() {
  while (true) {
    // Hunt for FA FB; keep a trailing FA that may start a header split across reads.
    std::size_t start = 0;
    while (start < buffer_.size() &&
           !(buffer_[start] == kHeader0 && (start + 1 == buffer_.size() || buffer_[start + 1] == kHeader1)))
      ++start;
    if (start > 0) {
      stats_.skipped_bytes += start;
      buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start));
    }
    if (buffer_.size() < 3) return std::nullopt;
    const std::size_t count = buffer_[2];
    if (count < 3) {
      ++stats_.bad_counts;
      ++stats_.skipped_bytes;
      buffer_.erase(buffer_.begin());
      continue;
    }
    if (buffer_.size() < count + 3) return std::nullopt;
    const std::span<const std::uint8_t> body(buffer_.data() + 3, count - 2);
    const auto expected = static_cast<std::uint16_t>((buffer_[count + 1] << 8) | buffer_[count + 2]);
    if (checksum(body) != expected) {
      ++stats_.bad_checksums;
      ++stats_.skipped_bytes;
      buffer_.erase(buffer_.begin());  // resume the hunt inside the rejected bytes
      continue;
    }
    Packet p{body[0], Bytes(body.begin() + 1, body.end())};
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(count + 3));
    ++stats_.packets;
    return p;
  }
}

std::string to_hex(std::span<const std::uint8_t> bytes) {
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); ++i) out += fmt::format("{}{:02X}", i ? " " : "", bytes[i]);
  return out;
}

}  // namespace mvnav::pioneer
