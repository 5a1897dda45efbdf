#include "picture/svg_writer.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

namespace granular::svg {

namespace {

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument("svg: " + what);
}

std::string hex_byte(unsigned char c) {
  static const char* digits = "0123456789abcdef";
  return std::string("0x") + digits[c >> 4] + digits[c & 15];
}

// Length of the UTF-8 sequence starting at s[i], or 0 if it is not a valid one (overlong forms,
// surrogates and code points past U+10FFFF included, as XML parsers refuse them).
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  std::size_t n = 0;
  unsigned min = 0, cp = 0;
  if (c < 0x80) return 1;
  if ((c & 0xE0) == 0xC0)
    n = 2, cp = c & 0x1Fu, min = 0x80;
  else if ((c & 0xF0) == 0xE0)
    n = 3, cp = c & 0x0Fu, min = 0x800;
  else if ((c & 0xF8) == 0xF0)
    n = 4, cp = c & 0x07u, min = 0x10000;
  else
    return 0;
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (byte(i + k) & 0x3Fu);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  // U+FFFE and U+FFFF are not XML characters either.
  if (cp == 0xFFFE || cp == 0xFFFF) return 0;
  return n;
}

std::string escape(std::string_view s, bool attribute) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x80) {
      const std::size_t n = utf8_length(s, i);
      if (n == 0)
        bad("byte " + hex_byte(c) + " at offset " + std::to_string(i) + " is not valid UTF-8");
      out.append(s.substr(i, n));
      i += n;
      continue;
    }
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += attribute ? "&quot;" : "\"";
        break;
      case '\'':
        out += attribute ? "&apos;" : "'";
        break;
      // In an attribute value a parser replaces literal white space by spaces; the character
      // references keep them.
      case '\t':
        out += attribute ? "&#9;" : "\t";
        break;
      case '\n':
        out += attribute ? "&#10;" : "\n";
        break;
      case '\r':
        out += "&#13;";  // a literal one would be folded into the newline
        break;
      default:
        if (c < 0x20)
          bad("control character " + hex_byte(c) + " at offset " + std::to_string(i) +
              " cannot be written in XML");
        out += static_cast<char>(c);
    }
    ++i;
  }
  return out;
}

// XML names as the pictures use them: ASCII letters, digits and "_:.-", not starting with a
// digit, '.' or '-'.
void check_name(std::string_view name, const char* what) {
  auto start = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c == ':';
  };
  auto rest = [&](char c) { return start(c) || (c >= '0' && c <= '9') || c == '-' || c == '.'; };
  bool ok = !name.empty() && start(name[0]);
  for (std::size_t i = 1; ok && i < name.size(); ++i)
    ok = rest(name[i]);
  if (!ok) bad(std::string(what) + " name '" + std::string(name) + "' is not an XML name");
}

void check_decimals(int decimals) {
  if (decimals < 0 || decimals > 9)
    bad("decimals " + std::to_string(decimals) + " is not in [0, 9]");
}

}  // namespace

std::string escape_text(std::string_view text) {
  return escape(text, false);
}
std::string escape_attribute(std::string_view value) {
  return escape(value, true);
}

void append_number(std::string& out, double v, int decimals) {
  check_decimals(decimals);
  if (!std::isfinite(v)) bad("number " + std::to_string(v) + " is not finite");
  // Fixed notation of a double needs at most 309 digits before the point.
  char buf[340];
  const auto [end, ec] =
      std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  if (ec != std::errc()) bad("number " + std::to_string(v) + " could not be formatted");
  char* last = end;
  if (decimals > 0) {
    while (last[-1] == '0')
      --last;
    if (last[-1] == '.') --last;
  }
  std::string_view s(buf, static_cast<std::size_t>(last - buf));
  if (s == "-0") s = "0";
  out.append(s);
}

std::string format_number(double v, int decimals) {
  std::string s;
  append_number(s, v, decimals);
  return s;
}

void PathData::point(char command, double x, double y) {
  if (!d_.empty()) d_ += ' ';
  d_ += command;
  append_number(d_, x, decimals_);
  d_ += ' ';
  append_number(d_, y, decimals_);
}

PathData& PathData::move_to(double x, double y) {
  point('M', x, y);
  return *this;
}

PathData& PathData::line_to(double x, double y) {
  if (d_.empty()) bad("a path must start with move_to");
  point('L', x, y);
  return *this;
}

PathData& PathData::close() {
  if (d_.empty()) bad("a path must start with move_to");
  d_ += " Z";
  return *this;
}

Writer::Writer(double width, double height, int decimals) : decimals_(decimals) {
  check_decimals(decimals);
  if (!(width > 0.0) || !std::isfinite(width))
    bad("picture width " + std::to_string(width) + " is not positive");
  if (!(height > 0.0) || !std::isfinite(height))
    bad("picture height " + std::to_string(height) + " is not positive");
  out_ = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  open("svg");
  attr("xmlns", "http://www.w3.org/2000/svg");
  attr("width", width);
  attr("height", height);
  attr("viewBox", "0 0 " + number(width) + " " + number(height));
}

void Writer::end_start_tag() {
  if (!start_tag_open_) return;
  out_ += ">\n";
  start_tag_open_ = false;
}

Writer& Writer::open(std::string_view tag) {
  check_name(tag, "element");
  if (finished_) bad("element '" + std::string(tag) + "' after the end of the document");
  end_start_tag();
  if (!stack_.empty()) stack_.back().has_content = true;
  out_ += '<';
  out_ += tag;
  stack_.push_back({std::string(tag), false});
  start_tag_open_ = true;
  return *this;
}

Writer& Writer::attr(std::string_view name, std::string_view value) {
  check_name(name, "attribute");
  if (!start_tag_open_)
    bad("attribute '" + std::string(name) + "' after the content of its element");
  out_ += ' ';
  out_ += name;
  out_ += "=\"";
  out_ += escape_attribute(value);
  out_ += '"';
  return *this;
}

Writer& Writer::attr(std::string_view name, double value) {
  check_name(name, "attribute");
  if (!start_tag_open_)
    bad("attribute '" + std::string(name) + "' after the content of its element");
  out_ += ' ';
  out_ += name;
  out_ += "=\"";
  append_number(out_, value, decimals_);
  out_ += '"';
  return *this;
}

Writer& Writer::text(std::string_view content) {
  if (stack_.empty()) bad("text outside the root element");
  if (start_tag_open_) {
    out_ += '>';  // no newline: it would become part of the text
    start_tag_open_ = false;
  }
  stack_.back().has_content = true;
  out_ += escape_text(content);
  return *this;
}

Writer& Writer::close() {
  if (stack_.empty()) bad("close() without an open element");
  const Open& top = stack_.back();
  if (start_tag_open_ && !top.has_content) {
    out_ += "/>\n";
    start_tag_open_ = false;
  } else {
    end_start_tag();
    out_ += "</" + top.tag + ">\n";
  }
  stack_.pop_back();
  if (stack_.empty()) finished_ = true;
  return *this;
}

void Writer::set_decimals(int decimals) {
  check_decimals(decimals);
  decimals_ = decimals;
}

std::string Writer::finish() {
  while (!stack_.empty())
    close();
  std::string doc = std::move(out_);
  out_.clear();
  finished_ = true;
  return doc;
}

}  // namespace granular::svg
