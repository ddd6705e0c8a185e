// Wilson intervals, type-7 percentiles and the grouping and tables of sweep results.
#include "sweeps/sweep_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include <nlohmann/json.hpp>

#include "core/errors.h"
#include "sweeps/sweep_draws.h"

namespace pvsim::sweeps {
namespace {

using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Spread SpreadOf(const std::vector<double>& values) {
  return {Percentile(values, 0.5), Percentile(values, 0.95)};
}

json Number(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

json SpreadJson(const Spread& spread) {
  return {{"median", Number(spread.median)}, {"p95", Number(spread.p95)}};
}

std::string Format(const char* format, double value) {
  if (!std::isfinite(value)) return "";
  char text[48];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

std::string LevelName(int level) { return level < 0 ? std::string("all") : std::to_string(level); }

std::string OutcomesText(const std::map<std::string, int>& outcomes) {
  std::string text;
  for (const auto& [outcome, count] : outcomes) {
    text += (text.empty() ? "" : " ") + outcome + ":" + std::to_string(count);
  }
  return text;
}

}  // namespace

ProportionInterval WilsonInterval(int successes, int n, double z) {
  PVSIM_THROW_UNLESS(successes >= 0 && successes <= n, successes, n);
  if (n == 0) return {0.0, 1.0};
  const double p = static_cast<double>(successes) / n;
  const double z2 = z * z;
  const double denominator = 1.0 + z2 / n;
  const double centre = (p + z2 / (2.0 * n)) / denominator;
  const double half = z / denominator * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double Percentile(std::vector<double> values, double p) {
  PVSIM_THROW_UNLESS(p >= 0.0 && p <= 1.0, p);
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }),
               values.end());
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double position = p * static_cast<double>(values.size() - 1);
  const std::size_t below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(values.size() - 1, below + 1);
  const double fraction = position - static_cast<double>(below);
  return values[below] + fraction * (values[above] - values[below]);
}

SweepResults SummarizeSweep(const std::vector<TrialRecord>& records, const spec::SweepSpec& sweep,
                            const std::vector<std::string>& controllers, std::int64_t seed,
                            int trials) {
  SweepResults results;
  results.seed = seed;
  results.trials = trials;
  const int levels = sweep.levels;
  const int columns = levels + 1;  // the last column gathers every level
  const std::size_t groups = controllers.size() * static_cast<std::size_t>(columns);
  std::vector<std::vector<const TrialRecord*>> members(groups);
  std::map<int, std::set<std::string>> controllers_of_trial;
  for (const TrialRecord& record : records) {
    const auto found = std::find(controllers.begin(), controllers.end(), record.controller);
    PVSIM_THROW_UNLESS(found != controllers.end(), record.controller);
    PVSIM_THROW_UNLESS(record.draw.level >= 0 && record.draw.level < levels, record.draw.level,
                       levels);
    const std::size_t c = static_cast<std::size_t>(found - controllers.begin());
    members[c * columns + record.draw.level].push_back(&record);
    members[c * columns + levels].push_back(&record);
    controllers_of_trial[record.draw.trial].insert(record.controller);
  }
  for (const auto& [trial, names] : controllers_of_trial) {
    if (names.size() == controllers.size()) ++results.complete_trials;
  }

  for (std::size_t c = 0; c < controllers.size(); ++c) {
    for (int column = 0; column < columns; ++column) {
      GroupResult group;
      group.controller = controllers[c];
      group.level = column < levels ? column : -1;
      if (group.level >= 0) {
        const LevelBin bin = MakeLevelBin(sweep, group.level);
        group.translation_mm = bin.translation_mm;
        group.rotation_deg = bin.rotation_deg;
      } else {
        group.translation_mm = sweep.translation_mm;
        group.rotation_deg = sweep.rotation_deg;
      }
      std::vector<double> translation, rotation, iterations, wall;
      for (const TrialRecord* record : members[c * columns + column]) {
        ++group.episodes;
        ++group.outcomes[record->outcome()];
        if (!record->reachable) {
          ++group.unreachable;
          continue;
        }
        const episode::EpisodeResult& result = record->result;
        ++group.ran;
        if (result.passed) ++group.passed;
        translation.push_back(result.final_error.translation_norm_mm);
        rotation.push_back(result.final_error.rotation_norm_deg);
        iterations.push_back(result.iterations);
        wall.push_back(result.wall_time_s);
      }
      group.rate = group.ran > 0 ? static_cast<double>(group.passed) / group.ran : kNaN;
      group.interval = WilsonInterval(group.passed, group.ran);
      group.translation_error_mm = SpreadOf(translation);
      group.rotation_error_deg = SpreadOf(rotation);
      group.iterations = SpreadOf(iterations);
      group.wall_time_s = SpreadOf(wall);
      results.groups.push_back(group);
    }
  }
  return results;
}

std::string ResultsCsv(const SweepResults& results) {
  std::string csv =
      "controller,level,t_min_mm,t_max_mm,r_min_deg,r_max_deg,episodes,unreachable,ran,passed,rate,"
      "rate_low95,rate_high95,t_err_median_mm,t_err_p95_mm,r_err_median_deg,r_err_p95_deg,"
      "iterations_median,iterations_p95,wall_median_s,wall_p95_s,outcomes\n";
  for (const GroupResult& g : results.groups) {
    csv += CsvField(g.controller, false) + "," + LevelName(g.level);
    for (double value :
         {g.translation_mm.min, g.translation_mm.max, g.rotation_deg.min, g.rotation_deg.max}) {
      csv += "," + Format("%.10g", value);
    }
    for (int count : {g.episodes, g.unreachable, g.ran, g.passed})
      csv += "," + std::to_string(count);
    for (double value :
         {g.rate, g.interval.low, g.interval.high, g.translation_error_mm.median,
          g.translation_error_mm.p95, g.rotation_error_deg.median, g.rotation_error_deg.p95,
          g.iterations.median, g.iterations.p95, g.wall_time_s.median, g.wall_time_s.p95}) {
      csv += "," + Format("%.10g", value);
    }
    csv += "," + OutcomesText(g.outcomes) + "\n";
  }
  return csv;
}

std::string ResultsJson(const SweepResults& results) {
  json groups = json::array();
  for (const GroupResult& g : results.groups) {
    groups.push_back({{"controller", g.controller},
                      {"level", g.level < 0 ? json("all") : json(g.level)},
                      {"translation_mm", {g.translation_mm.min, g.translation_mm.max}},
                      {"rotation_deg", {g.rotation_deg.min, g.rotation_deg.max}},
                      {"episodes", g.episodes},
                      {"unreachable", g.unreachable},
                      {"ran", g.ran},
                      {"passed", g.passed},
                      {"rate", Number(g.rate)},
                      {"rate_interval95", {g.interval.low, g.interval.high}},
                      {"outcomes", g.outcomes},
                      {"final_translation_error_mm", SpreadJson(g.translation_error_mm)},
                      {"final_rotation_error_deg", SpreadJson(g.rotation_error_deg)},
                      {"iterations", SpreadJson(g.iterations)},
                      {"wall_time_s", SpreadJson(g.wall_time_s)}});
  }
  const json document = {
      {"seed", results.seed},
      {"trials", results.trials},
      {"complete_trials", results.complete_trials},
      {"rate_definition", "passed the pass criteria / episodes whose start was reachable"},
      {"groups", groups}};
  return document.dump(2) + "\n";
}

std::string ResultsMarkdown(const SweepResults& results) {
  std::string md =
      "Sweep seed " + std::to_string(results.seed) + ", " +
      std::to_string(results.complete_trials) + " of " + std::to_string(results.trials) +
      " trials complete. Rate = passed the pass criteria among reachable starts, with its 95 % "
      "Wilson interval; errors are final norms (median / 95th percentile).\n\n";
  md +=
      "| controller | level | ‖t₀‖ mm | ‖θu₀‖ deg | n | unreachable | passed | rate | 95 % CI | "
      "‖t‖ mm med / p95 | ‖θu‖ deg med / p95 | iterations med / p95 | wall s med / p95 |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto pair = [](const Spread& spread, const char* format) {
    const std::string median = Format(format, spread.median);
    const std::string p95 = Format(format, spread.p95);
    return (median.empty() ? "—" : median) + " / " + (p95.empty() ? "—" : p95);
  };
  for (const GroupResult& g : results.groups) {
    const std::string rate = Format("%.1f %%", 100.0 * g.rate);
    md += "| " + g.controller + " | " + LevelName(g.level) + " | " +
          Format("%.4g", g.translation_mm.min) + "–" + Format("%.4g", g.translation_mm.max) +
          " | " + Format("%.4g", g.rotation_deg.min) + "–" + Format("%.4g", g.rotation_deg.max) +
          " | " + std::to_string(g.ran) + " | " + std::to_string(g.unreachable) + " | " +
          std::to_string(g.passed) + " | " + (rate.empty() ? "—" : rate) + " | " +
          Format("%.1f", 100.0 * g.interval.low) + "–" +
          Format("%.1f %%", 100.0 * g.interval.high) + " | " +
          pair(g.translation_error_mm, "%.3g") + " | " + pair(g.rotation_error_deg, "%.3g") +
          " | " + pair(g.iterations, "%.0f") + " | " + pair(g.wall_time_s, "%.2f") + " |\n";
  }
  return md;
}

}  // namespace pvsim::sweeps
