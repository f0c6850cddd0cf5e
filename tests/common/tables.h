// Result tables read back from the files the programs write: CSV (RFC 4180, as written by
// experiments/common/report.h and the dataset and trajectory writers) and GitHub Markdown tables
// (Table::ToMarkdown), as a header of column names and rows of cells.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "tests/common/files.h"

namespace ecotraj::test {

/// A table of text cells. Every row has one cell per header column (the parsers record a test
/// failure for a row that does not).
struct TextTable {
  std::string title;  ///< Markdown: the bold line above the table, without the asterisks
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  std::size_t num_rows() const { return rows.size(); }
  bool HasColumn(const std::string& name) const {
    return std::find(header.begin(), header.end(), name) != header.end();
  }
  /// The index of column `name`; throws std::out_of_range naming it when there is none.
  std::size_t Column(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::out_of_range("the table has no column '" + name + "'");
    return static_cast<std::size_t>(it - header.begin());
  }
  const std::string& Cell(std::size_t row, const std::string& column) const {
    return rows.at(row).at(Column(column));
  }
  /// The cell as a number (see ParseNumber).
  double Number(std::size_t row, const std::string& column) const;
  /// Every cell of the column as a number.
  std::vector<double> Numbers(const std::string& column) const {
    std::vector<double> x;
    for (std::size_t r = 0; r < rows.size(); ++r) x.push_back(Number(r, column));
    return x;
  }
  /// The first row whose cells equal `values` in the named columns; throws std::out_of_range
  /// when there is none.
  std::size_t Find(const std::vector<std::pair<std::string, std::string>>& values) const {
    for (std::size_t r = 0; r < rows.size(); ++r) {
      bool all = true;
      for (const auto& [column, value] : values) all = all && Cell(r, column) == value;
      if (all) return r;
    }
    std::string what = "no row with";
    for (const auto& [column, value] : values) what += " " + column + " = '" + value + "'";
    throw std::out_of_range(what);
  }
};

/// Whether the whole of `text` reads as a number (as ParseNumber does).
inline bool IsNumber(const std::string& text) {
  char* end = nullptr;
  std::strtod(text.c_str(), &end);
  return !text.empty() && *end == '\0';
}

/// The whole of `text` as a number (strtod: decimal, exponent, "nan", "inf"); a test failure
/// naming `where` and NaN when it is empty or has anything else in it.
inline double ParseNumber(const std::string& text, const std::string& where = {}) {
  if (!IsNumber(text)) {
    ADD_FAILURE() << where << ": '" << text << "' is not a number";
    return std::nan("");
  }
  return std::strtod(text.c_str(), nullptr);
}

inline double TextTable::Number(std::size_t row, const std::string& column) const {
  return ParseNumber(Cell(row, column), "row " + std::to_string(row + 1) + " column " + column);
}

/// CSV: the first record is the header. Quoted fields may hold commas, doubled quotes and line
/// breaks; records end with "\n" (or "\r\n"); a final line break does not start a record.
inline TextTable ParseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool quoted = false, any = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    any = true;
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      record.push_back(field);
      field.clear();
    } else if (c == '\n' || (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n')) {
      if (c == '\r') ++i;
      record.push_back(field);
      records.push_back(record);
      record.clear();
      field.clear();
      any = false;
    } else {
      field += c;
    }
  }
  EXPECT_FALSE(quoted) << "the CSV ends inside a quoted field";
  if (any) {
    record.push_back(field);
    records.push_back(record);
  }
  TextTable table;
  if (records.empty()) return table;
  table.header = records.front();
  for (std::size_t r = 1; r < records.size(); ++r) {
    EXPECT_EQ(records[r].size(), table.header.size())
        << "CSV record " << r + 1 << " has " << records[r].size() << " fields, the header "
        << table.header.size();
    records[r].resize(table.header.size());
    table.rows.push_back(records[r]);
  }
  return table;
}

/// A Markdown table: an optional title line `**...**` and blank line, the header line, the
/// `|---|` separator, one line per row. Cells are trimmed, `\|` reads as `|` (in the title too).
inline TextTable ParseMarkdownTable(const std::string& text) {
  const auto cells = [](const std::string& line) {
    std::vector<std::string> out;
    std::string cell;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
        cell += '|';
        ++i;
      } else if (line[i] == '|') {
        const std::size_t b = cell.find_first_not_of(' '), e = cell.find_last_not_of(' ');
        out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
        cell.clear();
      } else {
        cell += line[i];
      }
    }
    return out;
  };
  TextTable table;
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::size_t k = 0;
  if (k < lines.size() && lines[k].size() >= 4 && lines[k].compare(0, 2, "**") == 0 &&
      lines[k].compare(lines[k].size() - 2, 2, "**") == 0) {
    const std::string title = lines[k].substr(2, lines[k].size() - 4);
    for (std::size_t i = 0; i < title.size(); ++i) {
      if (title[i] == '\\' && i + 1 < title.size() && title[i + 1] == '|') continue;
      table.title += title[i];
    }
    ++k;
    EXPECT_TRUE(k < lines.size() && lines[k].empty()) << "no blank line after the title";
    ++k;
  }
  if (k >= lines.size() || lines[k].empty() || lines[k][0] != '|') {
    ADD_FAILURE() << "no Markdown table header";
    return table;
  }
  table.header = cells(lines[k++]);
  EXPECT_TRUE(k < lines.size() && lines[k].find_first_not_of("|-: ") == std::string::npos)
      << "no |---| separator below the header";
  for (++k; k < lines.size(); ++k) {
    if (lines[k].empty()) break;
    std::vector<std::string> row = cells(lines[k]);
    EXPECT_EQ(row.size(), table.header.size()) << "Markdown row: " << lines[k];
    row.resize(table.header.size());
    table.rows.push_back(row);
  }
  return table;
}

inline TextTable ReadCsvFile(const std::filesystem::path& path) {
  return ParseCsv(ReadBytes(path));
}
inline TextTable ReadMarkdownFile(const std::filesystem::path& path) {
  return ParseMarkdownTable(ReadBytes(path));
}

/// A table whose every cell is a number: the header and the rows parsed by ParseNumber.
struct NumericTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  /// The index of column `name`; throws std::out_of_range naming it when there is none.
  int Column(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::out_of_range("the table has no column '" + name + "'");
    return static_cast<int>(it - header.begin());
  }
};

inline NumericTable ToNumbers(const TextTable& text) {
  NumericTable table;
  table.header = text.header;
  for (std::size_t r = 0; r < text.rows.size(); ++r) {
    std::vector<double> row;
    for (std::size_t c = 0; c < text.rows[r].size(); ++c) {
      row.push_back(ParseNumber(text.rows[r][c],
                                "CSV line " + std::to_string(r + 2) + " column " + text.header[c]));
    }
    table.rows.push_back(row);
  }
  return table;
}

}  // namespace ecotraj::test
