#pragma once
/// @file protocol.hpp  Pioneer 2 (P2OS/AROS/ARCOS) host-serial packet framing: checksum,
/// command arguments, encoding, and a byte-stream parser that resynchronises on garbage.
///
/// Pure: no I/O, no clocks. The byte-exact reference is pioneer-protocol.md §2-§3 (shared
/// spec). Bytes are `std::uint8_t` so packets read like the spec's hex tables.
#include "mvnav/export.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace mvnav::pioneer {

using Bytes = std::vector<std::uint8_t>;

inline constexpr std::uint8_t kHeader0 = 0xFA;
inline constexpr std::uint8_t kHeader1 = 0xFB;
/// Largest byte count the parser accepts (the count byte itself is one byte).
inline constexpr int kMaxByteCount = 255;
/// Argument type bytes (spec §2): positive int, negative int (sign-magnitude), string.
inline constexpr std::uint8_t kArgPositive = 0x3B;
inline constexpr std::uint8_t kArgNegative = 0x1B;
inline constexpr std::uint8_t kArgString = 0x2B;

/// Client command numbers (spec §5). The same number means different things in the
/// handshake (SYNC0/1/2) and in a session (PULSE/OPEN/CLOSE).
enum class Command : std::uint8_t {
  kSync0 = 0,
  kPulse = 0,
  kSync1 = 1,
  kOpen = 1,
  kSync2 = 2,
  kClose = 2,
  kPolling = 3,
  kEnable = 4,
  kSetA = 5,
  kSetV = 6,
  kSetO = 7,
  kMove = 8,
  kRotate = 9,
  kSetRv = 10,
  kVel = 11,
  kHead = 12,
  kDHead = 13,
  kSay = 15,
  kConfig = 18,
  kEncoder = 19,
  kRVel = 21,
  kSetRa = 23,
  kSonar = 28,
  kStop = 29,
  kVel2 = 32,
  kEStop = 55,
};

/// Robot-to-client packet types (spec §6, §8).
inline constexpr std::uint8_t kSipStopped = 0x32;
inline constexpr std::uint8_t kSipMoving = 0x33;
inline constexpr std::uint8_t kConfigPac = 0x20;
inline constexpr std::uint8_t kEncoderPac = 0x90;

/// True for a standard SIP type byte (0x32 stopped, 0x33 moving).
[[nodiscard]] constexpr bool is_standard_sip(std::uint8_t type) noexcept {
  return type == kSipStopped || type == kSipMoving;
}
/// True for the microcontroller-reset packet types 0xFE/0xFF (spec §4.8).
[[nodiscard]] constexpr bool is_reset_packet(std::uint8_t type) noexcept { return type >= 0xFE; }

/// One packet without framing: the command number or packet type, and the bytes after it
/// (arguments or SIP body), checksum excluded.
struct Packet {
  std::uint8_t type = 0;
  Bytes data;
  friend bool operator==(const Packet&, const Packet&) = default;
};

/// The Pioneer checksum (spec §2) over `body` = type byte plus data: big-endian 16-bit
/// words summed modulo 2^16, an odd last byte XORed into the low byte.
[[nodiscard]] MVNAV_API std::uint16_t checksum(std::span<const std::uint8_t> body) noexcept;

/// Frames a packet: FA FB count type data checksum(high, low).
/// Throws mvnav::ConfigError if the data is longer than one count byte can describe (252).
[[nodiscard]] MVNAV_API Bytes encode(const Packet& packet);

/// A command without argument, e.g. `encode_command(Command::kStop)` = FA FB 03 1D 00 1D.
[[nodiscard]] MVNAV_API Bytes encode_command(Command command);
/// A command with one integer argument in sign-magnitude form (0x3B or 0x1B, |value| low,
/// high). Throws mvnav::ConfigError if |value| > 32767 (the robot reads 15-bit magnitudes).
[[nodiscard]] MVNAV_API Bytes encode_command(Command command, int value);
/// A command with one string argument (0x2B, length, characters; no trailing NUL).
/// Throws mvnav::ConfigError if the string is longer than 200 characters.
[[nodiscard]] MVNAV_API Bytes encode_command(Command command, std::string_view text);

/// The VEL2 argument: low byte = right wheel, high byte = left wheel, each a signed count
/// of 20 mm/s (Vel2Divisor), packed into one 16-bit value sent sign-magnitude (spec §5).
/// Throws mvnav::ConfigError outside -128..127.
[[nodiscard]] MVNAV_API int vel2_argument(int left_units, int right_units);
/// Splits a VEL2 argument back into (left, right) units, as the robot does.
struct Vel2Units {
  int left = 0;
  int right = 0;
};
[[nodiscard]] MVNAV_API Vel2Units split_vel2_argument(int value) noexcept;

/// The integer argument of a received command, or nullopt if there is none or it is not
/// an integer argument (first data byte not 0x3B/0x1B, or fewer than 3 bytes).
[[nodiscard]] MVNAV_API std::optional<int> int_argument(const Packet& packet) noexcept;
/// The string argument of a received command (trusting the length byte), or nullopt.
[[nodiscard]] MVNAV_API std::optional<std::string> string_argument(const Packet& packet);

/// Counters of a PacketParser: what it had to throw away.
struct ParserStats {
  std::uint64_t packets = 0;          ///< good packets returned
  std::uint64_t bad_checksums = 0;    ///< framed packets whose checksum did not match
  std::uint64_t bad_counts = 0;       ///< headers followed by an impossible byte count (< 3)
  std::uint64_t skipped_bytes = 0;    ///< bytes discarded while hunting for FA FB
};

/// Reassembles packets from an arbitrary byte stream: any split across reads, leading or
/// interleaved garbage, bad checksums (counted and skipped; the hunt resumes one byte after
/// the rejected header so a real packet hidden inside is still found).
///
/// Thread-safety: none (one reader).
class MVNAV_API PacketParser {
 public:
  /// Appends received bytes.
  void feed(std::span<const std::uint8_t> bytes);
  /// The next complete, checksum-verified packet, or nullopt if more bytes are needed.
  [[nodiscard]] std::optional<Packet> next();
  /// Drops everything buffered (after a flush of the port).
  void clear() noexcept { buffer_.clear(); }
  [[nodiscard]] const ParserStats& stats() const noexcept { return stats_; }
  /// Bytes buffered but not yet returned as a packet.
  [[nodiscard]] std::size_t buffered() const noexcept { return buffer_.size(); }

 private:
  Bytes buffer_;
  ParserStats stats_;
};

/// Hex dump "FA FB 03 00 00 00" (for messages and tests).
[[nodiscard]] MVNAV_API std::string to_hex(std::span<const std::uint8_t> bytes);

}  // namespace mvnav::pioneer
