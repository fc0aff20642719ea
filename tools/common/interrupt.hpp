#pragma once
/// @file interrupt.hpp  SIGINT/SIGTERM for the tools. The handler only stores into a
/// lock-free atomic flag, which the tools poll and hand to the library
/// (LiveOptions::interrupt, DriverOptions::interrupt) so every wait ends within ~20 ms. It
/// is installed without SA_RESTART, so a blocking call returns EINTR instead of resuming.
/// A second signal while the first is being handled ends the process at once (default
/// action): a last resort if some wait still ignores the flag.
#include <atomic>

namespace mvnav::tools {

/// Installs the handler for SIGINT and SIGTERM (and SIGHUP when `hangup`). Idempotent.
void install_interrupt_handlers(bool hangup = false);
/// The flag the handler raises; valid for the whole program.
[[nodiscard]] const std::atomic<bool>* interrupt_flag() noexcept;
/// True once a signal arrived.
[[nodiscard]] bool interrupted() noexcept;
/// The first signal's number, 0 before any.
[[nodiscard]] int interrupt_signal() noexcept;
/// "SIGINT", "SIGTERM", "SIGHUP" (or "signal N").
[[nodiscard]] const char* interrupt_signal_name() noexcept;
/// The shell's convention for an interrupted program: 128 + the signal (130 for SIGINT,
/// 143 for SIGTERM); 130 before any signal.
[[nodiscard]] int interrupted_exit_code() noexcept;

}  // namespace mvnav::tools
