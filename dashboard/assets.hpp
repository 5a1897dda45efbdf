// The dashboard's web page (web/: HTML, CSS, JavaScript), compiled into the program by
// embed_assets.cmake, so it serves with no files beside it and needs no network.
#pragma once

#include <string_view>

namespace granular::dashboard {

struct Asset {
  std::string_view name;          // "app.js"
  std::string_view content_type;  // "text/javascript; charset=utf-8"
  std::string_view body;
};

// The asset of that file name, nullptr when there is none.
const Asset* find_asset(std::string_view name);

}  // namespace granular::dashboard
