// Who may call what: the roles of the service and the table of bearer tokens that grant them.
//
// A token file holds one token per line, "ROLE TOKEN" (blank lines and lines starting with '#'
// are skipped): `reader` may read studies, runs, results, series, frames, pictures and archives;
// `submitter` may also submit and cancel studies; `worker` may take part in running them
// (WorkerService: claim, report, upload, complete, fail; and download archives). A client sends
// its token as "authorization: Bearer TOKEN" (channel.hpp does it for the programs here).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace granular::access {

enum class Role { Reader, Submitter, Worker };

const char* role_name(Role role);
// "reader", "submitter", "worker"; nullopt for anything else.
std::optional<Role> role_from_name(std::string_view name);
// Whether a token of role `held` may make a call that needs `needed` (a submitter reads too).
bool allows(Role held, Role needed);

// Shortest token accepted: shorter ones are guessable, so a file holding one is refused.
inline constexpr std::size_t kMinTokenBytes = 16;

class TokenTable {
 public:
  TokenTable() = default;

  // Reads a token file. Throws std::runtime_error naming the file and line for an unreadable
  // file, an unknown role, a token shorter than kMinTokenBytes or with spaces or control
  // characters, a token given twice, or a file with no token at all.
  static TokenTable load(const std::string& path);
  // The same from text (`source` names it in errors).
  static TokenTable parse(std::string_view text, const std::string& source);

  bool empty() const { return entries_.empty(); }
  std::size_t size() const { return entries_.size(); }
  // The role of `token`, nullopt when it is not in the table. Every entry is compared in time
  // independent of where the texts differ, so the answer's timing does not leak a token.
  std::optional<Role> role_of(std::string_view token) const;

 private:
  struct Entry {
    Role role;
    std::string token;
  };
  std::vector<Entry> entries_;
};

// The token from "Bearer TOKEN" (the scheme's case ignored, as RFC 7235 says), nullopt when the
// value has another form.
std::optional<std::string_view> bearer_token(std::string_view authorization);

}  // namespace granular::access
