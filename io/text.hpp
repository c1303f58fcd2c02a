#pragma once
// Text formats, once: how a number is printed, how a string is escaped for Markdown, CSV and
// LaTeX, and one Table type that renders the same rows in the three formats. Every table and
// report writer of kelvin uses these, so the rules (docs/running.md "Number and text formats")
// cannot drift apart between files.
//
// Numbers: a printf format for display, always the exact round-trip form (%.17g) in CSV; a
// non-finite number is "—" (U+2014) in Markdown, "---" in LaTeX, and in CSV an empty field when
// it is NaN ("no number") and inf / -inf when it is infinite.
// Escaping: Markdown cells escape '|' and fold line breaks; CSV fields are quoted when they
// hold a comma, quote or line break (RFC 4180, quotes doubled); LaTeX escapes the ten special
// characters, '<', '>' and '|' (outside math mode in OT1 they print other glyphs).
#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace kelvin::text {

inline constexpr const char* kDash = "\xE2\x80\x94";  // U+2014: "no number" in Markdown
inline constexpr const char* kTexDash = "---";

// printf-style formatting of one double (the only snprintf of the writers); a non-finite x is
// "nan", "inf" or "-inf" on every platform (never "-nan").
std::string number(const char* printf_format, double x) __attribute__((format(printf, 1, 0)));
// Text that reads back to the same double: %.17g (fixed width, the run outputs' form), and the
// shortest such text (std::to_chars; case files and snapshot coordinates).
std::string exact(double x);
std::string shortest(double x);
// number(fmt, x) when x is finite, else kDash.
std::string number_or_dash(const char* printf_format, double x) __attribute__((format(printf, 1, 0)));
// Line breaks folded to spaces (for one-line headers and comments).
std::string one_line(std::string_view s);

std::string markdown_cell(std::string_view s);
std::string markdown_code(std::string_view s);  // `s`, with a longer fence when s holds a backtick
std::string csv_field(std::string_view s);
std::string csv_number(double x);  // exact(x) ("inf", "-inf" included), or empty for NaN
std::string tex_escape(std::string_view s);
std::string tex_sci(double x);  // $m\times 10^{e}$, 3 significant digits; "---" if not finite
std::string tex_number(const char* printf_format, double x) __attribute__((format(printf, 1, 0)));  // $..$ or ---

// Markdown ":---", "---:", ":---:" and "---" (none: the renderer's default); LaTeX l, r, c, l.
enum class Align { left, right, center, none };

// One cell: text (escaped per format), code (monospace), math (plain text in Markdown and
// CSV, $..$ in LaTeX, e.g. "32^2"), a number with its display format (exact in CSV unless a
// CSV format is given; NaN an empty CSV field), a number in scientific notation (Markdown in
// its format, %.2e unless given; LaTeX m x 10^e), verbatim text (written as given in every
// format: a phrase the caller has already formatted, e.g. LaTeX mixing math and escaped text),
// or one cell per format (when a format shows another thing, e.g. a status over several
// LaTeX columns where Markdown shows a dash in each).
class Cell {
 public:
  enum class Kind { text, code, math, number, sci, verbatim, per_format };
  static Cell text(std::string s) { return Cell(Kind::text, std::move(s), 0.0, nullptr); }
  static Cell code(std::string s) { return Cell(Kind::code, std::move(s), 0.0, nullptr); }
  static Cell math(std::string s) { return Cell(Kind::math, std::move(s), 0.0, nullptr); }
  static Cell number(double x, const char* printf_format, const char* csv_format = nullptr) {
    Cell c(Kind::number, {}, x, printf_format);
    c.csv_fmt_ = csv_format;
    return c;
  }
  static Cell sci(double x, const char* markdown_format = "%.2e") { return Cell(Kind::sci, {}, x, markdown_format); }
  static Cell integer(long long v) { return Cell(Kind::math, std::to_string(v), 0.0, nullptr); }
  static Cell verbatim(std::string s) { return Cell(Kind::verbatim, std::move(s), 0.0, nullptr); }
  static Cell per_format(Cell markdown, Cell csv, Cell latex);
  // In LaTeX, this cell spans `columns` columns (\multicolumn) and the next columns - 1 cells of
  // its row are not written; Markdown and CSV are unchanged.
  Cell spanning(int columns, Align align) &&;
  int latex_span() const { return span_; }
  Align latex_span_align() const { return span_align_; }

  std::string markdown() const;
  std::string csv() const;
  std::string latex() const;  // the cell's text, without the \multicolumn of a span

 private:
  Cell(Kind k, std::string s, double x, const char* f) : kind_(k), s_(std::move(s)), x_(x), fmt_(f) {}
  Kind kind_;
  std::string s_;
  double x_;
  const char* fmt_;
  const char* csv_fmt_ = nullptr;
  std::vector<Cell> parts_;  // per_format: markdown, csv, latex
  int span_ = 1;
  Align span_align_ = Align::left;
};

// A column: its CSV name, its Markdown and LaTeX headers (the LaTeX one is written as given,
// so it may hold math), its alignment, and in which formats it appears (a CSV-only column
// carries what a reader's table would not show, e.g. the signed error beside |e|).
struct Column {
  Column(std::string csv, std::string markdown = {}, std::string latex = {}, Align a = Align::right,
         bool csv_shown = true, bool markdown_shown = true, bool latex_shown = true, std::string spec = {})
      : csv_name(std::move(csv)),
        markdown_header(std::move(markdown)),
        latex_header(std::move(latex)),
        align(a),
        in_csv(csv_shown),
        in_markdown(markdown_shown),
        in_latex(latex_shown),
        latex_spec(std::move(spec)) {}
  std::string csv_name;
  std::string markdown_header;  // empty: csv_name
  std::string latex_header;     // empty: tex_escape(markdown header)
  Align align;
  bool in_csv, in_markdown, in_latex;
  std::string latex_spec;  // the column's tabular spec, e.g. "p{5cm}"; empty: from align
};

class Table {
 public:
  explicit Table(std::vector<Column> columns);
  // One row; throws std::invalid_argument when it does not have one cell per column.
  void add_row(std::vector<Cell> cells);
  std::size_t rows() const { return rows_.size(); }

  std::string markdown() const;  // header, alignment row, rows; each line ends in '\n'
  std::string csv() const;       // header line (CSV names), rows
  // The tabular environment (booktabs rules) without a float around it.
  std::string latex_tabular() const;
  // latex_tabular() in a table float: \begin{table}[htbp], \centering, \caption{caption}
  // (written as given: LaTeX), the tabular, \end{table}.
  std::string latex_float(const std::string& caption) const;
  // A closing line of the LaTeX tabular, under a rule, across every column, left-aligned (e.g.
  // the fit of the rows above); the Markdown and CSV renderings do not show it.
  void set_latex_footer(Cell footer) { footer_.assign(1, std::move(footer)); }

 private:
  std::vector<Column> columns_;
  std::vector<std::vector<Cell>> rows_;
  std::vector<Cell> footer_;  // none or one
};

// One line of a run output's CSV (diagnostics.csv, circulation.csv, pv.csv, ...), appended to a
// string: fields joined by ',', every double exact (%.17g; nan, inf, -inf spelled out, never
// empty: a run output's row has a number in every column), integers as integers, end() the
// '\n'.
class CsvLine {
 public:
  explicit CsvLine(std::string& out) : out_(out) {}
  CsvLine& operator<<(double x) { return field(exact(x)); }
  template <class I, std::enable_if_t<std::is_integral_v<I> && !std::is_same_v<I, bool>, int> = 0>
  CsvLine& operator<<(I n) {
    return field(std::to_string(n));
  }
  void end() { out_ += '\n'; }

 private:
  CsvLine& field(const std::string& s) {
    if (!first_) out_ += ',';
    out_ += s;
    first_ = false;
    return *this;
  }
  std::string& out_;
  bool first_ = true;
};

// The ordered key/value pairs of a provenance as comment lines: prefix + "key: value" + '\n'
// each, line breaks folded (CSV and gnuplot files: "# ", LaTeX: "% ").
std::string comment_lines(std::string_view prefix, const std::vector<std::pair<std::string, std::string>>& pairs);

// The same pairs as a Markdown list for a report's provenance section: "- **key**: `value`" each,
// the key a markdown_cell and the value a markdown_code span.
std::string markdown_bullets(const std::vector<std::pair<std::string, std::string>>& pairs);

}  // namespace kelvin::text
