// `pvsim report RUN_DIR`: a one-screen text summary of a finished run from its summary.json and
// log.csv.
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "core/errors.h"

namespace pvsim::cli {
namespace {

namespace fs = std::filesystem;

constexpr double kRadToDeg = 180.0 / M_PI;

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

LogTable ReadLog(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "", "cannot be read");
  LogTable table;
  std::string line;
  if (!std::getline(in, line))
    throw InputError(path.string(), "", "is empty (expected a header line)");
  table.names = SplitCsvLine(line);
  for (const std::string& name : table.names) table.columns[name];
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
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
      table.columns[table.names[i]].push_back(value);
    }
    ++table.rows;
  }
  return table;
}

nlohmann::json ReadSummary(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path.string(), "", "cannot be read");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& error) {
    throw InputError(path.string(), "", std::string("not valid JSON: ") + error.what());
  }
}

// A value of the summary, or `fallback` when the key is missing or has another type.
template <typename T>
T Get(const nlohmann::json& object, const char* key, const T& fallback) {
  if (!object.is_object() || !object.contains(key)) return fallback;
  try {
    return object.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    return fallback;
  }
}

// printf-style formatting into a string (checked by the compiler like printf).
__attribute__((format(printf, 1, 2))) std::string Format(const char* format, ...) {
  char text[1024];
  va_list arguments;
  va_start(arguments, format);
  std::vsnprintf(text, sizeof text, format, arguments);
  va_end(arguments);
  return text;
}

double Number(const nlohmann::json& value) {
  return value.is_number() ? value.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

std::string Vector3Text(const nlohmann::json& values, int decimals) {
  if (!values.is_array() || values.size() != 3) return "[?]";
  return Format("[%.*f, %.*f, %.*f]", decimals, Number(values[0]), decimals, Number(values[1]),
                decimals, Number(values[2]));
}

// The largest Euclidean norm over the rows of three columns, or NaN when a column is missing.
double MaxNorm3(const LogTable& log, const char* x, const char* y, const char* z) {
  const std::vector<double>* a = log.Find(x);
  const std::vector<double>* b = log.Find(y);
  const std::vector<double>* c = log.Find(z);
  if (!a || !b || !c || a->empty()) return std::numeric_limits<double>::quiet_NaN();
  double largest = 0.0;
  for (std::size_t i = 0; i < a->size(); ++i) {
    largest =
        std::max(largest, std::sqrt((*a)[i] * (*a)[i] + (*b)[i] * (*b)[i] + (*c)[i] * (*c)[i]));
  }
  return largest;
}

double MinOf(const LogTable& log, const char* name) {
  const std::vector<double>* column = log.Find(name);
  if (!column || column->empty()) return std::numeric_limits<double>::quiet_NaN();
  return *std::min_element(column->begin(), column->end());
}

std::string SizeText(std::uintmax_t bytes) {
  return bytes >= 1024 * 1024 ? Format("%.1f MB", bytes / (1024.0 * 1024.0))
                              : Format("%.1f kB", bytes / 1024.0);
}

std::string FormatReport(const fs::path& run_dir) {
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
  const nlohmann::json summary = ReadSummary(run_dir / "summary.json");
  if (!summary.is_object() || !summary.contains("outcome")) {
    throw InputError((run_dir / "summary.json").string(), "outcome",
                     "missing: not a pvsim run summary");
  }
  const LogTable log = ReadLog(run_dir / "log.csv");

  std::ostringstream out;
  out << Format("pvsim report: %s\n", run_dir.string().c_str());
  out << Format("  run         pvsim %s, seed %lld, %s features, %s motion, %s lighting\n",
                Get<std::string>(summary, "version", "?").c_str(),
                Get<long long>(summary, "seed", 0),
                Get<std::string>(summary, "features", "?").c_str(),
                Get<std::string>(summary, "motion", "?").c_str(),
                Get<std::string>(summary, "lighting", "?").c_str());
  const bool passed = Get(summary, "passed", false);
  out << Format("  outcome     %s after %d iterations: %s\n",
                Get<std::string>(summary, "outcome", "?").c_str(), Get(summary, "iterations", 0),
                Get<std::string>(summary, "detail", "").c_str());
  const nlohmann::json pass = summary.value("pass", nlohmann::json::object());
  out << Format("  verdict     %s (per axis <= %g mm and <= %g deg)\n",
                passed ? "PASSED" : "FAILED", Get(pass, "translation_mm", std::nan("")),
                Get(pass, "rotation_deg", std::nan("")));

  for (const char* which : {"initial_error", "final_error"}) {
    const nlohmann::json error = summary.value(which, nlohmann::json::object());
    out << Format("  %s t = %s mm (|t| %.4f)  θu = %s deg (|θu| %.5f)\n",
                  std::string(which) == "initial_error" ? "start error" : "final error",
                  Vector3Text(error.value("translation_mm", nlohmann::json()), 4).c_str(),
                  Get(error, "translation_norm_mm", std::nan("")),
                  Vector3Text(error.value("rotation_deg", nlohmann::json()), 5).c_str(),
                  Get(error, "rotation_norm_deg", std::nan("")));
  }
  const nlohmann::json norms = summary.value("feature_error_norm", nlohmann::json::object());
  const double initial_norm = Get(norms, "initial", std::nan(""));
  const double final_norm = Get(norms, "final", std::nan(""));
  out << Format("  |s - s*|    %.6g -> %.6g (x %.3g)\n", initial_norm, final_norm,
                initial_norm > 0.0 ? final_norm / initial_norm : std::nan(""));

  const std::vector<double>* time = log.Find("time_s");
  const double episode_time = time && !time->empty() ? time->back() : std::nan("");
  out << Format("  episode     %.2f s simulated in %d log rows, wall %.2f s\n", episode_time,
                log.rows, Get(summary, "wall_time_s", std::nan("")));
  out << Format(
      "  motion      peak |v| %.4f m/s, peak |ω| %.3f deg/s, min coverage %.3f, min manipulability "
      "%.4g\n",
      MaxNorm3(log, "v_x", "v_y", "v_z"), MaxNorm3(log, "w_x", "w_y", "w_z") * kRadToDeg,
      MinOf(log, "coverage"), MinOf(log, "manipulability"));

  const nlohmann::json timing = summary.value("timing_ms", nlohmann::json::object());
  const double total = Get(timing, "total", std::nan(""));
  std::string split;
  for (const char* stage : {"render", "features", "control", "physics"}) {
    const double ms = Get(timing, stage, std::nan(""));
    split += Format("%s%s %.3f (%.0f%%)", split.empty() ? "" : ", ", stage, ms,
                    total > 0.0 ? 100.0 * ms / total : std::nan(""));
  }
  out << Format("  timing      %.3f ms per iteration (median): %s\n", total, split.c_str());
  out << Format("  renderer    %s\n", Get<std::string>(summary, "gl_renderer", "?").c_str());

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
  out << Format("  files       %s/\n", run_dir.string().c_str());
  out << "              " << listing << "\n";
  if (!fs::exists(run_dir / "video.mp4")) out << "              (no video: run with --video)\n";
  return out.str();
}

}  // namespace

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
