// libFuzzer target: the list filter and the page token, as the server takes them from any
// client (db/filter.cpp). The first byte picks which; anything may be refused with
// std::invalid_argument; nothing may crash.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string_view>

#include "db/store_internal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
  constexpr std::string_view keys[] = {"state", "name"};
  try {
    if (data[0] & 1)
      (void)granular::db::detail::parse_filter(text, keys);
    else
      (void)granular::db::detail::decode_page_token(text, "runs", "st-0000000000000001", "");
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
