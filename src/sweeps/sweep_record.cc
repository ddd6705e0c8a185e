// Trial records as JSON lines (lossless, for resuming and merging) and CSV rows (for people and
// plots).
#include "sweeps/sweep_record.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "outputs/json_integer.h"

namespace pvsim::sweeps {
namespace {

using nlohmann::json;

// JSON has no NaN or infinity: a non-finite number is written as null and read back as NaN.
json Number(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

double ReadNumber(const json& value) {
  return value.is_null() ? std::numeric_limits<double>::quiet_NaN() : value.get<double>();
}

json VectorJson(const Eigen::Vector3d& v) {
  return json::array({Number(v.x()), Number(v.y()), Number(v.z())});
}

/// A field of a record line with the wrong shape.
class RecordError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

Eigen::Vector3d ReadVector(const json& value) {
  if (!value.is_array() || value.size() != 3)
    throw RecordError("expected [x, y, z], got " + value.dump());
  return {ReadNumber(value[0]), ReadNumber(value[1]), ReadNumber(value[2])};
}

json PoseErrorJson(const episode::PoseErrorReport& error) {
  return {{"translation_mm", VectorJson(error.translation_mm)},
          {"rotation_deg", VectorJson(error.rotation_deg)},
          {"translation_norm_mm", Number(error.translation_norm_mm)},
          {"rotation_norm_deg", Number(error.rotation_norm_deg)}};
}

episode::PoseErrorReport ReadPoseError(const json& value) {
  episode::PoseErrorReport error;
  error.translation_mm = ReadVector(value.at("translation_mm"));
  error.rotation_deg = ReadVector(value.at("rotation_deg"));
  error.translation_norm_mm = ReadNumber(value.at("translation_norm_mm"));
  error.rotation_norm_deg = ReadNumber(value.at("rotation_norm_deg"));
  return error;
}

std::string CsvNumber(double value) {
  if (!std::isfinite(value)) return "nan";
  char text[40];
  std::snprintf(text, sizeof(text), "%.10g", value);
  return text;
}

bool SameVector(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  for (int i = 0; i < 3; ++i) {
    if (!(a[i] == b[i]) && !(std::isnan(a[i]) && std::isnan(b[i]))) return false;
  }
  return true;
}

bool SameNumber(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// An outcome as records write it: kUnreachableOutcome, or an Outcome's name.
void ReadOutcome(const std::string& text, TrialRecord& record) {
  record.reachable = text != kUnreachableOutcome;
  if (!record.reachable) return;
  const std::optional<episode::Outcome> outcome = ParseEnum<episode::Outcome>(text);
  if (!outcome) throw RecordError("unknown outcome \"" + text + "\"");
  record.result.outcome = *outcome;
}

bool SamePoseError(const episode::PoseErrorReport& a, const episode::PoseErrorReport& b) {
  return SameVector(a.translation_mm, b.translation_mm) &&
         SameVector(a.rotation_deg, b.rotation_deg) &&
         SameNumber(a.translation_norm_mm, b.translation_norm_mm) &&
         SameNumber(a.rotation_norm_deg, b.rotation_norm_deg);
}

// The results compared field by field; timings are ignored.
bool SameEpisodeResult(const episode::EpisodeResult& a, const episode::EpisodeResult& b) {
  return a.passed == b.passed && a.iterations == b.iterations &&
         SamePoseError(a.initial_error, b.initial_error) &&
         SamePoseError(a.final_error, b.final_error) &&
         SameNumber(a.initial_error_norm, b.initial_error_norm) &&
         SameNumber(a.final_error_norm, b.final_error_norm) && a.detail == b.detail &&
         a.start_branch == b.start_branch;
}

}  // namespace

std::string TrialRecord::outcome() const {
  return reachable ? std::string(ToString(result.outcome)) : std::string(kUnreachableOutcome);
}

TrialRecord MakeTrialRecord(std::int64_t seed, const std::string& controller, const TrialDraw& draw,
                            const episode::EpisodeResult& result) {
  TrialRecord record;
  record.seed = seed;
  record.controller = controller;
  record.draw = draw;
  record.result = result;
  return record;
}

TrialRecord MakeUnreachableRecord(std::int64_t seed, const std::string& controller,
                                  const TrialDraw& draw, const std::string& problem) {
  TrialRecord record;
  record.seed = seed;
  record.controller = controller;
  record.draw = draw;
  record.reachable = false;
  episode::EpisodeResult& result = record.result;
  result.passed = false;
  result.final_error.translation_mm.setConstant(std::numeric_limits<double>::quiet_NaN());
  result.final_error.rotation_deg.setConstant(std::numeric_limits<double>::quiet_NaN());
  result.final_error.translation_norm_mm = std::numeric_limits<double>::quiet_NaN();
  result.final_error.rotation_norm_deg = std::numeric_limits<double>::quiet_NaN();
  result.initial_error = result.final_error;
  result.initial_error_norm = std::numeric_limits<double>::quiet_NaN();
  result.final_error_norm = std::numeric_limits<double>::quiet_NaN();
  result.detail = problem;
  return record;
}

std::string TrialJsonLine(const TrialRecord& record) {
  const TrialDraw& draw = record.draw;
  json line;
  line["trial"] = draw.trial;
  line["controller"] = record.controller;
  line["level"] = draw.level;
  line["seed"] = record.seed;
  line["offset"] = {{"translation_m", VectorJson(draw.translation_m)},
                    {"rotation_thetau_deg", VectorJson(draw.rotation_deg)},
                    {"translation_norm_mm", draw.translation_norm_mm},
                    {"rotation_norm_deg", draw.rotation_norm_deg}};
  line["lighting_seed_offset"] =
      draw.random_lighting ? json(draw.lighting_seed_offset) : json(nullptr);
  const episode::EpisodeResult& result = record.result;
  line["outcome"] = record.outcome();
  line["passed"] = result.passed;
  line["iterations"] = result.iterations;
  line["final_error"] = PoseErrorJson(result.final_error);
  line["initial_error"] = PoseErrorJson(result.initial_error);
  line["feature_error_norm"] = {{"initial", Number(result.initial_error_norm)},
                                {"final", Number(result.final_error_norm)}};
  line["wall_time_s"] = result.wall_time_s;
  line["timing_ms"] = {{"render", result.timing_ms.render},
                       {"features", result.timing_ms.features},
                       {"control", result.timing_ms.control},
                       {"physics", result.timing_ms.physics},
                       {"total", result.timing_ms.total}};
  line["detail"] = result.detail;
  line["start_branch"] = result.start_branch == episode::StartBranch::kUnchecked
                             ? json(nullptr)
                             : json(ToString(result.start_branch));
  line["run_set"] = record.run_sets;
  return line.dump() + "\n";
}

TrialRecord ParseTrialJson(const std::string& line, const std::string& file, int line_number) {
  const std::string field = "line " + std::to_string(line_number);
  try {
    const json value = json::parse(line);
    TrialRecord record;
    TrialDraw& draw = record.draw;
    draw.trial = outputs::ExactJsonInteger<int>(value.at("trial"), file, field + ", trial");
    record.controller = value.at("controller").get<std::string>();
    draw.level = outputs::ExactJsonInteger<int>(value.at("level"), file, field + ", level");
    record.seed = outputs::ExactJsonInteger<std::int64_t>(value.at("seed"), file, field + ", seed");
    const json& offset = value.at("offset");
    draw.translation_m = ReadVector(offset.at("translation_m"));
    draw.rotation_deg = ReadVector(offset.at("rotation_thetau_deg"));
    draw.translation_norm_mm = ReadNumber(offset.at("translation_norm_mm"));
    draw.rotation_norm_deg = ReadNumber(offset.at("rotation_norm_deg"));
    const json& lighting = value.at("lighting_seed_offset");
    draw.random_lighting = !lighting.is_null();
    if (draw.random_lighting) {
      draw.lighting_seed_offset =
          outputs::ExactJsonInteger<std::int64_t>(lighting, file, field + ", lighting_seed_offset");
    }
    ReadOutcome(value.at("outcome").get<std::string>(), record);
    episode::EpisodeResult& result = record.result;
    result.passed = value.at("passed").get<bool>();
    result.iterations =
        outputs::ExactJsonInteger<int>(value.at("iterations"), file, field + ", iterations");
    result.final_error = ReadPoseError(value.at("final_error"));
    result.initial_error = ReadPoseError(value.at("initial_error"));
    result.initial_error_norm = ReadNumber(value.at("feature_error_norm").at("initial"));
    result.final_error_norm = ReadNumber(value.at("feature_error_norm").at("final"));
    result.wall_time_s = ReadNumber(value.at("wall_time_s"));
    const json& timing = value.at("timing_ms");
    result.timing_ms.render = ReadNumber(timing.at("render"));
    result.timing_ms.features = ReadNumber(timing.at("features"));
    result.timing_ms.control = ReadNumber(timing.at("control"));
    result.timing_ms.physics = ReadNumber(timing.at("physics"));
    result.timing_ms.total = ReadNumber(timing.at("total"));
    result.detail = value.at("detail").get<std::string>();
    // Records written before the field existed have none: unchecked.
    if (value.contains("start_branch") && !value.at("start_branch").is_null()) {
      const std::string branch = value.at("start_branch").get<std::string>();
      const std::optional<episode::StartBranch> parsed = ParseEnum<episode::StartBranch>(branch);
      if (!parsed || *parsed == episode::StartBranch::kUnchecked) {
        throw RecordError("unknown start_branch \"" + branch + "\"");
      }
      result.start_branch = *parsed;
    }
    if (value.contains("run_set"))
      record.run_sets = value.at("run_set").get<std::vector<std::string>>();
    if (draw.trial < 0) throw InputError(file, field, "negative trial index");
    return record;
  } catch (const json::exception& error) {
    throw InputError(file, field, std::string("not a trial record: ") + error.what());
  } catch (const RecordError& error) {
    throw InputError(file, field, std::string("not a trial record: ") + error.what());
  }
}

std::string CsvField(const std::string& text, bool always_quote) {
  if (!always_quote && text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += c == '\n' ? ' ' : c;
  }
  return quoted + "\"";
}

std::string TrialCsvHeader() {
  return "trial,controller,level,seed,offset_t_x_mm,offset_t_y_mm,offset_t_z_mm,offset_t_norm_mm,"
         "offset_r_x_deg,offset_r_y_deg,offset_r_z_deg,offset_r_norm_deg,lighting_seed_offset,"
         "outcome,"
         "passed,iterations,t_x_mm,t_y_mm,t_z_mm,t_norm_mm,r_x_deg,r_y_deg,r_z_deg,r_norm_deg,"
         "initial_t_norm_mm,initial_r_norm_deg,initial_error_norm,final_error_norm,wall_time_s,"
         "iteration_ms,render_ms,start_branch,detail\n";
}

std::string TrialCsvRow(const TrialRecord& record) {
  const TrialDraw& draw = record.draw;
  std::string row = std::to_string(draw.trial) + "," + CsvField(record.controller, true) + "," +
                    std::to_string(draw.level) + "," + std::to_string(record.seed);
  auto add = [&row](double value) { row += "," + CsvNumber(value); };
  for (int i = 0; i < 3; ++i) add(draw.translation_m[i] * 1e3);
  add(draw.translation_norm_mm);
  for (int i = 0; i < 3; ++i) add(draw.rotation_deg[i]);
  add(draw.rotation_norm_deg);
  row += "," + (draw.random_lighting ? std::to_string(draw.lighting_seed_offset) : std::string());
  const episode::EpisodeResult& result = record.result;
  row += "," + record.outcome() + "," + (result.passed ? "1" : "0") + "," +
         std::to_string(result.iterations);
  for (int i = 0; i < 3; ++i) add(result.final_error.translation_mm[i]);
  add(result.final_error.translation_norm_mm);
  for (int i = 0; i < 3; ++i) add(result.final_error.rotation_deg[i]);
  add(result.final_error.rotation_norm_deg);
  add(result.initial_error.translation_norm_mm);
  add(result.initial_error.rotation_norm_deg);
  add(result.initial_error_norm);
  add(result.final_error_norm);
  add(result.wall_time_s);
  add(result.timing_ms.total);
  add(result.timing_ms.render);
  return row + "," + ToString(result.start_branch) + "," + CsvField(result.detail, true) + "\n";
}

bool SameResult(const TrialRecord& a, const TrialRecord& b) {
  const TrialDraw& x = a.draw;
  const TrialDraw& y = b.draw;
  return a.seed == b.seed && a.controller == b.controller && x.trial == y.trial &&
         x.level == y.level && SameVector(x.translation_m, y.translation_m) &&
         SameVector(x.rotation_deg, y.rotation_deg) && x.random_lighting == y.random_lighting &&
         x.lighting_seed_offset == y.lighting_seed_offset && a.outcome() == b.outcome() &&
         SameEpisodeResult(a.result, b.result);
}

}  // namespace pvsim::sweeps
