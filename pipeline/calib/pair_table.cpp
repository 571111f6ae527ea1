#include "pipeline/calib/pair_table.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include <nlohmann/json.hpp>

#include "common/files.h"

namespace pv {
namespace {

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\"'");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\"'");
  return s.substr(first, last - first + 1);
}

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> out;
  const bool delimited = line.find_first_of(",;") != std::string_view::npos;
  size_t i = 0;
  while (i <= line.size()) {
    if (delimited) {
      const size_t j = std::min(line.find_first_of(",;", i), line.size());
      out.push_back(trim(line.substr(i, j - i)));
      i = j + 1;
    } else {
      i = line.find_first_not_of(" \t\r", i);
      if (i == std::string_view::npos) break;
      const size_t j = std::min(line.find_first_of(" \t\r", i), line.size());
      out.push_back(line.substr(i, j - i));
      i = j;
    }
  }
  return out;
}

bool parseNumber(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty();
}

// Columns of the table: required ones (all must exist), then the optional ones present.
Expected<std::vector<int>> mapColumns(const std::vector<std::string>& present, const std::vector<std::string>& required,
                                      const std::vector<std::string>& optional, PairTable& t,
                                      const std::string& where) {
  std::vector<int> index;
  auto find = [&](const std::string& name) {
    const auto it = std::find(present.begin(), present.end(), name);
    return it == present.end() ? -1 : static_cast<int>(it - present.begin());
  };
  std::string missing;
  for (const auto& name : required) {
    const int k = find(name);
    if (k < 0) missing += (missing.empty() ? "" : ", ") + name;
    index.push_back(k);
    t.columns.push_back(name);
  }
  if (!missing.empty()) {
    std::string need;
    for (const auto& n : required) need += (need.empty() ? "" : ",") + n;
    return fail(Errc::kParse, where + ": missing column(s) " + missing + " (the header must name " + need + ")");
  }
  for (const auto& name : optional)
    if (const int k = find(name); k >= 0) {
      index.push_back(k);
      t.columns.push_back(name);
    }
  return index;
}

Expected<PairTable> parseCsv(std::string_view text, PairTable t, const std::vector<std::string>& required,
                             const std::vector<std::string>& optional) {
  std::vector<int> index;
  bool haveHeader = false;
  int lineNo = 0;
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t eol = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++lineNo;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    if (trim(line).empty()) continue;
    const auto fields = splitFields(line);
    const std::string where = t.source + ":" + std::to_string(lineNo);
    if (!haveHeader) {
      std::vector<std::string> names;
      for (auto f : fields) names.push_back(lower(trim(f)));
      auto idx = mapColumns(names, required, optional, t, where);
      if (!idx) return std::unexpected(idx.error());
      index = *idx;
      haveHeader = true;
      continue;
    }
    std::vector<double> row;
    for (size_t c = 0; c < index.size(); ++c) {
      const auto k = static_cast<size_t>(index[c]);
      if (k >= fields.size())
        return fail(Errc::kParse, where + ": " + std::to_string(fields.size()) + " fields, column " + t.columns[c] +
                                      " is field " + std::to_string(k + 1));
      double value = 0;
      if (!parseNumber(fields[k], value))
        return fail(Errc::kParse,
                    where + ": '" + std::string(fields[k]) + "' in column " + t.columns[c] + " is not a number");
      if (!std::isfinite(value)) return fail(Errc::kParse, where + ": column " + t.columns[c] + " is not finite");
      row.push_back(value);
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(lineNo);
  }
  if (!haveHeader) return fail(Errc::kParse, t.source + ": empty (no header line)");
  if (t.rows.empty()) return fail(Errc::kParse, t.source + ": no data rows after the header");
  return t;
}

Expected<PairTable> parseJson(std::string_view text, PairTable t, const std::vector<std::string>& required,
                              const std::vector<std::string>& optional) {
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
  if (doc.is_discarded()) return fail(Errc::kParse, t.source + ": not valid JSON");
  const nlohmann::json* list = &doc;
  if (doc.is_object() && doc.contains("pairs")) list = &doc["pairs"];
  if (!list->is_array()) return fail(Errc::kParse, t.source + ": expected a list of pairs or {\"pairs\": [...]}");
  if (list->empty()) return fail(Errc::kParse, t.source + ": no pairs");
  std::vector<std::string> present;
  for (const auto& item : *list)
    if (item.is_object())
      for (const auto& [key, value] : item.items())
        if (std::find(present.begin(), present.end(), lower(key)) == present.end()) present.push_back(lower(key));
  auto idx = mapColumns(present, required, optional, t, t.source);
  if (!idx) return std::unexpected(idx.error());
  int n = 0;
  for (const auto& item : *list) {
    ++n;
    const std::string where = t.source + ": pair " + std::to_string(n);
    if (!item.is_object()) return fail(Errc::kParse, where + " is not an object");
    std::vector<double> row;
    for (const auto& name : t.columns) {
      const nlohmann::json* v = nullptr;
      for (const auto& [key, value] : item.items())
        if (lower(key) == name) v = &value;
      if (!v) return fail(Errc::kParse, where + ": missing " + name);
      if (!v->is_number()) return fail(Errc::kParse, where + ": " + name + " is not a number");
      const double value = v->get<double>();
      if (!std::isfinite(value)) return fail(Errc::kParse, where + ": " + name + " is not finite");
      row.push_back(value);
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(n);
  }
  return t;
}

}  // namespace

int PairTable::column(std::string_view name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

std::string PairTable::where(size_t row) const {
  return source + ":" + std::to_string(row < lines.size() ? lines[row] : 0);
}

Expected<PairTable> parsePairTable(std::string_view text, std::string_view format, const std::string& source,
                                   const std::vector<std::string>& required, const std::vector<std::string>& optional) {
  PairTable t;
  t.source = source;
  if (format == "json") return parseJson(text, std::move(t), required, optional);
  return parseCsv(text, std::move(t), required, optional);
}

Expected<PairTable> readPairTable(const std::filesystem::path& path, const std::vector<std::string>& required,
                                  const std::vector<std::string>& optional) {
  auto text = readTextFile(path);
  if (!text) return std::unexpected(text.error());
  const auto first = text->find_first_not_of(" \t\r\n");
  const bool json =
      path.extension() == ".json" || (first != std::string::npos && ((*text)[first] == '[' || (*text)[first] == '{'));
  return parsePairTable(*text, json ? "json" : "csv", path.string(), required, optional);
}

}  // namespace pv
