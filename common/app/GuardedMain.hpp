// The error policy every executable shares: bad input exits 2, any other failure 1, both with
// one clear message on stderr.
#pragma once
#include <spdlog/spdlog.h>

#include <exception>

#include "common/errors/InputError.hpp"

namespace needle {

template <class Body>
int guardedMain(Body&& body) {
  try {
    return body();
  } catch (const InputError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

}  // namespace needle
