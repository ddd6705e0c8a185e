// Message formatting of pvsim's error types.
#include "core/errors.h"

#include <algorithm>

namespace pvsim {
namespace {

// `text` on one line of at most `max_bytes` (plus the ellipsis): line breaks and other control
// characters become spaces, and a longer text is cut at a character boundary, so that whatever
// an input echoes (a name, a library's message), the error stays one short line.
std::string OneLine(const std::string& text, std::size_t max_bytes) {
  std::string line = text.substr(0, std::min(text.size(), max_bytes));
  if (line.size() < text.size()) {
    while (!line.empty() && (static_cast<unsigned char>(text[line.size()]) & 0xC0) == 0x80) {
      line.pop_back();  // keep a UTF-8 sequence whole
    }
    line += "…";
  }
  for (char& c : line) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) c = ' ';
  }
  return line;
}

std::string FormatInputError(const std::string& file, const std::string& field,
                             const std::string& problem) {
  std::string message = file.empty() ? std::string("input") : OneLine(file, kMaxErrorFileBytes);
  if (!field.empty()) message += ": " + OneLine(field, kMaxErrorFieldBytes);
  message += ": " + OneLine(problem, kMaxErrorProblemBytes);
  return message;
}

}  // namespace

std::string RefusedValueText(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

InputError::InputError(const std::string& file, const std::string& field,
                       const std::string& problem)
    : std::runtime_error(FormatInputError(file, field, problem)),
      file_(file),
      field_(field),
      problem_(problem) {}

std::string FileOfField(const std::map<std::string, std::string>& files, std::string_view field,
                        const std::string& fallback) {
  const std::string* found = nullptr;
  std::size_t found_length = 0;
  for (const auto& [key, file] : files) {
    if (key.size() < found_length || field.substr(0, key.size()) != key) continue;
    if (field.size() > key.size() && field[key.size()] != '.' && field[key.size()] != '[') continue;
    found = &file;
    found_length = key.size();
  }
  return found ? *found : fallback;
}

}  // namespace pvsim
