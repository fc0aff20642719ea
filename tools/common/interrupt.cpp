#include "interrupt.hpp"

#include <csignal>

namespace mvnav::tools {
namespace {

// Globals are the only way a signal handler reaches anything; tools only, never the library.
std::atomic<bool> g_flag{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "a signal handler may only touch lock-free atomics");

extern "C" void on_interrupt(int sig) {
  int none = 0;
  if (!g_signal.compare_exchange_strong(none, sig)) {
    // Second signal: the user insists; die by it (default action) right now.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_flag.store(true);
}

}  // namespace

void install_interrupt_handlers(bool hangup) {
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: interrupted system calls return EINTR
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  if (hangup) sigaction(SIGHUP, &sa, nullptr);
}

const std::atomic<bool>* interrupt_flag() noexcept { return &g_flag; }
bool interrupted() noexcept { return g_flag.load(); }
int interrupt_signal() noexcept { return g_signal.load(); }

const char* interrupt_signal_name() noexcept {
  switch (g_signal.load()) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGHUP: return "SIGHUP";
    default: return "a signal";
  }
}

int interrupted_exit_code() noexcept {
  const int sig = g_signal.load();
  return 128 + (sig != 0 ? sig : SIGINT);
}

}  // namespace mvnav::tools
