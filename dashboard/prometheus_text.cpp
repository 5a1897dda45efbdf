#include "dashboard/prometheus_text.hpp"

#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace granular::dashboard {

namespace {

bool prom_name_char(char c, bool first) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c == ':' ||
         (!first && c >= '0' && c <= '9');
}

}  // namespace

double PromText::value(const std::string& name,
                       const std::map<std::string, std::string>& labels) const {
  const PromSample* found = nullptr;
  for (const PromSample& s : samples) {
    if (s.name != name) continue;
    bool all = true;
    for (const auto& [k, v] : labels) {
      const auto it = s.labels.find(k);
      all = all && it != s.labels.end() && it->second == v;
    }
    if (!all) continue;
    if (found) throw std::runtime_error("several samples of " + name + " match");
    found = &s;
  }
  if (!found) throw std::runtime_error("no sample of " + name + " matches");
  return found->value;
}

PromText parse_prometheus_text(const std::string& text) {
  PromText out;
  std::map<std::string, bool> helped;
  std::set<std::pair<std::string, std::map<std::string, std::string>>> seen;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  const auto fail = [&](const std::string& why) {
    throw std::runtime_error("line " + std::to_string(number) + " \"" + line + "\": " + why);
  };
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    if (line.rfind("# HELP ", 0) == 0) {
      const std::size_t space = line.find(' ', 7);
      const std::string family = line.substr(7, space - 7);
      helped[family] = true;
      out.help[family] = space == std::string::npos ? "" : line.substr(space + 1);
      continue;
    }
    if (line.rfind("# TYPE ", 0) == 0) {
      std::istringstream f(line.substr(7));
      std::string family, type;
      f >> family >> type;
      if (type != "counter" && type != "gauge" && type != "histogram") fail("unknown type");
      if (!helped[family]) fail("TYPE before HELP");
      out.types[family] = type;
      continue;
    }
    if (line[0] == '#') continue;
    PromSample s;
    std::size_t i = 0;
    while (i < line.size() && prom_name_char(line[i], i == 0))
      s.name += line[i++];
    if (s.name.empty()) fail("no metric name");
    if (i < line.size() && line[i] == '{') {
      ++i;
      while (i < line.size() && line[i] != '}') {
        std::string key, value;
        while (i < line.size() && prom_name_char(line[i], key.empty()))
          key += line[i++];
        if (key.empty() || i + 1 >= line.size() || line[i] != '=' || line[i + 1] != '"')
          fail("bad label");
        i += 2;
        while (i < line.size() && line[i] != '"') {
          if (line[i] == '\\') {
            if (++i >= line.size()) fail("escape at the end");
            value += line[i] == 'n' ? '\n' : line[i];
          } else {
            value += line[i];
          }
          ++i;
        }
        if (i >= line.size()) fail("unterminated label value");
        ++i;  // the closing quote
        s.labels[key] = value;
        if (i < line.size() && line[i] == ',') ++i;
      }
      if (i >= line.size()) fail("unterminated labels");
      ++i;
    }
    if (i >= line.size() || line[i] != ' ') fail("no space before the value");
    const std::string v = line.substr(i + 1);
    if (v == "+Inf")
      s.value = INFINITY;
    else {
      char* end = nullptr;
      s.value = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0') fail("value is not a number");
    }
    // The family: the name, or for a histogram the name less _bucket/_sum/_count.
    std::string family = s.name;
    for (const char* suffix : {"_bucket", "_sum", "_count"}) {
      const std::string suf = suffix;
      if (family.size() > suf.size() &&
          family.compare(family.size() - suf.size(), suf.size(), suf) == 0 &&
          out.types.count(family.substr(0, family.size() - suf.size())) &&
          out.types[family.substr(0, family.size() - suf.size())] == "histogram")
        family = family.substr(0, family.size() - suf.size());
    }
    if (!out.types.count(family)) fail("a sample of a family without # TYPE");
    if (!seen.insert({s.name, s.labels}).second) fail("a sample given twice");
    out.samples.push_back(std::move(s));
  }
  // A histogram's +Inf bucket counts every observation: it is its _count.
  for (const auto& [family, type] : out.types) {
    if (type != "histogram") continue;
    for (const PromSample& count : out.samples) {
      if (count.name != family + "_count") continue;
      bool found = false;
      for (const PromSample& b : out.samples) {
        if (b.name != family + "_bucket" || b.labels.count("le") == 0 ||
            b.labels.at("le") != "+Inf")
          continue;
        auto labels = b.labels;
        labels.erase("le");
        if (labels != count.labels) continue;
        found = true;
        if (b.value != count.value)
          throw std::runtime_error(family + ": the +Inf bucket is not the _count");
      }
      if (!found) throw std::runtime_error(family + ": a _count without its +Inf bucket");
    }
  }
  return out;
}

}  // namespace granular::dashboard
