// Error types of pvsim: bad outside input (InputError) and broken internal preconditions
// (InternalError).
#pragma once

#include <cstddef>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace pvsim {

/// The most bytes of each part of an InputError's message; longer parts are cut with "…".
inline constexpr std::size_t kMaxErrorFileBytes = 4096;     // PATH_MAX
inline constexpr std::size_t kMaxErrorFieldBytes = 256;     // a dotted key, a link or a line
inline constexpr std::size_t kMaxErrorProblemBytes = 1024;  // what is wrong, echoes included

/// Bad data from outside (spec, scene, texture, URDF, command line); what() reads "file: field:
/// problem" on one line (control characters as spaces, each part at most its kMaxError...Bytes),
/// whatever the parts hold; file(), field() and problem() give them unchanged.
class InputError : public std::runtime_error {
 public:
  /// Builds the message from the file (or "command line"), the field (may be empty) and the
  /// problem.
  InputError(const std::string& file, const std::string& field, const std::string& problem);

  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  std::string field_;
  std::string problem_;
};

/// A number as an InputError's problem writes the value it refuses ("must be > 0, got -3"): the
/// stream's default form, six significant digits.
std::string RefusedValueText(double value);

/// The file to name in an error about `field` of an input read from several sources: the file of
/// the longest key of `files` (dotted key → file it was given in) that is `field` or its prefix
/// ending at '.' or '[' ("lighting.changes" for "lighting.changes[0].light"), else `fallback`.
std::string FileOfField(const std::map<std::string, std::string>& files, std::string_view field,
                        const std::string& fallback);

/// A broken internal precondition or a failure of a library we call (GL, MuJoCo); not the user's
/// fault.
class InternalError : public std::runtime_error {
 public:
  explicit InternalError(const std::string& message) : std::runtime_error(message) {}
};

namespace internal {

inline void AppendValues(std::ostringstream&) {}

template <typename T, typename... Rest>
void AppendValues(std::ostringstream& out, const T& value, const Rest&... rest) {
  out << (out.tellp() > 0 ? ", " : "") << value;
  AppendValues(out, rest...);
}

/// Formats and throws the InternalError of a failed PVSIM_THROW_UNLESS.
template <typename... Values>
[[noreturn]] void ThrowUnless(const char* condition, const char* file, int line,
                              const Values&... values) {
  std::ostringstream detail;
  AppendValues(detail, values...);
  std::ostringstream message;
  message << "internal error: " << condition << " failed at " << file << ":" << line;
  if (sizeof...(values) > 0) message << " (" << detail.str() << ")";
  throw InternalError(message.str());
}

}  // namespace internal
}  // namespace pvsim

/// Always-on precondition check: throws InternalError naming the condition, the place and the
/// values.
#define PVSIM_THROW_UNLESS(condition, ...)                                           \
  do {                                                                               \
    if (!(condition)) {                                                              \
      ::pvsim::internal::ThrowUnless(#condition, __FILE__, __LINE__, ##__VA_ARGS__); \
    }                                                                                \
  } while (false)
