#pragma once
/// @file error.hpp  The one exception hierarchy of libmvnav.
///
/// Data-dependent outcomes (an empty field, too few vectors) are status values, not
/// exceptions. Exceptions are for misuse (ConfigError), bad files (FormatError),
/// I/O or codec failures (IoError, DecodeError) and a caller's cancellation (Interrupted).
#include "mvnav/export.hpp"

#include <stdexcept>
#include <string>

namespace mvnav {

/// Root of every exception libmvnav throws.
class MVNAV_API Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An invalid parameter or setup value (names the field and the expected range).
class MVNAV_API ConfigError : public Error {
 public:
  using Error::Error;
};

/// A file that exists but does not hold what was expected (bad CSV, bad texture).
class MVNAV_API FormatError : public Error {
 public:
  using Error::Error;
};

/// A file or device that cannot be opened, read or written.
class MVNAV_API IoError : public Error {
 public:
  using Error::Error;
};

/// An output file, stream or device that cannot be written (tools exit with code 4).
class MVNAV_API OutputError : public IoError {
 public:
  using IoError::IoError;
};

/// A demuxer, decoder or encoder failure; carries FFmpeg's AVERROR code when there is one.
class MVNAV_API DecodeError : public Error {
 public:
  DecodeError(const std::string& what, int averror = 0) : Error(what), averror_(averror) {}
  /// The AVERROR code, or 0 when the failure did not come from an FFmpeg call.
  [[nodiscard]] int averror() const noexcept { return averror_; }

 private:
  int averror_ = 0;
};

/// A blocking operation ended early because the caller's interrupt flag was raised (e.g.
/// LiveOptions::interrupt, set by a tool's SIGINT/SIGTERM handler).
class MVNAV_API Interrupted : public Error {
 public:
  using Error::Error;
};

}  // namespace mvnav
