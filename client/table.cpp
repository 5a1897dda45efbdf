#include "client/table.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <stdexcept>
#include <utility>

namespace granular::client {

namespace {

constexpr std::string_view kPlusMinus = " ± ";

std::string pad_right(const std::string& s, std::size_t width) {
  const std::size_t w = display_width(s);
  return w >= width ? s : s + std::string(width - w, ' ');
}

std::string pad_left(const std::string& s, std::size_t width) {
  const std::size_t w = display_width(s);
  return w >= width ? s : std::string(width - w, ' ') + s;
}

// The parts of a PlusMinus cell before and after " ± "; `after` is empty without one.
struct Split {
  std::string before, after;
  bool has_pm = false;
};

Split split_pm(const std::string& cell) {
  const auto at = cell.find(kPlusMinus);
  if (at == std::string::npos) return {cell, "", false};
  return {cell.substr(0, at), cell.substr(at + kPlusMinus.size()), true};
}

}  // namespace

std::size_t display_width(std::string_view text) {
  // Continuation bytes (10xxxxxx) do not start a code point.
  return static_cast<std::size_t>(std::count_if(text.begin(), text.end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0U) != 0x80U;
  }));
}

std::string truncate_display(std::string_view text, std::size_t width) {
  std::size_t points = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if ((static_cast<unsigned char>(text[i]) & 0xC0U) == 0x80U) continue;
    if (points == width) return std::string(text.substr(0, i));
    ++points;
  }
  return std::string(text);
}

Table::Table(std::vector<Column> columns) : columns_(std::move(columns)) {}

void Table::add_row(std::vector<std::string> cells) {
  if (cells.size() > columns_.size())
    throw std::logic_error("table row has more cells than columns");
  cells.resize(columns_.size());
  rows_.push_back(std::move(cells));
}

std::string Table::render() const {
  const std::size_t n = columns_.size();
  const bool header = std::any_of(columns_.begin(), columns_.end(),
                                  [](const Column& c) { return !c.header.empty(); });

  // For PlusMinus columns: the widest part before and after the "±".
  std::vector<std::size_t> before(n, 0), after(n, 0), width(n, 0);
  for (std::size_t c = 0; c < n; ++c) {
    if (header) width[c] = display_width(columns_[c].header);
    for (const auto& row : rows_) {
      if (columns_[c].align == Align::PlusMinus) {
        const Split s = split_pm(row[c]);
        if (s.has_pm) {
          before[c] = std::max(before[c], display_width(s.before));
          after[c] = std::max(after[c], display_width(s.after));
        }
      }
    }
    const std::size_t pm_width =
        after[c] > 0 || before[c] > 0 ? before[c] + display_width(kPlusMinus) + after[c] : 0;
    width[c] = std::max(width[c], pm_width);
    for (const auto& row : rows_)
      width[c] = std::max(width[c], display_width(row[c]));
  }

  auto render_cell = [&](std::size_t c, const std::string& cell) -> std::string {
    switch (columns_[c].align) {
      case Align::Left:
        return pad_right(cell, width[c]);
      case Align::Right:
        return pad_left(cell, width[c]);
      case Align::PlusMinus: {
        const Split s = split_pm(cell);
        if (!s.has_pm) return pad_left(cell, width[c]);
        // Right-align the whole aligned block in the column, so a wider header keeps the
        // block flush right like the numbers of a Right column.
        const std::string block =
            pad_left(s.before, before[c]) + std::string(kPlusMinus) + pad_right(s.after, after[c]);
        return pad_left(block, width[c]);
      }
    }
    return cell;
  };

  std::string out;
  auto emit = [&](const std::vector<std::string>& cells, bool is_header) {
    std::string line;
    for (std::size_t c = 0; c < n; ++c) {
      if (c > 0) line += "  ";
      // Headers follow their column's side, so they sit over the numbers.
      line += is_header ? (columns_[c].align == Align::Left ? pad_right(cells[c], width[c])
                                                            : pad_left(cells[c], width[c]))
                        : render_cell(c, cells[c]);
    }
    while (!line.empty() && line.back() == ' ')
      line.pop_back();
    out += line;
    out += '\n';
  };
  if (header) {
    std::vector<std::string> headers;
    for (const auto& col : columns_)
      headers.push_back(col.header);
    emit(headers, true);
  }
  for (const auto& row : rows_)
    emit(row, false);
  return out;
}

std::string csv_field(std::string_view text) {
  const bool quote = text.find_first_of(",\"\r\n") != std::string_view::npos ||
                     (!text.empty() && (text.front() == ' ' || text.back() == ' '));
  if (!quote) return std::string(text);
  std::string out = "\"";
  for (char ch : text) {
    if (ch == '"') out += '"';
    out += ch;
  }
  out += '"';
  return out;
}

std::string csv_line(const std::vector<std::string>& fields) {
  std::string out;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) out += ',';
    out += csv_field(fields[i]);
  }
  out += '\n';
  return out;
}

std::string exact_number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  if (ec != std::errc()) return fixed(value, 17);
  return std::string(buf, end);
}

std::string fixed(double value, int decimals) {
  if (std::isnan(value)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

std::string format_mean_std(double mean, double std, int decimals) {
  return fixed(mean, decimals) + std::string(kPlusMinus) + fixed(std, decimals);
}

std::string format_time_ms(std::int64_t unix_ms) {
  if (unix_ms == 0) return "-";
  const std::time_t t = static_cast<std::time_t>(unix_ms / 1000);
  std::tm tm{};
  localtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

}  // namespace granular::client
