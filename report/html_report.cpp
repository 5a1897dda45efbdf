#include "report/html_report.hpp"

#include "picture/svg_writer.hpp"

namespace granular::report {

namespace {

std::string esc(const std::string& text) {
  return svg::escape_text(text);
}
std::string attr(const std::string& value) {
  return svg::escape_attribute(value);
}

// The SVG document without anything before its root element, to be placed inline.
std::string inline_svg(const std::string& doc) {
  const std::size_t at = doc.find("<svg");
  return at == std::string::npos ? doc : doc.substr(at);
}

}  // namespace

std::string report_html(const ReportContext& context, const std::vector<Figure>& figures) {
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
       esc(context.title) + "</title>\n";
  h += "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;"
       "color:#222}table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid "
       "#ccc;padding:0.25em 0.6em;text-align:left;vertical-align:top}.reproduced,.agrees{color:"
       "#1e7b34}.contrary,.differs{color:#b03a2e}.not-resolved{color:#8a6d00}"
       "figure{margin:1.5em 0;overflow-x:auto}table.data td{white-space:nowrap;font-size:0.85em}"
       "</style>\n</head>\n<body>\n";
  h += "<h1>" + esc(context.title) + "</h1>\n";
  if (!context.generated.empty()) h += "<p>Generated " + esc(context.generated) + ".</p>\n";
  h += "<h2>Studies</h2>\n<ul>\n";
  for (const std::string& s : context.studies)
    h += "<li>" + esc(s) + "</li>\n";
  h += "</ul>\n<h2>Settings</h2>\n<ul>\n";
  for (const std::string& s : context.settings)
    h += "<li>" + esc(s) + "</li>\n";
  h += "</ul>\n";
  // The verdicts first, all figures together.
  h += "<h2>Trends of the paper</h2>\n<table class=\"trends\">\n"
       "<tr><th>figure</th><th>the paper</th><th>these runs</th><th>why</th></tr>\n";
  for (const Figure& f : figures)
    for (const TrendCheck& t : f.trends) {
      std::string cls = to_string(t.verdict);
      for (char& c : cls)
        if (c == ' ') c = '-';
      h += "<tr><td>" + esc(f.id) + "</td><td>" + esc(t.claim) + "</td><td class=\"" + cls + "\">" +
           esc(to_string(t.verdict)) + "</td><td>" + esc(t.detail) + "</td></tr>\n";
    }
  h += "</table>\n";
  std::string section;
  for (const Figure& f : figures) {
    if (!f.section.empty() && f.section != section) {
      section = f.section;
      h += "<h2>" + esc(section) + "</h2>\n";
    }
    h += "<figure id=\"" + attr(f.id) + "\">\n";
    if (!f.svg.empty()) h += inline_svg(f.svg) + "\n";
    if (!f.table_header.empty() || !f.table_rows.empty()) {
      h += "<table class=\"data\">\n";
      if (!f.table_header.empty()) {
        h += "<tr>";
        for (const std::string& c : f.table_header)
          h += "<th>" + esc(c) + "</th>";
        h += "</tr>\n";
      }
      for (const auto& row : f.table_rows) {
        h += "<tr>";
        for (const std::string& c : row)
          h += "<td>" + esc(c) + "</td>";
        h += "</tr>\n";
      }
      h += "</table>\n";
    }
    h += "<figcaption>" + esc(f.title) + ".";
    if (!f.note.empty()) h += " " + esc(f.note);
    if (!f.error_kind.empty()) h += " " + esc(f.error_kind) + ".";
    if (!f.references.empty()) h += " Diamonds: the paper's stated values.";
    if (!f.csv.empty())
      h += " Data: <a href=\"" + attr(f.id + ".csv") + "\">" + esc(f.id) + ".csv</a>.";
    h += "</figcaption>\n</figure>\n";
  }
  h += "</body>\n</html>\n";
  return h;
}

}  // namespace granular::report
