// Text output: aligned tables for people, CSV for programs, and the number and time formats
// both use.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace granular::client {

// How a column lines up its cells.
//  Left, Right: the usual.
//  PlusMinus: cells "mean ± std" (format_mean_std) line up on the "±": the means are
//  right-aligned before it, the deviations left-aligned after it. A cell without " ± " is
//  right-aligned as a whole.
enum class Align { Left, Right, PlusMinus };

struct Column {
  std::string header;
  Align align = Align::Left;
};

class Table {
 public:
  // No header line is printed when every header is empty (key-value listings).
  explicit Table(std::vector<Column> columns);

  // A row with fewer cells than columns is padded with empty cells; more is a logic error.
  void add_row(std::vector<std::string> cells);
  std::size_t rows() const { return rows_.size(); }

  // Columns separated by two spaces, widths measured in characters (UTF-8 code points, so
  // "ν" and "±" count one), trailing spaces removed, every line ending in '\n'.
  std::string render() const;

 private:
  std::vector<Column> columns_;
  std::vector<std::vector<std::string>> rows_;
};

// The width of UTF-8 text in terminal columns, taking every code point as one column.
std::size_t display_width(std::string_view text);
// The longest prefix of `text` at most `width` columns wide, never cutting a code point.
std::string truncate_display(std::string_view text, std::size_t width);

// One CSV field (RFC 4180): quoted when it holds a comma, a quote, a line break or leading or
// trailing spaces; quotes inside are doubled.
std::string csv_field(std::string_view text);
// A CSV record of those fields, ending in '\n'.
std::string csv_line(const std::vector<std::string>& fields);

// Shortest text that reads back as the same double (for CSV and JSON-like output); "nan",
// "inf" and "-inf" for the non-finite values.
std::string exact_number(double value);
// Fixed-point with `decimals` digits ("0.4120"); "-" for NaN.
std::string fixed(double value, int decimals);
// "0.4120 ± 0.0031".
std::string format_mean_std(double mean, double std, int decimals);
// Local time "2024-05-01 12:34:56" of a unix time in milliseconds; "-" for 0 (not set).
std::string format_time_ms(std::int64_t unix_ms);

}  // namespace granular::client
