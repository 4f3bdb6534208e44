#pragma once
// Shared helpers of the LTI unit tests.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

/// Expects `stmt` to throw std::invalid_argument whose message contains `text`.
#define EXPECT_INVALID_ARG(stmt, text)                                       \
  do {                                                                       \
    try {                                                                    \
      (void)(stmt);                                                          \
      ADD_FAILURE() << "no exception from " #stmt;                           \
    } catch (const std::invalid_argument& e) {                               \
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos)         \
          << "message: " << e.what() << "\nexpected to contain: " << (text); \
    }                                                                        \
  } while (0)
