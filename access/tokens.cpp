#include "access/tokens.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace granular::access {

const char* role_name(Role role) {
  switch (role) {
    case Role::Reader:
      return "reader";
    case Role::Submitter:
      return "submitter";
    case Role::Worker:
      return "worker";
  }
  return "?";
}

std::optional<Role> role_from_name(std::string_view name) {
  if (name == "reader") return Role::Reader;
  if (name == "submitter") return Role::Submitter;
  if (name == "worker") return Role::Worker;
  return std::nullopt;
}

bool allows(Role held, Role needed) {
  if (held == needed) return true;
  return held == Role::Submitter && needed == Role::Reader;
}

namespace {

// Equal texts, compared without stopping at the first difference.
bool same(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i)
    diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace

TokenTable TokenTable::parse(std::string_view text, const std::string& source) {
  TokenTable table;
  std::istringstream in{std::string(text)};
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line[start] == '#') continue;
    const std::string where = source + ":" + std::to_string(number);
    std::istringstream fields(line);
    std::string role, token, extra;
    fields >> role >> token >> extra;
    const std::optional<Role> r = role_from_name(role);
    // The field is not repeated: a line with the token first would print the secret.
    if (!r)
      throw std::runtime_error(where +
                               ": the line does not start with a role (reader, "
                               "submitter or worker)");
    if (token.empty()) throw std::runtime_error(where + ": no token after the role");
    if (!extra.empty())
      throw std::runtime_error(where + ": more than a role and a token (tokens hold no spaces)");
    if (token.size() < kMinTokenBytes)
      throw std::runtime_error(where + ": the token is " + std::to_string(token.size()) +
                               " bytes, shorter than the minimum of " +
                               std::to_string(kMinTokenBytes));
    // What an HTTP/2 header value carries as it is: printable ASCII.
    for (const char c : token)
      if (static_cast<unsigned char>(c) < 0x21 || static_cast<unsigned char>(c) > 0x7E)
        throw std::runtime_error(where + ": the token holds a byte that is not printable ASCII");
    for (const Entry& e : table.entries_)
      if (e.token == token) throw std::runtime_error(where + ": a token given twice");
    table.entries_.push_back({*r, token});
  }
  if (table.entries_.empty()) throw std::runtime_error(source + ": no token in the file");
  return table;
}

TokenTable TokenTable::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read the token file " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

std::optional<Role> TokenTable::role_of(std::string_view token) const {
  std::optional<Role> found;
  for (const Entry& e : entries_)
    if (same(e.token, token)) found = e.role;
  return found;
}

std::optional<std::string_view> bearer_token(std::string_view authorization) {
  constexpr std::string_view kScheme = "bearer ";
  if (authorization.size() <= kScheme.size()) return std::nullopt;
  for (std::size_t i = 0; i < kScheme.size(); ++i) {
    const char c = authorization[i];
    const char lower = c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
    if (lower != kScheme[i]) return std::nullopt;
  }
  std::string_view token = authorization.substr(kScheme.size());
  while (!token.empty() && token.front() == ' ')
    token.remove_prefix(1);
  if (token.empty()) return std::nullopt;
  return token;
}

}  // namespace granular::access
