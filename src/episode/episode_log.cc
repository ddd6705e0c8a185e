// Preallocated log rows and their CSV form.
#include "episode/episode_log.h"

#include <cmath>
#include <cstdio>

#include "core/errors.h"

namespace pvsim::episode {

EpisodeLog::EpisodeLog(std::vector<std::string> columns, int max_rows)
    : columns_(std::move(columns)), table_(max_rows, static_cast<Eigen::Index>(columns_.size())) {
  table_.setZero();
}

double* EpisodeLog::AppendRow() {
  PVSIM_THROW_UNLESS(rows_ < table_.rows(), rows_, table_.rows());
  table_.row(rows_).setZero();
  return table_.row(rows_++).data();
}

int EpisodeLog::Column(const std::string& name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (columns_[i] == name) return static_cast<int>(i);
  }
  PVSIM_THROW_UNLESS(false, "no log column", name);
}

std::string EpisodeLog::ToCsv() const {
  std::string csv;
  for (std::size_t i = 0; i < columns_.size(); ++i) csv += (i ? "," : "") + columns_[i];
  csv += '\n';
  char number[32];
  for (int row = 0; row < rows_; ++row) {
    for (Eigen::Index column = 0; column < table_.cols(); ++column) {
      const double value = table_(row, column);
      if (std::isfinite(value)) {
        std::snprintf(number, sizeof(number), "%.10g", value);
      } else {
        std::snprintf(number, sizeof(number), "%s",
                      std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf"));
      }
      if (column) csv += ',';
      csv += number;
    }
    csv += '\n';
  }
  return csv;
}

}  // namespace pvsim::episode
