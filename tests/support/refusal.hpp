// Test helper: the message of the std::invalid_argument a call must throw.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <stdexcept>
#include <string>

namespace granular::testing {

// Runs `f`, expects std::invalid_argument, and returns its message ("" when none was thrown).
inline std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::invalid_argument thrown";
  return "";
}

}  // namespace granular::testing
