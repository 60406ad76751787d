#include "estimation/csv.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "estimation/errors.h"

namespace collinear {
namespace {
std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r' || s[b] == '\n')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r' || s[e - 1] == '\n')) {
    --e;
  }
  return s.substr(b, e - b);
}
bool IsSkippable(const std::string& trimmed) { return trimmed.empty() || trimmed[0] == '#'; }
}  // namespace

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    out.push_back(Trim(line.substr(start, comma == std::string::npos ? std::string::npos
                                                                     : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

bool ParseFiniteDouble(const std::string& text, double* value) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) return false;
  *value = v;
  return true;
}

bool ParseInt64(const std::string& text, int64_t* value) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0' || errno == ERANGE) return false;
  *value = v;
  return true;
}

CsvReader::CsvReader(const std::string& path) : path_(path), in_(path) {
  if (!in_) throw InputError(path, 0, "", "cannot open the file");
  std::string raw;
  while (std::getline(in_, raw)) {
    ++line_;
    const std::string t = Trim(raw);
    if (IsSkippable(t)) continue;
    columns_ = SplitCsvLine(t);
    for (size_t i = 0; i < columns_.size(); ++i) {
      if (columns_[i].empty()) throw InputError(path, line_, "", "empty column name in the header");
      if (!index_.emplace(columns_[i], static_cast<int>(i)).second) {
        throw InputError(path, line_, columns_[i], "column appears twice in the header");
      }
    }
    return;
  }
  throw InputError(path, 0, "", "the file is empty (no header line)");
}

void CsvReader::RequireColumns(std::initializer_list<const char*> names) const {
  for (const char* n : names) {
    if (!HasColumn(n)) {
      throw InputError(path_, 1, n, "missing column in the header");
    }
  }
}

bool CsvReader::NextRow() {
  std::string raw;
  while (std::getline(in_, raw)) {
    ++line_;
    const std::string t = Trim(raw);
    if (IsSkippable(t)) continue;
    fields_ = SplitCsvLine(t);
    if (fields_.size() != columns_.size()) {
      throw InputError(path_, line_, "",
                       "expected " + std::to_string(columns_.size()) + " fields, found " +
                           std::to_string(fields_.size()) + " (truncated or malformed line)");
    }
    return true;
  }
  if (in_.bad()) throw InputError(path_, line_, "", "read error");
  return false;
}

void CsvReader::Fail(const std::string& column, const std::string& what) const {
  throw InputError(path_, line_, column, what);
}

const std::string& CsvReader::GetString(const std::string& column) const {
  const auto it = index_.find(column);
  if (it == index_.end()) Fail(column, "missing column");
  const std::string& v = fields_[it->second];
  if (v.empty()) Fail(column, "empty field");
  return v;
}

bool CsvReader::IsEmpty(const std::string& column) const {
  const auto it = index_.find(column);
  return it == index_.end() || fields_[it->second].empty();
}

double CsvReader::GetDouble(const std::string& column) const {
  const std::string& s = GetString(column);
  double v;
  if (!ParseFiniteDouble(s, &v)) Fail(column, "'" + s + "' is not a finite number");
  return v;
}

int64_t CsvReader::GetInt(const std::string& column) const {
  const std::string& s = GetString(column);
  int64_t v;
  if (!ParseInt64(s, &v)) Fail(column, "'" + s + "' is not an integer");
  return v;
}

std::optional<double> CsvReader::GetOptionalDouble(const std::string& column) const {
  if (IsEmpty(column)) return std::nullopt;
  return GetDouble(column);
}

}  // namespace collinear
