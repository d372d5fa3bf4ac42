// Small helpers the tests share: a file's bytes, and the message of the InputError a call throws.
#pragma once

#include <fstream>
#include <functional>
#include <iterator>
#include <string>

#include "core/common/error.h"

namespace panoptes::testing {

inline std::string FileBytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

// The InputError's message, or "" when `f` throws none.
inline std::string InputErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace panoptes::testing
