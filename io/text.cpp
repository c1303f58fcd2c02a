// Number formatting, escaping and the Table type: see text.hpp.
#include "io/text.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace kelvin::text {

namespace {
const char* non_finite(double x) { return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf"); }
}  // namespace

std::string number(const char* printf_format, double x) {
  if (!std::isfinite(x)) return non_finite(x);
  char buf[64];
  std::snprintf(buf, sizeof buf, printf_format, x);
  return buf;
}

std::string exact(double x) { return number("%.17g", x); }

std::string shortest(double x) {
  if (!std::isfinite(x)) return non_finite(x);
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string number_or_dash(const char* printf_format, double x) {
  return std::isfinite(x) ? number(printf_format, x) : kDash;
}

std::string one_line(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c == '\n' || c == '\r') c = ' ';
  return out;
}

std::string markdown_cell(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (c == '|')
      out += "\\|";
    else if (c == '\n' || c == '\r')
      out += ' ';
    else
      out += c;
  }
  return out;
}

std::string markdown_code(std::string_view s) {
  const std::string v = markdown_cell(s);
  if (v.empty()) return "";
  if (v.find('`') != std::string::npos) return "`` " + v + " ``";
  return "`" + v + "`";
}

std::string csv_field(std::string_view s) {
  if (s.find_first_of(",\"\n\r") == std::string_view::npos) return std::string(s);
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string csv_number(double x) { return std::isnan(x) ? std::string() : exact(x); }

std::string tex_escape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '\\': out += "\\textbackslash{}"; break;
      case '&': out += "\\&"; break;
      case '%': out += "\\%"; break;
      case '$': out += "\\$"; break;
      case '#': out += "\\#"; break;
      case '_': out += "\\_"; break;
      case '{': out += "\\{"; break;
      case '}': out += "\\}"; break;
      case '~': out += "\\textasciitilde{}"; break;
      case '^': out += "\\textasciicircum{}"; break;
      case '<': out += "\\textless{}"; break;
      case '>': out += "\\textgreater{}"; break;
      case '|': out += "\\textbar{}"; break;
      case '\n':
      case '\r': out += ' '; break;
      default: out += c;
    }
  }
  return out;
}

std::string tex_sci(double x) {
  if (!std::isfinite(x)) return kTexDash;
  if (x == 0) return "$0$";
  const std::string s = number("%.2e", x);  // e.g. -1.23e-05
  const std::size_t e = s.find('e');
  return "$" + s.substr(0, e) + "\\times 10^{" + std::to_string(std::stoi(s.substr(e + 1))) + "}$";
}

std::string tex_number(const char* printf_format, double x) {
  return std::isfinite(x) ? "$" + number(printf_format, x) + "$" : kTexDash;
}

Cell Cell::per_format(Cell markdown, Cell csv, Cell latex) {
  Cell c(Kind::per_format, {}, 0.0, nullptr);
  c.parts_ = {std::move(markdown), std::move(csv), std::move(latex)};
  return c;
}

Cell Cell::spanning(int columns, Align align) && {
  if (columns < 1) throw std::invalid_argument("text::Cell: a span of " + std::to_string(columns) + " columns");
  span_ = columns;
  span_align_ = align;
  return std::move(*this);
}

std::string Cell::markdown() const {
  switch (kind_) {
    case Kind::text:
    case Kind::math: return markdown_cell(s_);
    case Kind::code: return markdown_code(s_);
    case Kind::number:
    case Kind::sci: return number_or_dash(fmt_, x_);
    case Kind::verbatim: return s_;
    case Kind::per_format: return parts_[0].markdown();
  }
  return {};
}

std::string Cell::csv() const {
  switch (kind_) {
    case Kind::text:
    case Kind::code:
    case Kind::math: return csv_field(s_);
    case Kind::number:
      if (csv_fmt_) return std::isnan(x_) ? std::string() : text::number(csv_fmt_, x_);
      return csv_number(x_);
    case Kind::sci: return csv_number(x_);
    case Kind::verbatim: return s_;
    case Kind::per_format: return parts_[1].csv();
  }
  return {};
}

std::string Cell::latex() const {
  switch (kind_) {
    case Kind::text: return tex_escape(s_);
    case Kind::code: return s_.empty() ? std::string() : "\\texttt{" + tex_escape(s_) + "}";
    case Kind::math: return s_.empty() ? std::string() : "$" + s_ + "$";
    case Kind::number: return tex_number(fmt_, x_);
    case Kind::sci: return tex_sci(x_);
    case Kind::verbatim: return s_;
    case Kind::per_format: return parts_[2].latex();
  }
  return {};
}

namespace {
const char* markdown_rule(Align a) {
  switch (a) {
    case Align::left: return ":---|";
    case Align::right: return "---:|";
    case Align::center: return ":---:|";
    case Align::none: return "---|";
  }
  return "---|";
}
const char* latex_align(Align a) { return a == Align::right ? "r" : a == Align::center ? "c" : "l"; }
}  // namespace

Table::Table(std::vector<Column> columns) : columns_(std::move(columns)) {
  if (columns_.empty()) throw std::invalid_argument("text::Table: no columns");
}

void Table::add_row(std::vector<Cell> cells) {
  if (cells.size() != columns_.size())
    throw std::invalid_argument("text::Table: a row of " + std::to_string(cells.size()) + " cells for " +
                                std::to_string(columns_.size()) + " columns");
  rows_.push_back(std::move(cells));
}

std::string Table::markdown() const {
  std::string head = "|", rule = "|";
  for (const Column& c : columns_) {
    if (!c.in_markdown) continue;
    head += " " + markdown_cell(c.markdown_header.empty() ? c.csv_name : c.markdown_header) + " |";
    rule += markdown_rule(c.align);
  }
  std::string out = head + "\n" + rule + "\n";
  for (const auto& row : rows_) {
    out += "|";
    for (std::size_t i = 0; i < columns_.size(); ++i)
      if (columns_[i].in_markdown) out += " " + row[i].markdown() + " |";
    out += "\n";
  }
  return out;
}

std::string Table::csv() const {
  std::string out;
  bool first = true;
  for (const Column& c : columns_) {
    if (!c.in_csv) continue;
    out += (first ? "" : ",") + csv_field(c.csv_name);
    first = false;
  }
  out += "\n";
  for (const auto& row : rows_) {
    first = true;
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      if (!columns_[i].in_csv) continue;
      out += (first ? "" : ",") + row[i].csv();
      first = false;
    }
    out += "\n";
  }
  return out;
}

std::string Table::latex_tabular() const {
  std::string spec, head;
  std::size_t n_latex = 0;
  for (const Column& c : columns_) {
    if (!c.in_latex) continue;
    ++n_latex;
    spec += !c.latex_spec.empty() ? c.latex_spec : latex_align(c.align);
    const std::string h = !c.latex_header.empty()
                              ? c.latex_header
                              : tex_escape(c.markdown_header.empty() ? c.csv_name : c.markdown_header);
    head += (head.empty() ? "" : " & ") + h;
  }
  std::string out = "\\begin{tabular}{" + spec + "}\n\\toprule\n" + head + " \\\\\n\\midrule\n";
  for (const auto& row : rows_) {
    std::string line;
    bool first = true;
    int skip = 0;  // LaTeX columns still covered by the last spanning cell
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      if (!columns_[i].in_latex) continue;
      if (skip > 0) {
        --skip;
        continue;
      }
      const Cell& c = row[i];
      const int span = c.latex_span();
      line += first ? "" : " & ";
      if (span > 1) {
        line +=
            "\\multicolumn{" + std::to_string(span) + "}{" + latex_align(c.latex_span_align()) + "}{" + c.latex() + "}";
        skip = span - 1;
      } else {
        line += c.latex();
      }
      first = false;
    }
    out += line + " \\\\\n";
  }
  if (!footer_.empty())
    out += "\\midrule\n\\multicolumn{" + std::to_string(n_latex) + "}{l}{" + footer_.front().latex() + "} \\\\\n";
  return out + "\\bottomrule\n\\end{tabular}\n";
}

std::string Table::latex_float(const std::string& caption) const {
  return "\\begin{table}[htbp]\n\\centering\n\\caption{" + caption + "}\n" + latex_tabular() + "\\end{table}\n";
}

std::string comment_lines(std::string_view prefix, const std::vector<std::pair<std::string, std::string>>& pairs) {
  std::string out;
  for (const auto& [k, v] : pairs) out += std::string(prefix) + one_line(k) + ": " + one_line(v) + "\n";
  return out;
}

std::string markdown_bullets(const std::vector<std::pair<std::string, std::string>>& pairs) {
  std::string out;
  for (const auto& [k, v] : pairs) out += "- **" + markdown_cell(k) + "**: " + markdown_code(v) + "\n";
  return out;
}

}  // namespace kelvin::text
