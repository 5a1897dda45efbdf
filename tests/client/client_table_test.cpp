// Text tables, CSV and number formats of the client (client/table.hpp), and the results
// table and CSV built from them (client/result_commands.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "client/result_commands.hpp"
#include "client/table.hpp"

namespace granular::client {
namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    lines.push_back(line);
  return lines;
}

// The column (in code points) where `needle` starts in `line`.
std::size_t column_of(const std::string& line, const std::string& needle) {
  const auto at = line.find(needle);
  EXPECT_NE(at, std::string::npos) << needle << " not in: " << line;
  return display_width(std::string_view(line).substr(0, at));
}

TEST(ClientTable, AlignsLeftAndRightColumnsAndTrimsTrailingSpaces) {
  Table t({{"NAME"}, {"N", Align::Right}, {"NOTE"}});
  t.add_row({"a", "1", ""});
  t.add_row({"longer", "12345", "x"});
  EXPECT_EQ(t.render(),
            "NAME        N  NOTE\n"
            "a           1\n"
            "longer  12345  x\n");
}

TEST(ClientTable, CountsUtf8CodePointsAsOneColumn) {
  EXPECT_EQ(display_width("ν"), 1U);
  EXPECT_EQ(display_width("0.5 ± 0.1"), 9U);
  Table t({{"ν", Align::Right}, {"X"}});
  t.add_row({"0.81", "a"});
  EXPECT_EQ(t.render(), "   ν  X\n0.81  a\n");
}

TEST(ClientTable, PlusMinusColumnLinesUpOnTheSign) {
  Table t({{"CASE"}, {"q/p", Align::PlusMinus}});
  t.add_row({"A", format_mean_std(0.41234, 0.0031, 4)});
  t.add_row({"B", format_mean_std(12.5, 0.25, 2)});
  t.add_row({"C", "-"});
  const auto lines = lines_of(t.render());
  ASSERT_EQ(lines.size(), 4U);
  EXPECT_EQ(lines[1], "A     0.4123 ± 0.0031");
  EXPECT_EQ(column_of(lines[1], "±"), column_of(lines[2], "±"));
  // The means end at the sign, the deviations start after it.
  EXPECT_EQ(lines[2], "B      12.50 ± 0.25");
  // A cell without a deviation is right-aligned, as is the header.
  EXPECT_EQ(display_width(lines[3]), display_width(lines[1]));
  EXPECT_EQ(lines[3].back(), '-');
  EXPECT_EQ(display_width(lines[0]), display_width(lines[1]));
}

TEST(ClientTable, KeyValueTableHasNoHeaderLine) {
  Table t({{""}, {""}});
  t.add_row({"study", "st-1"});
  t.add_row({"request id", "r"});
  EXPECT_EQ(t.render(), "study       st-1\nrequest id  r\n");
}

TEST(ClientTable, ShortRowsArePaddedAndLongRowsRefused) {
  Table t({{"A"}, {"B"}});
  t.add_row({"x"});
  EXPECT_EQ(t.render(), "A  B\nx\n");
  EXPECT_THROW(t.add_row({"1", "2", "3"}), std::logic_error);
}

TEST(ClientTable, TruncatesWithoutCuttingACodePoint) {
  EXPECT_EQ(truncate_display("abc", 5), "abc");
  EXPECT_EQ(truncate_display("abcdef", 3), "abc");
  EXPECT_EQ(truncate_display("ν ±x", 3), "ν ±");
  EXPECT_EQ(truncate_display("νν", 1), "ν");
  EXPECT_EQ(truncate_display("x", 0), "");
}

TEST(ClientCsv, QuotesOnlyWhatNeedsIt) {
  EXPECT_EQ(csv_field("plain"), "plain");
  EXPECT_EQ(csv_field(""), "");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(csv_field("cr\r"), "\"cr\r\"");
  EXPECT_EQ(csv_field(" padded"), "\" padded\"");
  EXPECT_EQ(csv_field("in side"), "in side");
  EXPECT_EQ(csv_line({"a", "b,c", ""}), "a,\"b,c\",\n");
}

TEST(ClientNumbers, ExactNumbersReadBackTheSameDouble) {
  for (double v : {0.1, 1.0 / 3.0, 1e-300, 123456789.125, -2.5, 0.0}) {
    const std::string s = exact_number(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
  }
  EXPECT_EQ(exact_number(0.1), "0.1");
  EXPECT_EQ(exact_number(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(exact_number(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(fixed(0.41256, 3), "0.413");
  EXPECT_EQ(fixed(std::nan(""), 3), "-");
  EXPECT_EQ(format_mean_std(0.5, 0.01, 2), "0.50 ± 0.01");
}

TEST(ClientNumbers, TimesAreLocalAndZeroIsUnset) {
  setenv("TZ", "UTC", 1);
  tzset();
  EXPECT_EQ(format_time_ms(0), "-");
  EXPECT_EQ(format_time_ms(1714566896789), "2024-05-01 12:34:56");
}

granular::v1::GetResultsResponse two_results() {
  granular::v1::GetResultsResponse r;
  auto* a = r.add_results();
  a->set_run_id("run-a");
  a->set_name("A-S0.000-seed1");
  a->set_shape_case(granular::v1::Study::A);
  a->set_size_span(0.0);
  a->set_seed(1);
  a->set_rows(25);
  a->set_from_strain(0.24);
  a->mutable_solid_fraction()->set_mean(0.81234);
  a->mutable_solid_fraction()->set_std(0.0021);
  a->mutable_q_over_p()->set_mean(0.4123);
  a->mutable_q_over_p()->set_std(0.031);
  a->mutable_coordination()->set_mean(3.9);
  a->mutable_coordination()->set_std(0.12);
  a->mutable_floating_fraction()->set_mean(0.1);
  a->mutable_floating_fraction()->set_std(0.01);
  auto* b = r.add_results();
  *b = *a;
  b->set_run_id("run-b");
  b->set_name("A-S0.500-seed1, \"copy\"");
  b->set_size_span(0.5);
  b->mutable_q_over_p()->set_mean(10.5);
  b->set_reused_from("run-x");
  auto* p = r.add_pending();
  p->set_id("run-p");
  p->set_name("A-S0.900-seed1");
  p->set_state(granular::v1::RUN_STATE_RUNNING);
  p->set_progress_strain(0.1);
  p->set_target_strain(0.3);
  return r;
}

TEST(ClientResults, TableShowsMeanStdAlignedThenPendingRuns) {
  granular::v1::GetResultsResponse results = two_results();
  results.mutable_results(1)->set_name("A-S0.500-seed1");  // named by its case, S and seed
  const auto lines = lines_of(render_results_table(results));
  ASSERT_GE(lines.size(), 6U);
  EXPECT_EQ(lines[0].substr(0, 4), "CASE");
  EXPECT_NE(lines[1].find("0.8123 ± 0.0021"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find("10.5000 ± 0.0310"), std::string::npos) << lines[2];
  EXPECT_EQ(column_of(lines[1], "0.0310"), column_of(lines[2], "0.0310"));
  EXPECT_NE(lines[2].find("reused from run-x"), std::string::npos);
  EXPECT_EQ(lines[3], "");
  EXPECT_EQ(lines[4], "pending:");
  EXPECT_NE(lines[6].find("RUNNING"), std::string::npos);
  EXPECT_NE(lines[6].find("0.100/0.300"), std::string::npos);
}

// A scaling study's scaled samples share their prototype's seed and their S may repeat: a
// name that says more than the case, S and seed gets a first column.
TEST(ClientResults, RunsNamedBeyondCaseSpanAndSeedShowTheirNames) {
  granular::v1::GetResultsResponse results = two_results();
  results.mutable_results(1)->set_name("A-S0.000-seed1-parallel");
  const auto lines = lines_of(render_results_table(results));
  ASSERT_GE(lines.size(), 3U);
  EXPECT_EQ(lines[0].substr(0, 4), "NAME");
  EXPECT_NE(lines[0].find("CASE"), std::string::npos);
  EXPECT_EQ(lines[1].rfind("A-S0.000-seed1 ", 0), 0U) << lines[1];
  EXPECT_EQ(lines[2].rfind("A-S0.000-seed1-parallel ", 0), 0U) << lines[2];
  EXPECT_EQ(column_of(lines[1], "0.0310"), column_of(lines[2], "0.0310"));
}

TEST(ClientResults, CsvHasMeanAndStdColumnsAndQuotesNames) {
  const auto lines = lines_of(render_results_csv(two_results()));
  ASSERT_EQ(lines.size(), 3U);  // header and the two results; pending runs are not rows
  EXPECT_EQ(lines[0],
            "run_id,name,case,size_span,seed,from_strain,rows,solid_fraction_mean,"
            "solid_fraction_std,q_over_p_mean,q_over_p_std,p_mean,p_std,coordination_mean,"
            "coordination_std,floating_fraction_mean,floating_fraction_std,balance_yy_mean,"
            "balance_yy_std,balance_xy_mean,balance_xy_std,unbalanced_mean_mean,"
            "unbalanced_mean_std,unbalanced_max_mean,unbalanced_max_std,capped_fraction,"
            "reused_from,warnings");
  EXPECT_EQ(lines[1],
            "run-a,A-S0.000-seed1,A,0,1,0.24,25,0.81234,0.0021,0.4123,0.031,0,0,3.9,"
            "0.12,0.1,0.01,0,0,0,0,0,0,0,0,0,,");
  EXPECT_EQ(lines[2].rfind("run-b,\"A-S0.500-seed1, \"\"copy\"\"\",A,0.5,", 0), 0U) << lines[2];
}

TEST(ClientResults, RunHealthWarningsShowInTheNoteTheCsvAndTheBlock) {
  granular::v1::GetResultsResponse r = two_results();
  granular::v1::RunResult* first = r.mutable_results(0);
  first->add_warnings(
      "wall_load: top wall normal stress 0.5 at strain 0.1, outside [0.60, 1.67] P");
  first->add_warnings("kinetic_energy: kinetic energy 9 at strain 0.2, above 5 times (3 rows)");
  const auto table = lines_of(render_results_table(r));
  EXPECT_NE(table[1].find("warning: wall_load, kinetic_energy"), std::string::npos) << table[1];
  // The second run's note is unchanged: reused, no warning.
  EXPECT_EQ(table[2].find("warning"), std::string::npos) << table[2];
  const auto csv = lines_of(render_results_csv(r));
  EXPECT_NE(csv[1].find(",\"wall_load: top wall normal stress 0.5 at strain 0.1, outside [0.60, "
                        "1.67] P; kinetic_energy: "),
            std::string::npos)
      << csv[1];
  const std::string block = render_result_block(*first);
  EXPECT_NE(block.find("warning: kinetic_energy: kinetic energy 9 at strain 0.2, above 5 times "
                       "(3 rows)\n"),
            std::string::npos)
      << block;
}

TEST(ClientResults, TheSolveChecksShowInTheTableAndTheBlock) {
  granular::v1::GetResultsResponse r = two_results();
  granular::v1::RunResult* first = r.mutable_results(0);
  first->mutable_balance_yy()->set_mean(0.0486);
  first->mutable_balance_yy()->set_std(0.18);
  first->mutable_balance_xy()->set_mean(-0.0277);
  first->mutable_unbalanced_mean()->set_mean(0.098);
  first->mutable_unbalanced_max()->set_mean(1.83);
  first->set_capped_fraction(0.0125);
  const auto table = lines_of(render_results_table(r));
  EXPECT_NE(table[0].find("Δσyy/P"), std::string::npos) << table[0];
  EXPECT_NE(table[1].find("+0.049  -0.028  0.098"), std::string::npos) << table[1];
  const std::string block = render_result_block(*first);
  EXPECT_NE(block.find("solve check: σyy - wall 0.0486 ± 0.1800 P, σxy - wall -0.0277 ± 0.0000 P; "
                       "unbalanced force 0.0980 ± 0.0000 (largest 1.8300 ± 0.0000) of the mean "
                       "contact force; 1.25 % of steps at the sweep cap\n"),
            std::string::npos)
      << block;
}

TEST(ClientResults, SeriesColumnsAreMetricRowFieldsInOrder) {
  const auto header = series_header();
  ASSERT_EQ(header.size(), 23U);
  EXPECT_EQ(header.front(), "step");
  EXPECT_EQ(header[1], "strain");
  EXPECT_EQ(header[17], "kinetic_energy");
  EXPECT_EQ(header.back(), "capped_fraction");
  granular::v1::MetricRow row;
  row.set_step(1200);
  row.set_strain(0.125);
  row.set_nlgs_iterations(42);
  row.set_kinetic_energy(1e-9);
  const auto values = series_values(row);
  ASSERT_EQ(values.size(), header.size());
  EXPECT_EQ(values[0], "1200");
  EXPECT_EQ(values[1], "0.125");
  EXPECT_EQ(values[14], "42");
  EXPECT_EQ(header[14], "nlgs_iterations");
  EXPECT_EQ(values[17], "1e-09");
}

}  // namespace
}  // namespace granular::client
