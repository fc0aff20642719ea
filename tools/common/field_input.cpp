#include "field_input.hpp"

namespace mvnav::tools {

void add_refine_flag(CLI::App& app, int& iterations, const std::string& after_zero) {
  app.add_option("--refine-iterations", iterations,
                 "Lucas-Kanade steps measuring each block's motion on the decoded pictures (0 = the vectors alone" +
                     after_zero)
      ->check(CLI::Range(0, 10))
      ->capture_default_str();
}

void add_threads_flag(CLI::App& app, int& threads) {
  app.add_option("--threads", threads, "decoder slice threads (1 = single-threaded)")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
}

}  // namespace mvnav::tools
