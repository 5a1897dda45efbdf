// Output that cannot carry terminal control sequences in the data it prints.
//
// Study names, descriptions, run errors and server messages come from other people: printed
// raw, "\x1b]0;...\x07" retitles the terminal, "\x1b[2J" clears it, and worse. Everything the
// CLI prints goes through a ControlFreeBuf, which writes a control character of the data
// (C0 but tab and newline, DEL, and the C1 range U+0080-U+009F in UTF-8) as visible text:
// "\x1b", "\u009b". The CLI's own control sequences (the live table of `watch`) go through
// write_control, which passes them unchanged.
#pragma once

#include <ostream>
#include <streambuf>
#include <string_view>

namespace granular::client {

class ControlFreeBuf final : public std::streambuf {
 public:
  explicit ControlFreeBuf(std::streambuf* destination) : destination_(destination) {}
  ~ControlFreeBuf() override;

  // Writes `sequence` unchanged (the program's own control sequences).
  void write_raw(std::string_view sequence);

 protected:
  int_type overflow(int_type c) override;
  std::streamsize xsputn(const char* s, std::streamsize n) override;
  int sync() override;

 private:
  void put(unsigned char c);
  void flush_pending();

  std::streambuf* destination_;
  bool pending_c2_ = false;  // a 0xC2 lead byte, held until the next byte says if it is C1
  int continuation_ = 0;     // continuation bytes still due to the UTF-8 character begun
};

// Writes the program's own control sequence to `out`: unchanged through a ControlFreeBuf, and
// as it is to any other stream (a test's string stream).
void write_control(std::ostream& out, std::string_view sequence);

// Puts a ControlFreeBuf between `stream` and its buffer for the lifetime of this object.
class ControlFreeStream {
 public:
  explicit ControlFreeStream(std::ostream& stream);
  ~ControlFreeStream();
  ControlFreeStream(const ControlFreeStream&) = delete;
  ControlFreeStream& operator=(const ControlFreeStream&) = delete;

 private:
  std::ostream& stream_;
  std::streambuf* original_;
  ControlFreeBuf filter_;
};

}  // namespace granular::client
