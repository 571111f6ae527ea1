#pragma once
// Measured point pairs as a table of named numeric columns, read from CSV or JSON.
// CSV: a header line naming the columns (any order, extra columns ignored), then one
// row per line; separators ',' ';' or whitespace; '#' starts a comment; blank lines skipped.
// JSON: a list of objects, or {"pairs": [...]}, each object holding the columns as numbers.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "common/error.h"

namespace pv {

struct PairTable {
  std::vector<std::string> columns;  // required columns, then the optional ones that exist
  std::vector<std::vector<double>> rows;
  std::vector<int> lines;  // 1-based source line of each row (JSON: 1-based index)
  std::string source;      // file name, for messages

  // Index of a column in `columns`, -1 when absent.
  int column(std::string_view name) const;
  // "file:line" of row i, for messages.
  std::string where(size_t row) const;
};

// Errors (Errc::kParse, naming the file and line): a required column missing from the header,
// a row with too few fields, a field that is not a number or is not finite, an empty table.
// Errc::kNotFound when the file cannot be read.
Expected<PairTable> readPairTable(const std::filesystem::path& path, const std::vector<std::string>& required,
                                  const std::vector<std::string>& optional);

// The same from text; `format` is "csv" or "json"; `source` names it in messages.
Expected<PairTable> parsePairTable(std::string_view text, std::string_view format, const std::string& source,
                                   const std::vector<std::string>& required, const std::vector<std::string>& optional);

}  // namespace pv
