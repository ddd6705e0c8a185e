// Message formatting of pvsim's error types.
#include "core/errors.h"

#include <algorithm>

namespace pvsim {
namespace {

// The length of the well-formed UTF-8 sequence at text[at] (1 to 4), or 0 when none starts there
// (a stray continuation byte, a lead byte cut short, an overlong or surrogate form).
std::size_t Utf8SequenceLength(const std::string& text, std::size_t at) {
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  const unsigned char lead = byte(at);
  if (lead < 0x80) return 1;
  std::size_t length = 0;
  unsigned char low = 0x80;
  unsigned char high = 0xBF;
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3;
    if (lead == 0xE0) low = 0xA0;   // no overlong form
    if (lead == 0xED) high = 0x9F;  // no surrogate
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4;
    if (lead == 0xF0) low = 0x90;
    if (lead == 0xF4) high = 0x8F;  // nothing beyond U+10FFFF
  } else {
    return 0;
  }
  if (at + length > text.size()) return 0;
  if (byte(at + 1) < low || byte(at + 1) > high) return 0;
  for (std::size_t i = 2; i < length; ++i) {
    if ((byte(at + i) & 0xC0) != 0x80) return 0;
  }
  return length;
}

// `text` with every byte that does not belong to a well-formed UTF-8 sequence replaced by U+FFFD:
// a library's message may quote one byte of a multi-byte character (yaml-cpp: "unknown escape
// character"), and a message that is not UTF-8 cannot become a Python exception's text.
std::string ValidUtf8(const std::string& text) {
  std::string valid;
  valid.reserve(text.size());
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t length = Utf8SequenceLength(text, at);
    if (length == 0) {
      valid += "\xEF\xBF\xBD";
      ++at;
    } else {
      valid.append(text, at, length);
      at += length;
    }
  }
  return valid;
}

// `text` on one line of at most `max_bytes` (plus the ellipsis): line breaks and other control
// characters become spaces, bytes outside well-formed UTF-8 become U+FFFD, and a longer text is
// cut at a character boundary, so that whatever an input echoes (a name, a library's message),
// the error stays one short line of text.
std::string OneLine(const std::string& text, std::size_t max_bytes) {
  std::string line = text.substr(0, std::min(text.size(), max_bytes));
  const bool cut = line.size() < text.size();
  if (cut) {
    while (!line.empty() && (static_cast<unsigned char>(text[line.size()]) & 0xC0) == 0x80) {
      line.pop_back();  // keep a UTF-8 sequence whole
    }
  }
  line = ValidUtf8(line);
  for (char& c : line) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) c = ' ';
  }
  if (cut) line += "…";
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
