// One concept over ~640 lines: experiment output. Tables and the four plot kinds share the
// number formatting, the quoting and the atomic writing below; split, they would share a header
// of internals instead.
#include "ecotraj/experiments/common/report.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "ecotraj/dynamics/base/atomic_file.h"
#include "ecotraj/dynamics/base/error.h"

namespace ecotraj::experiments {
namespace {

namespace fs = std::filesystem;

// ---- text helpers ---------------------------------------------------------------------------

// True when `format` holds exactly one floating-point conversion (flags, width, precision, an
// optional 'l') and otherwise only literal text and "%%".
bool IsNumberFormat(const std::string& format) {
  int conversions = 0;
  for (std::size_t i = 0; i < format.size(); ++i) {
    if (format[i] != '%') continue;
    ++i;
    if (i < format.size() && format[i] == '%') continue;
    while (i < format.size() && std::strchr("-+ #0'", format[i])) ++i;
    while (i < format.size() && std::isdigit(static_cast<unsigned char>(format[i]))) ++i;
    if (i < format.size() && format[i] == '.') {
      ++i;
      while (i < format.size() && std::isdigit(static_cast<unsigned char>(format[i]))) ++i;
    }
    if (i < format.size() && format[i] == 'l') ++i;
    if (i >= format.size() || !std::strchr("feEgGaAF", format[i])) return false;
    ++conversions;
  }
  return conversions == 1;
}

std::string FormatNumber(const std::string& format, double value) {
  char buffer[128];
  const int n = std::snprintf(buffer, sizeof buffer, format.c_str(), value);
  if (n < 0) return {};
  if (static_cast<std::size_t>(n) < sizeof buffer) return std::string(buffer, n);
  std::string big(static_cast<std::size_t>(n) + 1, '\0');
  std::snprintf(big.data(), big.size(), format.c_str(), value);
  big.resize(static_cast<std::size_t>(n));
  return big;
}

// Shortest decimal text that reads back to the same double ("nan", "inf", "-inf" otherwise).
std::string RoundTrip(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

// Number of UTF-8 code points (continuation bytes are not counted).
std::size_t DisplayWidth(const std::string& s) {
  std::size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

std::string MarkdownEscape(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '|') {
      out += "\\|";
    } else if (c == '\r' || c == '\n') {
      if (c == '\r' && i + 1 < s.size() && s[i + 1] == '\n') ++i;
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

// A gnuplot single-quoted string: no escapes are interpreted, '' stands for one quote. Line
// breaks become spaces.
std::string GpQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "''";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

// A double-quoted field of a gnuplot data file (read as one column, e.g. by xtic()).
std::string GpDataString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += (c == '"' || c == '\n' || c == '\r') ? '\'' : c;
  return out + "\"";
}

std::string GpNumber(double value) { return std::isfinite(value) ? RoundTrip(value) : "nan"; }

// A one-line comment for the data file.
std::string Comment(const std::string& s) {
  std::string out = "# ";
  for (char c : s) out += (c == '\n' || c == '\r') ? ' ' : c;
  return out + "\n";
}

Status WriteText(const std::string& path, const std::string& content) {
  try {
    WriteFileAtomically(path, content);
  } catch (const std::exception& e) {
    return Status::Error(e.what());
  }
  return Status::Ok();
}

// ---- gnuplot --------------------------------------------------------------------------------

bool IsExecutableFile(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(path.c_str(), X_OK) == 0;
}

Status CheckName(const std::string& name) {
  if (name.empty() || name == "." || name == ".." ||
      name.find_first_of("/\n\r") != std::string::npos) {
    return Status::Error("plot name '" + name + "' is not a plain file name");
  }
  return Status::Ok();
}

// Runs `gnuplot script` with `dir` as the working folder and output_png set to `output`; returns
// the error with gnuplot's messages when it cannot start or exits unsuccessfully.
Status RunGnuplot(const std::string& gnuplot, const std::string& dir, const std::string& script,
                  const std::string& output) {
  const std::string define = "output_png=" + GpQuote(output);
  std::vector<std::string> args = {gnuplot, "-e", define, script};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) {
    return Status::Error(std::string("cannot run gnuplot: pipe: ") + std::strerror(errno));
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    return Status::Error(std::string("cannot run gnuplot: fork: ") + std::strerror(err));
  }
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    ::close(pipe_fds[0]);
    const int null_fd = ::open("/dev/null", O_RDONLY);
    if (null_fd >= 0) ::dup2(null_fd, STDIN_FILENO);
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    ::dup2(pipe_fds[1], STDERR_FILENO);
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(pipe_fds[1]);
  std::string messages;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(pipe_fds[0], buffer, sizeof buffer);
    if (n > 0) {
      if (messages.size() < 65536) messages.append(buffer, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(pipe_fds[0]);
  int wstatus = 0;
  while (::waitpid(pid, &wstatus, 0) < 0) {
    if (errno != EINTR) {
      return Status::Error(std::string("cannot run gnuplot: waitpid: ") + std::strerror(errno));
    }
  }
  while (!messages.empty() && (messages.back() == '\n' || messages.back() == ' ')) {
    messages.pop_back();
  }
  if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0) return Status::Ok();
  std::string what;
  if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 127) {
    what = "cannot execute '" + gnuplot + "'";
  } else if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 126) {
    what = "cannot enter folder '" + dir + "'";
  } else if (WIFEXITED(wstatus)) {
    what = "'" + gnuplot + "' exited with status " + std::to_string(WEXITSTATUS(wstatus));
  } else {
    what = "'" + gnuplot + "' was killed by signal " + std::to_string(WTERMSIG(wstatus));
  }
  return Status::Error(what + (messages.empty() ? "" : ": " + messages));
}

bool StartsWithPngSignature(const std::string& path) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  std::ifstream in(path, std::ios::binary);
  char head[8] = {};
  if (!in.read(head, 8)) return false;
  return std::memcmp(head, kSignature, 8) == 0;
}

// Writes DIR/NAME.dat and DIR/NAME.gp, then renders DIR/NAME.png through a temporary file.
// `body` is the script after the terminal and output lines.
Status Render(const std::string& dir, const std::string& name, int width_px, int height_px,
              const std::string& data, const std::string& body) {
  if (Status s = CheckName(name); !s) return s;
  if (width_px <= 0 || height_px <= 0) {
    return Status::Error("plot '" + name + "': image size " + std::to_string(width_px) + "x" +
                         std::to_string(height_px) + " is not positive");
  }
  const fs::path folder = dir.empty() ? fs::path(".") : fs::path(dir);
  const std::string png = name + ".png";
  std::ostringstream script;
  script << "# " << png << " from " << name << ".dat; re-render in this folder with: gnuplot "
         << name << ".gp\n"
         << "if (!exists(\"output_png\")) output_png = " << GpQuote(png) << "\n"
         << "set encoding utf8\n"
         << "if (strstrt(GPVAL_TERMINALS, \" pngcairo \") > 0) {\n"
         << "  set terminal pngcairo size " << width_px << "," << height_px
         << " noenhanced font 'Sans,11'\n"
         << "} else {\n"
         << "  set terminal png size " << width_px << "," << height_px << " noenhanced\n"
         << "}\n"
         << "set output output_png\n"
         << body << "unset output\n";
  if (Status s = WriteText((folder / (name + ".dat")).string(), data); !s) return s;
  if (Status s = WriteText((folder / (name + ".gp")).string(), script.str()); !s) return s;

  std::string error;
  const std::string gnuplot = FindGnuplot(&error);
  const std::string png_path = (folder / png).string();
  if (gnuplot.empty()) return Status::Error("plot '" + png_path + "' not rendered: " + error);

  static std::atomic<unsigned> counter{0};
  const std::string tmp =
      "." + png + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter.fetch_add(1));
  const std::string tmp_path = (folder / tmp).string();
  Status s = RunGnuplot(gnuplot, folder.string(), name + ".gp", tmp);
  if (s && !StartsWithPngSignature(tmp_path)) {
    s = Status::Error("gnuplot produced no PNG");
  }
  if (s && std::rename(tmp_path.c_str(), png_path.c_str()) != 0) {
    s = Status::Error(std::string("cannot rename to '") + png_path + "': " + std::strerror(errno));
  }
  if (!s) {
    std::remove(tmp_path.c_str());
    return Status::Error("plot '" + png_path + "' not rendered: " + s.message);
  }
  return Status::Ok();
}

std::string AxisLines(const std::string& x_label, const std::string& y_label, bool log_y) {
  std::string out;
  out += x_label.empty() ? "unset xlabel\n" : "set xlabel " + GpQuote(x_label) + "\n";
  out += y_label.empty() ? "unset ylabel\n" : "set ylabel " + GpQuote(y_label) + "\n";
  out += log_y ? "set logscale y\n" : "unset logscale y\n";
  return out;
}

std::string TitleLine(const std::string& title) {
  return title.empty() ? "unset title\n" : "set title " + GpQuote(title) + "\n";
}

struct Quantiles {
  double q1, q3;
};

Quantiles Quartiles(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double p) {
    const double pos = p * static_cast<double>(v.size() - 1);
    const std::size_t i = static_cast<std::size_t>(pos);
    const double frac = pos - static_cast<double>(i);
    return i + 1 < v.size() ? v[i] * (1 - frac) + v[i + 1] * frac : v[i];
  };
  return {at(0.25), at(0.75)};
}

// Silverman's rule of thumb, 0.9 min(sd, IQR/1.34) n^(-1/5), with fallbacks for degenerate data.
double Bandwidth(const std::vector<double>& v) {
  const double n = static_cast<double>(v.size());
  double mean = 0;
  for (double x : v) mean += x / n;
  double var = 0;
  for (double x : v) var += (x - mean) * (x - mean);
  const double sd = v.size() > 1 ? std::sqrt(var / (n - 1)) : 0.0;
  const Quantiles q = Quartiles(v);
  const double iqr = (q.q3 - q.q1) / 1.34;
  double spread = std::min(sd, iqr);
  if (!(spread > 0)) spread = std::max(sd, iqr);
  if (!(spread > 0)) spread = 0.05 * std::max(std::abs(mean), 1.0);
  return 0.9 * spread * std::pow(n, -0.2);
}

}  // namespace

// ---- Cell / Table ---------------------------------------------------------------------------

Cell::Cell(const char* text) {
  if (text) {
    kind_ = Kind::kText;
    text_ = text;
  }
}

Cell::Cell(std::string text) : kind_(Kind::kText), text_(std::move(text)) {}

Table::Table(std::vector<Column> columns, std::string title)
    : columns_(std::move(columns)), title_(std::move(title)) {
  if (columns_.empty()) throw InvalidArgument("a table needs at least one column");
  for (const Column& c : columns_) {
    if (!IsNumberFormat(c.format)) {
      throw InvalidArgument("column '" + c.name + "': format '" + c.format +
                            "' is not a single floating-point conversion (e.g. \"%.3f\")");
    }
  }
}

void Table::AddRow(std::vector<Cell> cells) {
  if (cells.size() != columns_.size()) {
    throw InvalidArgument("row " + std::to_string(rows_.size() + 1) + " has " +
                          std::to_string(cells.size()) + " cells, the table has " +
                          std::to_string(columns_.size()) + " columns");
  }
  rows_.push_back(std::move(cells));
}

std::string Table::FormatCell(std::size_t row, std::size_t column) const {
  const Cell& c = cell(row, column);
  switch (c.kind()) {
    case Cell::Kind::kEmpty:
      return {};
    case Cell::Kind::kText:
      return c.text();
    case Cell::Kind::kInteger:
      return std::to_string(c.integer());
    case Cell::Kind::kNumber:
      return FormatNumber(columns_[column].format, c.number());
  }
  return {};
}

std::string Table::ToMarkdown() const {
  const std::size_t n = columns_.size();
  std::vector<std::vector<std::string>> text(rows_.size() + 1, std::vector<std::string>(n));
  std::vector<std::size_t> width(n, 3);
  for (std::size_t j = 0; j < n; ++j) text[0][j] = MarkdownEscape(columns_[j].name);
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    for (std::size_t j = 0; j < n; ++j) text[i + 1][j] = MarkdownEscape(FormatCell(i, j));
  }
  for (const auto& line : text) {
    for (std::size_t j = 0; j < n; ++j) width[j] = std::max(width[j], DisplayWidth(line[j]));
  }
  auto emit = [&](std::string& out, const std::vector<std::string>& line) {
    out += "|";
    for (std::size_t j = 0; j < n; ++j) {
      out += " " + line[j] + std::string(width[j] - DisplayWidth(line[j]), ' ') + " |";
    }
    out += "\n";
  };
  std::string out;
  if (!title_.empty()) out += "**" + MarkdownEscape(title_) + "**\n\n";
  emit(out, text[0]);
  out += "|";
  for (std::size_t j = 0; j < n; ++j) out += std::string(width[j] + 2, '-') + "|";
  out += "\n";
  for (std::size_t i = 1; i < text.size(); ++i) emit(out, text[i]);
  return out;
}

std::string Table::ToCsv() const {
  std::string out;
  for (std::size_t j = 0; j < columns_.size(); ++j) {
    out += (j ? "," : "") + CsvField(columns_[j].name);
  }
  out += "\n";
  for (const std::vector<Cell>& row : rows_) {
    for (std::size_t j = 0; j < row.size(); ++j) {
      if (j) out += ",";
      switch (row[j].kind()) {
        case Cell::Kind::kEmpty:
          break;
        case Cell::Kind::kText:
          out += CsvField(row[j].text());
          break;
        case Cell::Kind::kInteger:
          out += std::to_string(row[j].integer());
          break;
        case Cell::Kind::kNumber:
          out += RoundTrip(row[j].number());
          break;
      }
    }
    out += "\n";
  }
  return out;
}

Status Table::WriteCsv(const std::string& path) const { return WriteText(path, ToCsv()); }

Status Table::WriteMarkdown(const std::string& path) const { return WriteText(path, ToMarkdown()); }

Status Table::Write(const std::string& dir, const std::string& name) const {
  if (Status s = CheckName(name); !s) return s;
  const fs::path folder = dir.empty() ? fs::path(".") : fs::path(dir);
  if (Status s = WriteCsv((folder / (name + ".csv")).string()); !s) return s;
  return WriteMarkdown((folder / (name + ".md")).string());
}

// ---- plots ----------------------------------------------------------------------------------

std::string FindGnuplot(std::string* error) {
  const char* override_env = std::getenv("ECOTRAJ_GNUPLOT");
  const bool overridden = override_env && *override_env;
  const std::string program = overridden ? override_env : "gnuplot";
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return std::string();
  };
  if (program.find('/') != std::string::npos) {
    if (IsExecutableFile(program)) return program;
    return fail("ECOTRAJ_GNUPLOT='" + program + "' is not an executable file");
  }
  const char* path_env = std::getenv("PATH");
  std::stringstream dirs(path_env ? path_env : "");
  for (std::string d; std::getline(dirs, d, ':');) {
    const std::string candidate = (d.empty() ? std::string(".") : d) + "/" + program;
    if (IsExecutableFile(candidate)) return candidate;
  }
  return fail(
      "'" + program + "' not found on PATH" +
      (overridden ? " (from ECOTRAJ_GNUPLOT)" : " (install gnuplot-nox, or set ECOTRAJ_GNUPLOT)"));
}

Status RenderLinePlot(const LinePlot& plot, const std::string& dir, const std::string& name) {
  const int panels = static_cast<int>(plot.panels.size());
  if (panels == 0) return Status::Error("plot '" + name + "' has no panels");
  const int columns =
      plot.columns > 0 ? std::min(plot.columns, panels) : (panels <= 2 ? 1 : std::min(2, panels));
  const int rows = (panels + columns - 1) / columns;
  const int height = plot.height_px > 0 ? plot.height_px : (rows <= 2 ? 600 : 250 * rows);

  std::ostringstream data, body;
  int block = 0;
  body << "set grid\nset key opaque box width 1\nset style data lines\n"
       << "set multiplot layout " << rows << "," << columns << " rowsfirst";
  if (!plot.title.empty()) body << " title " << GpQuote(plot.title);
  body << "\n";
  for (int p = 0; p < panels; ++p) {
    const Panel& panel = plot.panels[p];
    body << "# panel " << p + 1 << "\n"
         << TitleLine(panel.title) << AxisLines(panel.x_label, panel.y_label, panel.log_y);
    std::vector<std::string> items;
    for (std::size_t k = 0; k < panel.series.size(); ++k) {
      const Series& s = panel.series[k];
      if (s.x.size() != s.y.size()) {
        return Status::Error("plot '" + name + "', panel " + std::to_string(p + 1) + ", series '" +
                             s.name + "': x has " + std::to_string(s.x.size()) + " values, y has " +
                             std::to_string(s.y.size()));
      }
      int finite = 0;
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        finite += std::isfinite(s.x[i]) && std::isfinite(s.y[i]) && (!panel.log_y || s.y[i] > 0);
      }
      if (finite == 0) continue;  // Nothing to draw; a data block needs at least one line.
      if (block > 0) data << "\n\n";
      data << Comment("panel " + std::to_string(p + 1) + ", series '" + s.name + "' (index " +
                      std::to_string(block) + "): x y");
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        data << GpNumber(s.x[i]) << ' ' << GpNumber(s.y[i]) << '\n';
      }
      items.push_back(GpQuote(name + ".dat") + " index " + std::to_string(block) +
                      " using 1:2 with " + (finite == 1 ? "points pt 7" : "lines lw 2") + " lt " +
                      std::to_string(k + 1) + " " +
                      (s.name.empty() ? "notitle" : "title " + GpQuote(s.name)));
      ++block;
    }
    if (items.empty()) {
      body << "set label 1 'no data' at graph 0.5,0.5 center\n"
           << "plot [0:1][" << (panel.log_y ? "1:10" : "0:1") << "] NaN notitle\n"
           << "unset label 1\n";
      continue;
    }
    body << "plot ";
    for (std::size_t i = 0; i < items.size(); ++i) {
      body << (i ? ", \\\n     " : "") << items[i];
    }
    body << "\n";
  }
  body << "unset multiplot\n";
  if (block == 0) data << "# no data\n";
  return Render(dir, name, plot.width_px, height, data.str(), body.str());
}

Status RenderViolinPlot(const ViolinPlot& plot, const std::string& dir, const std::string& name) {
  const int n = static_cast<int>(plot.samples.size());
  if (n == 0) return Status::Error("plot '" + name + "' has no samples");
  constexpr double kHalfWidth = 0.4;  // Of the widest point of each violin, in category units.
  std::ostringstream data, tables;
  std::vector<std::string> items;
  int block = 0;
  for (int k = 0; k < n; ++k) {
    const Sample& sample = plot.samples[k];
    std::vector<double> t;  // The values the density is estimated on.
    for (double v : sample.values) {
      if (std::isfinite(v) && (!plot.log_y || v > 0)) t.push_back(plot.log_y ? std::log10(v) : v);
    }
    if (t.empty()) continue;
    const double h = Bandwidth(t);
    const auto [lo, hi] = std::minmax_element(t.begin(), t.end());
    const std::string b = std::to_string(block), pos = std::to_string(k + 1),
                      lc = " lc " + std::to_string(k + 1);
    if (block > 0) data << "\n\n";
    data << Comment("sample '" + sample.name + "' (index " + b + ", " + std::to_string(t.size()) +
                    " values)");
    for (double v : sample.values) {
      if (std::isfinite(v) && (!plot.log_y || v > 0)) data << GpNumber(v) << '\n';
    }
    // The density of t on a grid over [min - 3h, max + 3h], into the datablock $kdB.
    tables << "set table $kd" << b << "\n"
           << "set xrange [" << GpNumber(*lo - 3 * h) << ":" << GpNumber(*hi + 3 * h) << "]\n"
           << "plot " << GpQuote(name + ".dat") << " index " << b << " using "
           << (plot.log_y ? "(log10($1))" : "1") << ":(1) smooth kdensity bandwidth " << GpNumber(h)
           << "\n"
           << "unset table\n"
           << "stats $kd" << b << " using 2 nooutput prefix 'KD" << b << "'\n";
    const std::string y = plot.log_y ? "(10**$1)" : "1";
    const std::string scale = "*" + GpNumber(kHalfWidth) + "/KD" + b + "_max";
    for (const char* side : {"+", "-"}) {
      items.push_back("$kd" + b + " using (" + pos + side + "$2" + scale + "):" + y +
                      " with filledcurves x=" + pos + lc);
    }
    items.push_back(GpQuote(name + ".dat") + " index " + b + " using (" + pos + "):1 with boxplot" +
                    lc + " fs solid 0.9 border lc rgb 'black'");
    ++block;
  }
  std::ostringstream body;
  body << "set samples 200\n"
       << tables.str() << "set autoscale x\n"
       << TitleLine(plot.title) << AxisLines("", plot.y_label, plot.log_y)
       << "set xrange [0.4:" << n << ".6]\nset xtics (";
  for (int k = 0; k < n; ++k) {
    body << (k ? ", " : "") << GpQuote(plot.samples[k].name) << " " << k + 1;
  }
  body << ")" << (n > 6 ? " rotate by -30" : "") << "\n"
       << "set xtics nomirror\nset grid y\nunset key\n"
       << "set style fill transparent solid 0.5 noborder\n"
       << "set style boxplot nooutliers\nset boxwidth 0.08\n";
  if (items.empty()) {
    data << "# no data\n";
    body << "set label 1 'no data' at graph 0.5,0.5 center\n"
         << "plot [][" << (plot.log_y ? "1:10" : "0:1") << "] NaN notitle\n";
  } else {
    body << "plot ";
    for (std::size_t i = 0; i < items.size(); ++i) {
      body << (i ? ", \\\n     " : "") << items[i] << " notitle";
    }
    body << "\n";
  }
  return Render(dir, name, plot.width_px, plot.height_px, data.str(), body.str());
}

Status RenderBarChart(const BarChart& chart, const std::string& dir, const std::string& name) {
  if (chart.groups.empty() || chart.series.empty()) {
    return Status::Error("bar chart '" + name + "' needs at least one group and one series");
  }
  double min_positive = HUGE_VAL;
  for (const BarChart::Bars& s : chart.series) {
    if (s.values.size() != chart.groups.size()) {
      return Status::Error("bar chart '" + name + "', series '" + s.name +
                           "': " + std::to_string(s.values.size()) + " values for " +
                           std::to_string(chart.groups.size()) + " groups");
    }
    for (double v : s.values) {
      if (std::isfinite(v) && v > 0) min_positive = std::min(min_positive, v);
    }
  }
  // One line per group: its quoted label, then one value per series.
  std::string header = "group";
  for (const BarChart::Bars& s : chart.series) header += " | " + s.name;
  std::ostringstream data, body;
  data << Comment(header);
  for (std::size_t g = 0; g < chart.groups.size(); ++g) {
    data << GpDataString(chart.groups[g]);
    for (const BarChart::Bars& s : chart.series) data << ' ' << GpNumber(s.values[g]);
    data << '\n';
  }
  body << TitleLine(chart.title) << AxisLines("", chart.y_label, chart.log_y)
       << "set style data histograms\nset style histogram clustered gap 1\n"
       << "set style fill solid 0.8 border -1\nset boxwidth 0.9\nset grid y\n"
       << "set key opaque box width 1\nset xtics nomirror"
       << (chart.groups.size() > 6 ? " rotate by -30" : "") << "\n";
  if (chart.log_y && std::isfinite(min_positive)) {
    // Bars start at the bottom of a logarithmic axis: put it a decade step below the smallest.
    body << "set yrange [" << GpNumber(std::pow(10.0, std::floor(std::log10(min_positive * 0.99))))
         << ":*]\n";
  } else if (!chart.log_y) {
    body << "set xzeroaxis\n";
  }
  body << "plot ";
  for (std::size_t k = 0; k < chart.series.size(); ++k) {
    body << (k ? ", \\\n     '' " : GpQuote(name + ".dat") + " ") << "using " << k + 2
         << (k == 0 ? ":xtic(1)" : "") << " lt " << k + 1 << " title "
         << GpQuote(chart.series[k].name);
  }
  body << "\n";
  return Render(dir, name, chart.width_px, chart.height_px, data.str(), body.str());
}

}  // namespace ecotraj::experiments
