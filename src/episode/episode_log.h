// The per-iteration log of an episode: a preallocated table of named numeric columns, written as
// CSV.
#pragma once

#include <string>
#include <vector>

#include "core/types.h"

namespace pvsim::episode {

/// A table with a fixed set of columns and room for a fixed number of rows, allocated once.
class EpisodeLog {
 public:
  /// Allocates `max_rows` rows of `columns.size()` values.
  EpisodeLog(std::vector<std::string> columns, int max_rows);

  /// The next row's storage (columns().size() values, zeroed); allocates nothing.
  /// @throws InternalError when the table is full.
  double* AppendRow();

  /// Forgets every row (the storage stays).
  void Clear() { rows_ = 0; }

  int rows() const { return rows_; }
  int max_rows() const { return static_cast<int>(table_.rows()); }
  const std::vector<std::string>& columns() const { return columns_; }
  /// Index of a column by name. @throws InternalError when there is none.
  int Column(const std::string& name) const;
  double value(int row, int column) const { return table_(row, column); }

  /// The table as CSV: a header line, then one line per row; numbers with 10 significant digits so
  /// that equal runs give byte-identical files.
  std::string ToCsv() const;

 private:
  std::vector<std::string> columns_;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
      table_;  // max_rows x columns
  int rows_ = 0;
};

}  // namespace pvsim::episode
