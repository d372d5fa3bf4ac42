// Error tiers (docs/design.md):
//  1. programmer bugs abort with PANOPTES_CHECK;
//  2. bad external input (file, config, image, device frame) throws InputError naming the input,
//     the element and what was expected;
//  3. expected numerical failure is a return value (bool / Summary); where a pipeline cannot go
//     on without the number, NumericalError (never an InputError: the input may be fine).
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace panoptes {

// Bad external input. what() is one line: "<source>: <what was wrong>".
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& source, const std::string& message)
      : std::runtime_error(source + ": " + message), source_(source) {}
  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

// An options struct checked before any work (its IsValid(std::string* why)): InputError(from, why)
// when it is refused. The CLI names the flags it came from, a library the stage.
template <typename Options>
void RequireValid(const Options& options, const std::string& from) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(from, why);
}

// A solver that did not converge, a singular system the pipeline cannot do without. what() is
// one line: "<stage>: <what failed>".
class NumericalError : public std::runtime_error {
 public:
  NumericalError(const std::string& stage, const std::string& message) : std::runtime_error(stage + ": " + message) {}
};

namespace internal {
[[noreturn]] inline void CheckFailed(const char* expr, const char* file, int line,
                                     const std::string& msg) {
  std::fprintf(stderr, "panoptes: internal check failed: %s at %s:%d%s%s\n", expr, file, line,
               msg.empty() ? "" : ": ", msg.c_str());
  std::fflush(stderr);
  std::abort();
}

// "a = <value of a>, b = <value of b>" for a failed binary check.
template <class A, class B>
std::string CheckValues(const char* a_expr, const A& a, const char* b_expr, const B& b) {
  std::ostringstream os;
  os << a_expr << " = " << a << ", " << b_expr << " = " << b;
  return os.str();
}
}  // namespace internal

}  // namespace panoptes

// Programmer-error check: aborts with the location. Not for external input.
#define PANOPTES_CHECK(expr)                                                   \
  do {                                                                         \
    if (!(expr)) ::panoptes::internal::CheckFailed(#expr, __FILE__, __LINE__, ""); \
  } while (0)

// As PANOPTES_CHECK, with a streamed explanation (a << b) printed on failure.
#define PANOPTES_CHECK_MSG(expr, message)                                           \
  do {                                                                              \
    if (!(expr)) {                                                                  \
      std::ostringstream panoptes_check_oss_;                                       \
      panoptes_check_oss_ << message;                                               \
      ::panoptes::internal::CheckFailed(#expr, __FILE__, __LINE__, panoptes_check_oss_.str()); \
    }                                                                               \
  } while (0)

// Binary checks that print both values: PANOPTES_CHECK_EQ(a, b) fails with "a = 3, b = 4".
// Each operand is evaluated once.
#define PANOPTES_CHECK_OP_(a, op, b)                                                             \
  do {                                                                                           \
    const auto& panoptes_check_a_ = (a);                                                         \
    const auto& panoptes_check_b_ = (b);                                                         \
    if (!(panoptes_check_a_ op panoptes_check_b_))                                               \
      ::panoptes::internal::CheckFailed(#a " " #op " " #b, __FILE__, __LINE__,                   \
                                        ::panoptes::internal::CheckValues(#a, panoptes_check_a_, \
                                                                          #b, panoptes_check_b_)); \
  } while (0)
#define PANOPTES_CHECK_EQ(a, b) PANOPTES_CHECK_OP_(a, ==, b)
#define PANOPTES_CHECK_NE(a, b) PANOPTES_CHECK_OP_(a, !=, b)
#define PANOPTES_CHECK_LT(a, b) PANOPTES_CHECK_OP_(a, <, b)
#define PANOPTES_CHECK_LE(a, b) PANOPTES_CHECK_OP_(a, <=, b)
#define PANOPTES_CHECK_GT(a, b) PANOPTES_CHECK_OP_(a, >, b)
#define PANOPTES_CHECK_GE(a, b) PANOPTES_CHECK_OP_(a, >=, b)

// Throws InputError(source, message) unless cond holds; message is streamed: a << b << c.
#define PANOPTES_INPUT_CHECK(cond, source, message)                    \
  do {                                                                 \
    if (!(cond)) {                                                     \
      std::ostringstream panoptes_oss_;                                \
      panoptes_oss_ << message;                                        \
      throw ::panoptes::InputError((source), panoptes_oss_.str());     \
    }                                                                  \
  } while (0)
