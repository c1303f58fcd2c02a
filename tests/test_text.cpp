// io/text.hpp: one number formatter, one escaping rule per format, one Table type. Each rule is
// checked on the characters that break the format when they are not escaped.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "io/text.hpp"

using namespace kelvin::text;

TEST(Text, ExactNumbersReadBackToTheSameDouble) {
  for (double x : {0.1, 1.0 / 3.0, 20.761960392, -1e-300, 6.02214076e23}) EXPECT_EQ(std::stod(exact(x)), x) << x;
}

TEST(Text, NonFiniteNumbersAreADashNotANumber) {
  EXPECT_EQ(number_or_dash("%.3e", NAN), kDash);
  EXPECT_EQ(number_or_dash("%.3e", INFINITY), kDash);
  EXPECT_EQ(csv_number(NAN), "");
  EXPECT_EQ(csv_number(-INFINITY), "-inf");
  EXPECT_EQ(tex_sci(NAN), kTexDash);
  EXPECT_EQ(tex_number("%g", -INFINITY), kTexDash);
  EXPECT_EQ(number_or_dash("%.2f", 1.5), "1.50");
}

TEST(Text, MarkdownEscapesThePipeAndFoldsLineBreaks) {
  EXPECT_EQ(markdown_cell("a|b\nc"), "a\\|b c");
  EXPECT_EQ(markdown_code("x"), "`x`");
  EXPECT_EQ(markdown_code("a`b"), "`` a`b ``");
}

TEST(Text, CsvQuotesFieldsWithCommasQuotesAndLineBreaks) {
  EXPECT_EQ(csv_field("plain"), "plain");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
}

TEST(Text, LatexEscapesEverySpecialCharacter) {
  EXPECT_EQ(tex_escape("\\&%$#_{}~^<>|"),
            "\\textbackslash{}\\&\\%\\$\\#\\_\\{\\}\\textasciitilde{}\\textasciicircum{}\\textless{}"
            "\\textgreater{}\\textbar{}");
  EXPECT_EQ(tex_escape("strang_fused\nx"), "strang\\_fused x");
  EXPECT_EQ(tex_sci(-1.234e-5), "$-1.23\\times 10^{-5}$");
  EXPECT_EQ(tex_sci(0.0), "$0$");
}

TEST(Text, TableRendersTheSameRowsInEachFormat) {
  Table t({{"variant", "variant", "Variant", Align::left},
           {"err", "|e_M|", "$|e_M|$"},
           {"signed", "", "", Align::right, true, false, false}});
  t.add_row({Cell::text("a_b|c"), Cell::sci(1.5e-9), Cell::number(-1.5e-9, "%.3e")});
  t.add_row({Cell::code("x,y"), Cell::sci(NAN), Cell::number(NAN, "%g")});
  EXPECT_EQ(t.markdown(), "| variant | \\|e_M\\| |\n|:---|---:|\n| a_b\\|c | 1.50e-09 |\n| `x,y` | \xE2\x80\x94 |\n");
  EXPECT_EQ(t.csv(), "variant,err,signed\na_b|c,1.5e-09,-1.5e-09\n\"x,y\",,\n");
  EXPECT_EQ(t.latex_tabular(),
            "\\begin{tabular}{lr}\n\\toprule\nVariant & $|e_M|$ \\\\\n\\midrule\n"
            "a\\_b\\textbar{}c & $1.50\\times 10^{-9}$ \\\\\n\\texttt{x,y} & --- \\\\\n\\bottomrule\n\\end{tabular}\n");
}

TEST(Text, ARowOfTheWrongWidthIsRefused) {
  Table t({{"a", "", ""}, {"b", "", ""}});
  EXPECT_THROW(t.add_row({Cell::text("only one")}), std::invalid_argument);
  EXPECT_THROW(Table({}), std::invalid_argument);
}

TEST(Text, AlignmentsRenderInMarkdownAndLatex) {
  Table t({{"l", "", "", Align::left},
           {"r"},
           {"c", "", "", Align::center},
           {"n", "", "", Align::none},
           {"p", "", "", Align::left, true, true, true, "p{5cm}"}});
  t.add_row({Cell::text("a"), Cell::text("b"), Cell::text("c"), Cell::text("d"), Cell::text("e")});
  EXPECT_EQ(t.markdown(), "| l | r | c | n | p |\n|:---|---:|:---:|---|:---|\n| a | b | c | d | e |\n");
  EXPECT_EQ(t.latex_tabular().substr(0, 30), "\\begin{tabular}{lrclp{5cm}}\n\\t");
}

TEST(Text, ASpanningCellCoversItsLatexColumnsOnly) {
  Table t({{"q", "", "", Align::left}, {"csv_only", "", "", Align::right, true, false, false}, {"a"}, {"b"}, {"c"}});
  t.add_row({Cell::text("x"), Cell::number(1.0, "%g"),
             Cell::per_format(Cell::number(NAN, "%g"), Cell::text(""), Cell::text("not_asymptotic"))
                 .spanning(2, Align::center),
             Cell::number(NAN, "%g"), Cell::number(2.5, "%g")});
  t.set_latex_footer(Cell::verbatim("fit: $p = 2$"));
  EXPECT_EQ(t.markdown(), "| q | a | b | c |\n|:---|---:|---:|---:|\n| x | \xE2\x80\x94 | \xE2\x80\x94 | 2.5 |\n");
  EXPECT_EQ(t.csv(), "q,csv_only,a,b,c\nx,1,,,2.5\n");
  EXPECT_EQ(t.latex_tabular(),
            "\\begin{tabular}{lrrr}\n\\toprule\nq & a & b & c \\\\\n\\midrule\n"
            "x & \\multicolumn{2}{c}{not\\_asymptotic} & $2.5$ \\\\\n"
            "\\midrule\n\\multicolumn{4}{l}{fit: $p = 2$} \\\\\n\\bottomrule\n\\end{tabular}\n");
  EXPECT_THROW(Cell::text("x").spanning(0, Align::left), std::invalid_argument);
}

TEST(Text, ANumberMayCarryItsOwnCsvFormat) {
  // A timing in %.6g; NaN is still an empty field, infinity is spelled out.
  EXPECT_EQ(Cell::number(0.123456789, "%.2f", "%.6g").csv(), "0.123457");
  EXPECT_EQ(Cell::number(0.123456789, "%.2f", "%.6g").markdown(), "0.12");
  EXPECT_EQ(Cell::number(NAN, "%.2f", "%.6g").csv(), "");
  EXPECT_EQ(Cell::number(INFINITY, "%.2f", "%.6g").csv(), "inf");
  EXPECT_EQ(Cell::sci(1.5e-9, "%.3e").markdown(), "1.500e-09");
  EXPECT_EQ(Cell::verbatim("a|b_c").markdown(), "a|b_c");
  EXPECT_EQ(Cell::verbatim("a|b_c").latex(), "a|b_c");
}

TEST(Text, TheFloatAndTheCommentLinesWrapTheTable) {
  Table t({{"a"}});
  t.add_row({Cell::integer(3)});
  EXPECT_EQ(t.latex_float("Cap \\& more"),
            "\\begin{table}[htbp]\n\\centering\n\\caption{Cap \\& more}\n" + t.latex_tabular() + "\\end{table}\n");
  EXPECT_EQ(comment_lines("# ", {{"commit", "abc"}, {"command", "kelvin\nstudy"}}),
            "# commit: abc\n# command: kelvin study\n");
}

TEST(Text, ProvenanceBulletsEscapeTheKeyAndCodeTheValue) {
  EXPECT_EQ(markdown_bullets({{"commit", "abc"}, {"a|b", "x `y` | z"}}),
            "- **commit**: `abc`\n- **a\\|b**: `` x `y` \\| z ``\n");
}

TEST(Text, ACsvLineJoinsExactNumbersAndIntegers) {
  std::string s = "t,ring,e\n";
  CsvLine line(s);
  line << 0.1 << std::size_t{3} << NAN << -INFINITY << 7L;
  line.end();
  EXPECT_EQ(s, "t,ring,e\n0.10000000000000001,3,nan,-inf,7\n");
  EXPECT_EQ(std::stod(s.substr(9, 19)), 0.1);
}
