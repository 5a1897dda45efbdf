#include "client/safe_output.hpp"

#include <cstdio>

namespace granular::client {

namespace {

constexpr char kHex[] = "0123456789abcdef";

}  // namespace

ControlFreeBuf::~ControlFreeBuf() {
  flush_pending();
}

void ControlFreeBuf::write_raw(std::string_view sequence) {
  flush_pending();
  destination_->sputn(sequence.data(), static_cast<std::streamsize>(sequence.size()));
}

void ControlFreeBuf::flush_pending() {
  if (!pending_c2_) return;
  pending_c2_ = false;
  destination_->sputc(static_cast<char>(0xC2));
}

void ControlFreeBuf::put(unsigned char c) {
  if (pending_c2_) {
    pending_c2_ = false;
    if (c >= 0x80 && c <= 0x9F) {  // U+0080-U+009F: a C1 control (0x9B is a CSI)
      const char text[] = {'\\', 'u', '0', '0', kHex[c >> 4], kHex[c & 15]};
      destination_->sputn(text, sizeof text);
      return;
    }
    destination_->sputc(static_cast<char>(0xC2));
    if (c >= 0xA0 && c <= 0xBF) {  // U+00A0-U+00BF: the character's second byte
      destination_->sputc(static_cast<char>(c));
      return;
    }
  }
  // A continuation byte of a character begun (0x80-0x9F among them: the second byte of Δ, σ,
  // €...) is part of that character, not a C1 control.
  if (continuation_ > 0 && c >= 0x80 && c <= 0xBF) {
    --continuation_;
    destination_->sputc(static_cast<char>(c));
    return;
  }
  continuation_ = 0;
  if (c == 0xC2) {
    pending_c2_ = true;
    return;
  }
  if (c >= 0xC3 && c <= 0xF4) continuation_ = c <= 0xDF ? 1 : c <= 0xEF ? 2 : 3;
  // C0 but tab and newline, DEL, and a lone byte of the C1 range (not UTF-8, but a terminal
  // in 8-bit mode reads 0x9B as a control sequence).
  if ((c < 0x20 && c != '\n' && c != '\t') || c == 0x7F || (c >= 0x80 && c <= 0x9F)) {
    const char text[] = {'\\', 'x', kHex[c >> 4], kHex[c & 15]};
    destination_->sputn(text, sizeof text);
    return;
  }
  destination_->sputc(static_cast<char>(c));
}

ControlFreeBuf::int_type ControlFreeBuf::overflow(int_type c) {
  if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
  put(static_cast<unsigned char>(traits_type::to_char_type(c)));
  return c;
}

std::streamsize ControlFreeBuf::xsputn(const char* s, std::streamsize n) {
  for (std::streamsize i = 0; i < n; ++i)
    put(static_cast<unsigned char>(s[i]));
  return n;
}

int ControlFreeBuf::sync() {
  // A held 0xC2 stays held: the rest of its character may be in the next write.
  return destination_->pubsync();
}

void write_control(std::ostream& out, std::string_view sequence) {
  if (auto* filter = dynamic_cast<ControlFreeBuf*>(out.rdbuf())) {
    filter->write_raw(sequence);
  } else {
    out.write(sequence.data(), static_cast<std::streamsize>(sequence.size()));
  }
}

ControlFreeStream::ControlFreeStream(std::ostream& stream)
    : stream_(stream), original_(stream.rdbuf()), filter_(original_) {
  stream_.rdbuf(&filter_);
}

ControlFreeStream::~ControlFreeStream() {
  stream_.flush();
  stream_.rdbuf(original_);
}

}  // namespace granular::client
