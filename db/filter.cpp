// List filters and page tokens (the grammar is in db/types.hpp and docs/store.md).
#include <cctype>
#include <charconv>
#include <stdexcept>
#include <vector>

#include "db/store_internal.hpp"

namespace granular::db::detail {

namespace {

bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

class FilterParser {
 public:
  FilterParser(std::string_view text, std::span<const std::string_view> allowed)
      : text_(text), allowed_(allowed) {}

  Filter parse() {
    Filter f;
    skip_blanks();
    if (at_end()) return f;
    for (;;) {
      term(f);
      skip_blanks();
      if (at_end()) return f;
      const std::size_t start = pos_;
      const std::string word = bare_word();
      if (word != "AND" && word != "and") {
        fail("expected AND at offset " + std::to_string(start) + ", found \"" + word + "\"");
      }
      skip_blanks();
      if (at_end()) fail("a term must follow the final AND");
    }
  }

 private:
  void term(Filter& f) {
    const std::size_t start = pos_;
    std::string key;
    while (!at_end() && (std::islower(static_cast<unsigned char>(peek())) || peek() == '_')) {
      key += text_[pos_++];
    }
    if (key.empty() || at_end() || peek() != '=') {
      // Name the whole word, not the empty key, so the caller sees what was wrong.
      pos_ = start;
      fail("expected key=value at offset " + std::to_string(start) + ", found \"" + bare_word() +
           "\"");
    }
    ++pos_;  // '='
    bool known = false;
    for (std::string_view k : allowed_)
      known = known || k == key;
    if (!known) {
      std::string list;
      for (std::string_view k : allowed_)
        list += (list.empty() ? "" : ", ") + std::string(k);
      fail("unknown key \"" + key + "\" (known: " + list + ")");
    }
    const std::string value = this->value(key);
    if (key == "state") {
      if (f.state) fail("key \"state\" given twice");
      try {
        f.state = parse_run_state(value);
      } catch (const std::invalid_argument& e) {
        fail(e.what());
      }
    } else if (key == "name") {
      if (f.name) fail("key \"name\" given twice");
      f.name = value;
    }
  }

  std::string value(const std::string& key) {
    if (at_end() || is_blank(peek())) fail("key \"" + key + "\" has no value");
    if (peek() != '"') return bare_word();
    ++pos_;
    std::string out;
    for (;;) {
      if (at_end()) fail("unterminated quoted value of key \"" + key + "\"");
      const char c = text_[pos_++];
      if (c == '"') break;
      if (c == '\\') {
        if (at_end() || (peek() != '"' && peek() != '\\')) {
          fail("bad escape in the value of key \"" + key + "\" (only \\\" and \\\\)");
        }
        out += text_[pos_++];
      } else {
        out += c;
      }
    }
    if (!at_end() && !is_blank(peek())) {
      fail("a blank must follow the quoted value of key \"" + key + "\"");
    }
    return out;
  }

  std::string bare_word() {
    std::string out;
    while (!at_end() && !is_blank(peek())) {
      if (peek() == '"') fail("'\"' inside an unquoted value at offset " + std::to_string(pos_));
      out += text_[pos_++];
    }
    return out;
  }

  void skip_blanks() {
    while (!at_end() && is_blank(peek()))
      ++pos_;
  }
  bool at_end() const { return pos_ >= text_.size(); }
  char peek() const { return text_[pos_]; }

  [[noreturn]] void fail(const std::string& why) const {
    throw std::invalid_argument("bad filter \"" + std::string(text_) + "\": " + why);
  }

  std::string_view text_;
  std::span<const std::string_view> allowed_;
  std::size_t pos_ = 0;
};

// FNV-1a: ties a token to its filter; not a security measure.
std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

constexpr char kSep = '\x1f';
constexpr const char* kHex = "0123456789abcdef";

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> parts;
  std::size_t at = 0;
  for (;;) {
    const std::size_t next = s.find(kSep, at);
    parts.push_back(s.substr(at, next == std::string_view::npos ? s.size() - at : next - at));
    if (next == std::string_view::npos) return parts;
    at = next + 1;
  }
}

}  // namespace

Filter parse_filter(std::string_view filter, std::span<const std::string_view> allowed) {
  return FilterParser(filter, allowed).parse();
}

int page_size(const ListQuery& query) {
  if (query.page_size < 0) {
    throw std::invalid_argument("page_size must be >= 0, got " + std::to_string(query.page_size));
  }
  if (query.page_size == 0) return 50;
  return std::min(query.page_size, 1000);
}

std::string encode_page_token(std::string_view kind, std::string_view scope,
                              std::string_view filter, const PageKey& key) {
  std::string payload(kind);
  payload += kSep;
  payload += scope;
  payload += kSep;
  payload += std::to_string(fnv1a(filter));
  payload += kSep;
  payload += std::to_string(key.number);
  payload += kSep;
  payload += key.id;
  std::string token;
  token.reserve(payload.size() * 2);
  for (unsigned char c : payload) {
    token += kHex[c >> 4];
    token += kHex[c & 15];
  }
  return token;
}

PageKey decode_page_token(std::string_view token, std::string_view kind, std::string_view scope,
                          std::string_view filter) {
  const auto refuse = [&](const std::string& why) {
    const std::string shown(token.substr(0, 64));
    return std::invalid_argument("bad page_token \"" + shown + (token.size() > 64 ? "..." : "") +
                                 "\": " + why);
  };
  if (token.size() % 2 != 0) throw refuse("not a token of this listing");
  std::string payload;
  payload.reserve(token.size() / 2);
  for (std::size_t i = 0; i < token.size(); i += 2) {
    const auto hi = std::string_view(kHex).find(token[i]);
    const auto lo = std::string_view(kHex).find(token[i + 1]);
    if (hi == std::string_view::npos || lo == std::string_view::npos) {
      throw refuse("not a token of this listing");
    }
    payload += static_cast<char>(hi * 16 + lo);
  }
  const auto parts = split(payload);
  if (parts.size() != 5 || parts[0] != kind) throw refuse("not a token of this listing");
  if (parts[1] != scope) throw refuse("issued for another study");
  if (parts[2] != std::to_string(fnv1a(filter))) throw refuse("issued for another filter");
  PageKey key;
  const char* end = parts[3].data() + parts[3].size();
  const auto [ptr, ec] = std::from_chars(parts[3].data(), end, key.number);
  if (ec != std::errc() || ptr != end) throw refuse("not a token of this listing");
  key.id = std::string(parts[4]);
  return key;
}

}  // namespace granular::db::detail
