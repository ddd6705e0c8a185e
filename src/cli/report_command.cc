// `pvsim report RUN_DIR`: a one-screen text summary of a finished run from its summary.json and
// log.csv.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <memory>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "cli/commands.h"
#include "core/errors.h"
#include "core/types.h"
#include "episode/log_schema.h"
#include "outputs/json_integer.h"
#include "spec/episode_spec.h"

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;

/// log.csv as columns of numbers, addressed by header name.
struct LogTable {
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> columns;
  int rows = 0;

  const std::vector<double>* Find(const std::string& name) const {
    const auto found = columns.find(name);
    return found == columns.end() ? nullptr : &found->second;
  }
};

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream stream(line);
  std::string field;
  while (std::getline(stream, field, ',')) fields.push_back(field);
  return fields;
}

// The bounds of what `pvsim report` reads, each above what a run writes: a log has at most
// stop.max_iterations + 1 rows (123 columns for the six-joint arm, about 0.8 GB at the iteration
// cap); summary.json is a few kB.
constexpr std::uintmax_t kMaxReportLogBytes = std::uintmax_t{4} << 30;
constexpr std::uintmax_t kMaxReportSummaryBytes = std::uintmax_t{1} << 20;
constexpr std::size_t kMaxReportLogColumns = 4096;
constexpr int kMaxReportLogRows = spec::kMaxIterationCount + 1;

void CheckReportFileSize(const fs::path& path, std::uintmax_t cap) {
  std::error_code error;
  if (fs::file_size(path, error) > cap) {
    throw InputError(path.string(), "",
                     "is larger than " + std::to_string(cap >> 20) + " MiB, more than any run writes");
  }
}

// The columns the report reads: only their values are kept, so that the memory is at most
// kMaxReportLogRows of them whatever the log's width.
bool ReportReadsColumn(const std::string& name) {
  using episode::LogColumn;
  for (const LogColumn column :
       {LogColumn::kTime, LogColumn::kVx, LogColumn::kVy, LogColumn::kVz, LogColumn::kWx,
        LogColumn::kWy, LogColumn::kWz, LogColumn::kCoverage, LogColumn::kManipulability}) {
    if (name == episode::LogColumnName(column)) return true;
  }
  return false;
}

LogTable ReadLog(const fs::path& path) {
  CheckReportFileSize(path, kMaxReportLogBytes);
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "", "cannot be read");
  LogTable table;
  std::string line;
  if (!std::getline(in, line))
    throw InputError(path.string(), "", "is empty (expected a header line)");
  table.names = SplitCsvLine(line);
  if (table.names.size() > kMaxReportLogColumns) {
    throw InputError(path.string(), "header",
                     "has " + std::to_string(table.names.size()) + " columns, more than " +
                         std::to_string(kMaxReportLogColumns));
  }
  std::set<std::string> seen;
  for (std::size_t i = 0; i < table.names.size(); ++i) {
    const std::string& name = table.names[i];
    const std::string column = "column " + std::to_string(i + 1);
    if (name.empty()) throw InputError(path.string(), column, "has no name in the header");
    // A repeated name would merge two columns into one twice as long as the others.
    if (!seen.insert(name).second) {
      throw InputError(path.string(), column, "repeats the column name '" + name + "'");
    }
    if (ReportReadsColumn(name)) table.columns.emplace(name, std::vector<double>());
  }
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    if (table.rows == kMaxReportLogRows) {
      throw InputError(path.string(), "line " + std::to_string(line_number),
                       "more than " + std::to_string(kMaxReportLogRows) +
                           " rows, more than stop.max_iterations allows");
    }
    const std::vector<std::string> fields = SplitCsvLine(line);
    if (fields.size() != table.names.size()) {
      throw InputError(path.string(), "line " + std::to_string(line_number),
                       "has " + std::to_string(fields.size()) + " values, the header " +
                           std::to_string(table.names.size()));
    }
    for (std::size_t i = 0; i < fields.size(); ++i) {
      double value = std::numeric_limits<double>::quiet_NaN();
      try {
        value = std::stod(fields[i]);
      } catch (const std::exception&) {
        throw InputError(path.string(),
                         "line " + std::to_string(line_number) + ", " + table.names[i],
                         "not a number: '" + fields[i] + "'");
      }
      const auto kept = table.columns.find(table.names[i]);
      if (kept != table.columns.end()) kept->second.push_back(value);
    }
    ++table.rows;
  }
  return table;
}

nlohmann::json ReadSummary(const std::string& path) {
  CheckReportFileSize(path, kMaxReportSummaryBytes);
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot be read");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& error) {
    throw InputError(path, "", std::string("not valid JSON: ") + error.what());
  }
}

// A value of summary.json with its file and dotted name, so that a wrongly typed field is reported
// by both. A missing or null field reads as the fallback (NaN is written as null).
class SummaryField {
 public:
  SummaryField(const nlohmann::json* value, std::string file, std::string name)
      : value_(value), file_(std::move(file)), name_(std::move(name)) {}

  bool missing() const { return !value_ || value_->is_null(); }
  const nlohmann::json& json() const { return *value_; }

  SummaryField operator[](const char* key) const {
    const std::string name = name_.empty() ? key : name_ + "." + key;
    if (missing()) return {nullptr, file_, name};
    if (!value_->is_object()) Fail("an object");
    const auto found = value_->find(key);
    return {found == value_->end() ? nullptr : &*found, file_, name};
  }

  // Element `i` of an array field.
  SummaryField At(std::size_t i) const {
    return {&value_->at(i), file_, name_ + "[" + std::to_string(i) + "]"};
  }

  template <typename T>
  T As(const T& fallback) const {
    if (missing()) return fallback;
    if constexpr (std::is_same_v<T, bool>) {
      if (!value_->is_boolean()) Fail("true or false");
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (!value_->is_string()) Fail("a string");
    } else if constexpr (std::is_integral_v<T>) {
      return outputs::ExactJsonInteger<T>(*value_, file_, name_);  // 1e10 is not an int
    } else {
      if (!value_->is_number()) Fail("a number");
    }
    return value_->get<T>();
  }

  [[noreturn]] void Fail(const std::string& expected) const {
    throw InputError(file_, name_, "expected " + expected + ", got " + value_->type_name());
  }

 private:
  const nlohmann::json* value_;
  std::string file_;
  std::string name_;
};

// printf-style formatting into a string (checked by the compiler like printf).
__attribute__((format(printf, 1, 2))) std::string Format(const char* format, ...) {
  char text[1024];
  va_list arguments;
  va_start(arguments, format);
  std::vsnprintf(text, sizeof text, format, arguments);
  va_end(arguments);
  return text;
}

std::string Vector3Text(const SummaryField& field, int decimals) {
  if (field.missing()) return "[?]";
  if (!field.json().is_array() || field.json().size() != 3) field.Fail("a list of 3 numbers");
  std::array<double, 3> values;
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = field.At(i).As(std::nan(""));
  return Format("[%.*f, %.*f, %.*f]", decimals, values[0], decimals, values[1], decimals,
                values[2]);
}

using episode::LogColumn;
using episode::LogColumnName;

// The largest Euclidean norm over the rows of three columns, or NaN when a column is missing.
double MaxNorm3(const LogTable& log, LogColumn x, LogColumn y, LogColumn z) {
  const std::vector<double>* a = log.Find(LogColumnName(x));
  const std::vector<double>* b = log.Find(LogColumnName(y));
  const std::vector<double>* c = log.Find(LogColumnName(z));
  const std::size_t rows = a && b && c ? std::min({a->size(), b->size(), c->size()}) : 0;
  if (rows == 0) return std::numeric_limits<double>::quiet_NaN();
  double largest = 0.0;
  for (std::size_t i = 0; i < rows; ++i) {
    largest =
        std::max(largest, std::sqrt((*a)[i] * (*a)[i] + (*b)[i] * (*b)[i] + (*c)[i] * (*c)[i]));
  }
  return largest;
}

double MinOf(const LogTable& log, LogColumn name) {
  const std::vector<double>* column = log.Find(LogColumnName(name));
  if (!column || column->empty()) return std::numeric_limits<double>::quiet_NaN();
  return *std::min_element(column->begin(), column->end());
}


std::string SizeText(std::uintmax_t bytes) {
  return bytes >= 1024 * 1024 ? Format("%.1f MB", bytes / (1024.0 * 1024.0))
                              : Format("%.1f kB", bytes / 1024.0);
}

// The timing split, the renderer and the run directory's files.
std::string TimingAndFilesText(const SummaryField& summary, const fs::path& run_dir) {
  const double nan = std::nan("");
  std::string out;
  const SummaryField timing = summary["timing_ms"];
  const double total = timing["total"].As(nan);
  std::string split;
  for (const char* stage : {"render", "features", "control", "physics"}) {
    const double ms = timing[stage].As(nan);
    split += Format("%s%s %.3f (%.0f%%)", split.empty() ? "" : ", ", stage, ms,
                    total > 0.0 ? 100.0 * ms / total : std::nan(""));
  }
  out += Format("  timing      %.3f ms per iteration (median): %s\n", total, split.c_str());
  out += Format("  renderer    %s\n", summary["gl_renderer"].As<std::string>("?").c_str());

  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(run_dir)) {
    if (entry.is_regular_file()) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::string listing;
  for (const fs::path& file : files) {
    listing += (listing.empty() ? "" : ", ") + file.filename().string() + " (" +
               SizeText(fs::file_size(file)) + ")";
  }
  out += Format("  files       %s/\n", run_dir.string().c_str());
  out += "              " + listing + "\n";
  if (!fs::exists(run_dir / "video.mp4")) out += "              (no video: run with --video)\n";
  return out;
}

}  // namespace

std::string FormatReport(const std::string& run_dir_text) {
  const fs::path run_dir(run_dir_text);
  if (!fs::is_directory(run_dir)) {
    throw InputError(run_dir.string(), "", "not a run directory (no such folder)");
  }
  for (const char* name : {"summary.json", "log.csv"}) {
    if (!fs::is_regular_file(run_dir / name)) {
      throw InputError(
          run_dir.string(), name,
          "not a run directory (missing; a run holds spec.yaml, log.csv and summary.json)");
    }
  }
  const std::string summary_path = (run_dir / "summary.json").string();
  const nlohmann::json document = ReadSummary(summary_path);
  if (!document.is_object() || !document.contains("outcome")) {
    throw InputError(summary_path, "outcome", "missing: not a pvsim run summary");
  }
  const SummaryField summary(&document, summary_path, "");
  const LogTable log = ReadLog(run_dir / "log.csv");
  const double nan = std::nan("");

  std::ostringstream out;
  out << Format("pvsim report: %s\n", run_dir.string().c_str());
  out << Format("  run         pvsim %s, seed %lld, %s features, %s motion, %s lighting\n",
                summary["version"].As<std::string>("?").c_str(), summary["seed"].As<long long>(0),
                summary["features"].As<std::string>("?").c_str(),
                summary["motion"].As<std::string>("?").c_str(),
                summary["lighting"].As<std::string>("?").c_str());
  const bool passed = summary["passed"].As(false);
  out << Format("  outcome     %s after %d iterations: %s\n",
                summary["outcome"].As<std::string>("?").c_str(), summary["iterations"].As(0),
                summary["detail"].As<std::string>("").c_str());
  out << Format("  verdict     %s (per axis <= %g mm and <= %g deg)\n",
                passed ? "PASSED" : "FAILED", summary["pass"]["translation_mm"].As(nan),
                summary["pass"]["rotation_deg"].As(nan));

  for (const char* which : {"initial_error", "final_error"}) {
    const SummaryField error = summary[which];
    out << Format(
        "  %s t = %s mm (|t| %.4f)  θu = %s deg (|θu| %.5f)\n",
        std::string(which) == "initial_error" ? "start error" : "final error",
        Vector3Text(error["translation_mm"], 4).c_str(), error["translation_norm_mm"].As(nan),
        Vector3Text(error["rotation_deg"], 5).c_str(), error["rotation_norm_deg"].As(nan));
  }
  const double initial_norm = summary["feature_error_norm"]["initial"].As(nan);
  const double final_norm = summary["feature_error_norm"]["final"].As(nan);
  out << Format("  |s - s*|    %.6g -> %.6g (x %.3g)\n", initial_norm, final_norm,
                initial_norm > 0.0 ? final_norm / initial_norm : nan);

  const std::vector<double>* time = log.Find(LogColumnName(LogColumn::kTime));
  const double episode_time = time && !time->empty() ? time->back() : std::nan("");
  out << Format("  episode     %.2f s simulated in %d log rows, wall %.2f s\n", episode_time,
                log.rows, summary["wall_time_s"].As(nan));
  out << Format(
      "  motion      peak |v| %.4f m/s, peak |ω| %.3f deg/s, min coverage %.3f, min manipulability "
      "%.4g\n",
      MaxNorm3(log, LogColumn::kVx, LogColumn::kVy, LogColumn::kVz),
      MaxNorm3(log, LogColumn::kWx, LogColumn::kWy, LogColumn::kWz) * kRadToDeg,
      MinOf(log, LogColumn::kCoverage), MinOf(log, LogColumn::kManipulability));

  out << TimingAndFilesText(summary, run_dir);
  return out.str();
}

void AddReportCommand(CLI::App& app, CommandContext& context) {
  auto run_dir = std::make_shared<std::string>();
  CLI::App* command = app.add_subcommand("report", "Print a one-screen summary of a run directory");
  command->add_option("run_dir", *run_dir, "Run directory written by pvsim run")->required();
  command->callback([run_dir, &context] {
    std::fputs(FormatReport(*run_dir).c_str(), stdout);
    context.exit_code = 0;
  });
}

}  // namespace pvsim::cli
