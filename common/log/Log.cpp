// See Log.hpp.
#include "common/log/Log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace needle {

void setupLogging(const std::string& program, int verbosity) {
  auto logger = spdlog::stderr_color_mt(program);
  logger->set_pattern("[%n] %^%l%$: %v");
  logger->set_level(verbosity < 0 ? spdlog::level::warn
                    : verbosity == 0 ? spdlog::level::info
                    : verbosity == 1 ? spdlog::level::debug
                                     : spdlog::level::trace);
  spdlog::set_default_logger(logger);
}

}  // namespace needle
