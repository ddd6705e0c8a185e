// Message formatting of pvsim's error types.
#include "core/errors.h"

namespace pvsim {
namespace {

std::string FormatInputError(const std::string& file, const std::string& field,
                             const std::string& problem) {
  std::string message = file.empty() ? std::string("input") : file;
  if (!field.empty()) message += ": " + field;
  message += ": " + problem;
  return message;
}

}  // namespace

InputError::InputError(const std::string& file, const std::string& field,
                       const std::string& problem)
    : std::runtime_error(FormatInputError(file, field, problem)),
      file_(file),
      field_(field),
      problem_(problem) {}

}  // namespace pvsim
