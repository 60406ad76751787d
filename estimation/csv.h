// CSV with a header line, read with errors that name the file, the line and the column.
// Lines starting with '#' and blank lines are skipped; fields are trimmed; CRLF is accepted.
#ifndef COLLINEAR_ESTIMATION_CSV_H_
#define COLLINEAR_ESTIMATION_CSV_H_

#include <cstdint>
#include <fstream>
#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace collinear {

class CsvReader {
 public:
  // Opens the file and reads the header; throws InputError when the file cannot be read, is
  // empty, or the header has an empty or repeated column name.
  explicit CsvReader(const std::string& path);

  const std::string& path() const { return path_; }
  const std::vector<std::string>& columns() const { return columns_; }
  bool HasColumn(const std::string& name) const { return index_.count(name) > 0; }
  // Throws InputError naming the first missing column.
  void RequireColumns(std::initializer_list<const char*> names) const;

  // Advances to the next data row; false at the end. Throws InputError when the row has a
  // different number of fields than the header (a truncated or malformed line).
  bool NextRow();
  // 1-based line number of the current row.
  int line() const { return line_; }

  // Field accessors for the current row. Throw InputError (file, line, column) when the column is
  // absent, the field is empty, or it is not a finite number / an integer.
  const std::string& GetString(const std::string& column) const;
  double GetDouble(const std::string& column) const;
  int64_t GetInt(const std::string& column) const;
  // Empty field or absent column -> nullopt; otherwise as GetDouble.
  std::optional<double> GetOptionalDouble(const std::string& column) const;
  bool IsEmpty(const std::string& column) const;

  // An InputError at the current row and column.
  [[noreturn]] void Fail(const std::string& column, const std::string& what) const;

 private:
  std::string path_;
  std::ifstream in_;
  std::vector<std::string> columns_;
  std::map<std::string, int> index_;
  std::vector<std::string> fields_;
  int line_ = 0;
};

// Parses a finite double; false for anything else (empty, trailing junk, nan, inf).
bool ParseFiniteDouble(const std::string& text, double* value);
// Parses an integer; false for anything else.
bool ParseInt64(const std::string& text, int64_t* value);
// Splits one CSV line on commas and trims each field (no quoting: names never contain commas).
std::vector<std::string> SplitCsvLine(const std::string& line);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_CSV_H_
