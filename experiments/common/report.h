// Reporting for the experiment programs: result tables written as CSV and Markdown, and plots
// rendered to PNG by gnuplot. Every output goes into a folder the caller names; files are written
// atomically (a reader never sees a half-written file, a failed write leaves any previous file
// intact), and every plot leaves its data file and gnuplot script beside the PNG so it can be
// edited and re-rendered with `cd DIR && gnuplot NAME.gp`.
//
// Errors: building a Table with inconsistent input throws InvalidArgument (a programming
// error). Writing and rendering never throw: they return a Status whose message names the file
// and the cause (unwritable folder, gnuplot missing or failing), so a long experiment can report a
// lost plot and keep its other results.
#pragma once

#include <cstddef>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace ecotraj::experiments {

/// Outcome of a write or a render. `message` is empty on success and says what failed otherwise.
struct [[nodiscard]] Status {
  bool ok = true;
  std::string message;

  explicit operator bool() const { return ok; }
  static Status Ok() { return {}; }
  static Status Error(std::string message) { return {false, std::move(message)}; }
};

// ---------------------------------------------------------------------------------------------
// Tables
// ---------------------------------------------------------------------------------------------

/// One table cell: empty, text, an integer or a floating-point number.
class Cell {
 public:
  enum class Kind { kEmpty, kText, kInteger, kNumber };

  Cell() = default;        ///< Empty.
  Cell(const char* text);  ///< Text; nullptr gives an empty cell.
  Cell(std::string text);  ///< Text (may be "", which is still text).
  Cell(double number) : kind_(Kind::kNumber), number_(number) {}
  Cell(int value) : Cell(static_cast<long long>(value)) {}
  Cell(long value) : Cell(static_cast<long long>(value)) {}
  Cell(long long value) : kind_(Kind::kInteger), integer_(value) {}
  Cell(unsigned value) : Cell(static_cast<long long>(value)) {}
  Cell(unsigned long value) : Cell(static_cast<long long>(value)) {}
  Cell(unsigned long long value) : Cell(static_cast<long long>(value)) {}

  Kind kind() const { return kind_; }
  bool empty() const { return kind_ == Kind::kEmpty; }
  const std::string& text() const { return text_; }  ///< For kText.
  long long integer() const { return integer_; }     ///< For kInteger.
  double number() const { return number_; }          ///< For kNumber.

 private:
  Kind kind_ = Kind::kEmpty;
  std::string text_;
  long long integer_ = 0;
  double number_ = 0;
};

/// A named column. `format` is the printf conversion used to show floating-point cells in
/// Markdown: exactly one of %f %e %g %E %G %a %A with optional flags, width and precision, plus
/// any literal text (`%%` for a percent sign), e.g. "%.3f", "%.1f %%", "%.2e". Integer cells are
/// always shown exactly, text cells as they are.
struct Column {
  std::string name;
  std::string format = "%.6g";

  Column(const char* column_name) : name(column_name) {}
  Column(std::string column_name, std::string number_format = "%.6g")
      : name(std::move(column_name)), format(std::move(number_format)) {}
};

/// A result table with named columns and rows of cells, e.g. ours beside the paper's:
///
///   Table t({{"system"}, {"saving (ours) [%]", "%.1f"}, {"saving (paper) [%]", "%.1f"}},
///           "Table III: energy saving against the cubic prior");
///   t.AddRow({"pendulum", 12.34, 12.0});
///   t.AddRow({"ur5e", 8.1, Cell()});  // the paper gives no value
///   std::cout << t.ToMarkdown();
///   Status s = t.Write(out_dir, "savings");  // savings.csv, savings.md
class Table {
 public:
  /// Throws InvalidArgument when there are no columns or a column's format is not a single
  /// floating-point conversion (the message names the column).
  explicit Table(std::vector<Column> columns, std::string title = {});
  Table(std::initializer_list<Column> columns, std::string title = {})
      : Table(std::vector<Column>(columns), std::move(title)) {}

  /// Appends a row. Throws InvalidArgument unless it has one cell per column.
  void AddRow(std::vector<Cell> cells);

  const std::string& title() const { return title_; }
  const std::vector<Column>& columns() const { return columns_; }
  std::size_t num_rows() const { return rows_.size(); }
  const Cell& cell(std::size_t row, std::size_t column) const { return rows_.at(row).at(column); }

  /// The cell as shown in Markdown: numbers through the column's format, integers in decimal,
  /// text unchanged, "" for an empty cell.
  std::string FormatCell(std::size_t row, std::size_t column) const;

  /// A GitHub-flavoured Markdown table: the title in bold and a blank line (when there is a
  /// title), the header, `|---|` separators, one line per row; columns padded to a common width
  /// so the text reads as a table on a terminal. `|` in a cell is escaped as `\|`, line breaks
  /// become spaces. Ends with a newline.
  std::string ToMarkdown() const;

  /// CSV: the header line, then one line per row, '\n' line ends. Fields are quoted as in
  /// RFC 4180: a field containing a comma, a double quote, CR or LF is enclosed in double quotes
  /// and its quotes are doubled. Numbers are written with the shortest text that reads back to
  /// the same double (the CSV is data, the column format is for display); integers in decimal;
  /// empty cells as empty fields. The title is not part of the CSV.
  std::string ToCsv() const;

  /// Write ToCsv() / ToMarkdown() to `path` atomically, creating missing folders.
  Status WriteCsv(const std::string& path) const;
  Status WriteMarkdown(const std::string& path) const;
  /// Writes DIR/NAME.csv and DIR/NAME.md; stops at the first failure.
  Status Write(const std::string& dir, const std::string& name) const;

 private:
  std::vector<Column> columns_;
  std::string title_;
  std::vector<std::vector<Cell>> rows_;
};

// ---------------------------------------------------------------------------------------------
// Plots (gnuplot)
// ---------------------------------------------------------------------------------------------
//
// Each Render* call writes three files into `dir` (created if missing):
//   NAME.dat  the data, whitespace-separated, one block per series/sample (`# name` comments);
//   NAME.gp   the gnuplot script, reading NAME.dat and writing NAME.png relative to `dir`;
//   NAME.png  the image, rendered into a temporary file in `dir` and renamed when complete.
// NAME must be a plain file name stem (no '/'). Text (titles, labels, names) is shown literally
// (no gnuplot enhanced-text markup). NaN values are left out of a curve (a gap), out of a sample,
// or leave a bar missing. The script uses the `pngcairo` terminal when gnuplot has it and the
// libgd `png` terminal otherwise.

/// One curve: y(x) drawn as a line through the points in order; x and y have equal lengths.
struct Series {
  std::string name;  ///< Legend entry; "" for none.
  std::vector<double> x;
  std::vector<double> y;
};

/// One set of axes.
struct Panel {
  std::string title;
  std::string x_label;
  std::string y_label;
  bool log_y = false;  ///< Logarithmic y axis; non-positive y values are then not drawn.
  std::vector<Series> series;
};

/// Line plot of one or more panels in one PNG (e.g. one panel per joint), laid out row by row.
struct LinePlot {
  std::string title;  ///< Over all panels.
  std::vector<Panel> panels;
  int columns = 0;     ///< Panels per row; 0: 1 for up to two panels, 2 otherwise.
  int width_px = 900;  ///< Image size; height 0: 600, or 250 per row for more than two rows.
  int height_px = 0;
};

/// One category of a violin plot: the distribution of `values`.
struct Sample {
  std::string name;  ///< The category label under the violin.
  std::vector<double> values;
};

/// Violin plots side by side, one per sample: a Gaussian kernel density estimate (gnuplot's
/// `smooth kdensity`, bandwidth by Silverman's rule of thumb) mirrored about the category
/// position, with a box-and-whisker plot (median, quartiles, whiskers at 1.5 IQR) inside.
/// An empty sample keeps its label and draws nothing.
struct ViolinPlot {
  std::string title;
  std::string y_label;
  bool log_y = false;  ///< Density of log10(value) on a logarithmic axis; values <= 0 dropped.
  std::vector<Sample> samples;
  int width_px = 900;
  int height_px = 600;
};

/// Grouped (clustered) bar chart: for every group (x category) one bar per series.
struct BarChart {
  std::string title;
  std::string y_label;
  bool log_y = false;
  std::vector<std::string> groups;  ///< Category labels along x.
  struct Bars {
    std::string name;            ///< Legend entry.
    std::vector<double> values;  ///< One per group.
  };
  std::vector<Bars> series;
  int width_px = 900;
  int height_px = 600;
};

Status RenderLinePlot(const LinePlot& plot, const std::string& dir, const std::string& name);
Status RenderViolinPlot(const ViolinPlot& plot, const std::string& dir, const std::string& name);
Status RenderBarChart(const BarChart& chart, const std::string& dir, const std::string& name);

/// The gnuplot executable used by the Render* calls: $ECOTRAJ_GNUPLOT when set (a path, or a
/// name searched on PATH), otherwise `gnuplot` searched on PATH. "" when it is not found (then
/// `error`, when given, says why).
std::string FindGnuplot(std::string* error = nullptr);

}  // namespace ecotraj::experiments
