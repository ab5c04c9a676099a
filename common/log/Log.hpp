// Console logging for every stage: spdlog to stderr, one prefix per program.
#pragma once
#include <spdlog/spdlog.h>

#include <string>

namespace needle {
// verbosity: -1 quiet (warnings and errors), 0 normal, 1 debug, 2 trace.
void setupLogging(const std::string& program, int verbosity);
}  // namespace needle
