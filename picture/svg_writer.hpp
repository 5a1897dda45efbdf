// A tiny SVG (XML) writer for the pictures of frames and angular distributions.
//
// The pictures are written without any external library: an SVG file is a small XML document,
// and what it needs is well-formed nesting, escaping of text and attribute values, and numbers
// short enough that a picture of 10 000 grains stays a few megabytes. Names of elements and
// attributes are the caller's literals; they are still checked, so a typo fails loudly instead
// of producing a document no viewer opens.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace granular::svg {

// Text content and attribute values with the XML special characters replaced by entities
// (attributes also get quotes and the white-space characters that attribute normalisation
// would otherwise turn into spaces). Throws std::invalid_argument for a character XML 1.0 cannot
// carry (control characters other than tab, newline and carriage return) and for text that is
// not valid UTF-8, naming the byte and its offset.
std::string escape_text(std::string_view text);
std::string escape_attribute(std::string_view value);

// v rounded to at most `decimals` decimals (0 to 9), trailing zeros and a trailing point
// removed, and -0 written as 0: the short numbers that keep pictures small. Throws
// std::invalid_argument for a non-finite v (SVG has no NaN) or a bad decimals count.
std::string format_number(double v, int decimals);
void append_number(std::string& out, double v, int decimals);

// The path data ("d" attribute) of a polyline or polygon, numbers at a fixed precision.
class PathData {
 public:
  explicit PathData(int decimals) : decimals_(decimals) {}
  PathData& move_to(double x, double y);
  PathData& line_to(double x, double y);
  PathData& close();
  bool empty() const { return d_.empty(); }
  const std::string& str() const { return d_; }

 private:
  void point(char command, double x, double y);
  int decimals_;
  std::string d_;
};

// Writes one SVG document: the root <svg> element (xmlns, width, height and viewBox
// "0 0 width height", so one picture unit is one pixel) and the elements nested in it.
//
//   Writer w(400, 300);
//   w.open("circle").attr("cx", 10.5).attr("cy", 20).attr("r", 3).close();
//   std::string doc = w.finish();
//
// Attributes follow open(); text() and nested open() end the start tag. close() ends the
// innermost open element ("/>" when it has no content). Numbers are written with the writer's
// decimals (set_decimals changes it for what follows).
class Writer {
 public:
  Writer(double width, double height, int decimals = 2);

  Writer& open(std::string_view tag);
  Writer& attr(std::string_view name, std::string_view value);
  Writer& attr(std::string_view name, double value);
  Writer& text(std::string_view content);
  Writer& close();

  int decimals() const { return decimals_; }
  void set_decimals(int decimals);
  std::string number(double v) const { return format_number(v, decimals_); }

  // Closes every element still open, the root included, and hands over the document. The
  // writer is empty afterwards.
  std::string finish();

 private:
  void end_start_tag();
  struct Open {
    std::string tag;
    bool has_content = false;
  };
  std::string out_;
  std::vector<Open> stack_;
  bool start_tag_open_ = false;
  bool finished_ = false;  // the root element is closed
  int decimals_;
};

}  // namespace granular::svg
