// The CLI's output filter (client/safe_output.hpp): control characters of the data are shown
// as text, the program's own control sequences pass.
#include "client/safe_output.hpp"

#include <gtest/gtest.h>

#include <sstream>
#include <string>

namespace granular::client {
namespace {

std::string filtered(const std::string& text) {
  std::ostringstream out;
  {
    const ControlFreeStream safe(out);
    out << text;
  }
  return out.str();
}

TEST(SafeOutput, ControlCharactersOfTheDataAreShownAsText) {
  EXPECT_EQ(filtered("plain text, tab\tand newline\n"), "plain text, tab\tand newline\n");
  EXPECT_EQ(filtered("\x1b]0;title\x07"), "\\x1b]0;title\\x07");
  EXPECT_EQ(filtered("a\rb\bc\x7f"), "a\\x0db\\x08c\\x7f");
  EXPECT_EQ(filtered(std::string("nul\0end", 7)), "nul\\x00end");
  // C1 controls in UTF-8 (U+009B is a CSI), and the characters beside them kept.
  EXPECT_EQ(filtered("\xc2\x9b"
                     "31m"),
            "\\u009b31m");
  EXPECT_EQ(filtered("\xc2\xb1 \xce\xbd"), "\xc2\xb1 \xce\xbd");  // "± ν"
  EXPECT_EQ(filtered("ends in a lead byte \xc2"), "ends in a lead byte \xc2");
  EXPECT_EQ(filtered("lone \x9b"
                     "31m"),
            "lone \\x9b31m");  // not UTF-8, still a CSI
}

// Continuation bytes 0x80-0x9F belong to many characters (Δ is CE 94, σ CF 83, € E2 82 AC):
// the results table's header "Δσyy/P" once came out as "Î\x94Ï\x83yy/P".
TEST(SafeOutput, CharactersWithContinuationBytesInTheC1RangePassWhole) {
  EXPECT_EQ(filtered("Δσyy/P Δσxy/P"), "Δσyy/P Δσxy/P");
  EXPECT_EQ(filtered("€ 5, γ̇, 𝜈, é"), "€ 5, γ̇, 𝜈, é");
  // A continuation byte beyond its character's length is lone again.
  EXPECT_EQ(filtered("\xce\x94\x9b"), "\xce\x94\\x9b");
  // A lead byte cut short by ASCII: the ASCII is judged on its own.
  EXPECT_EQ(filtered("\xe2\x1b"), "\xe2\\x1b");
}

TEST(SafeOutput, ACharacterSplitAcrossWritesIsJudgedWhole) {
  std::ostringstream out;
  {
    const ControlFreeStream safe(out);
    out << "x\xc2" << std::flush << "\x9b"
        << "y\xc2"
        << "\xb1";
  }
  EXPECT_EQ(out.str(), "x\\u009by\xc2\xb1");
}

TEST(SafeOutput, TheProgramsOwnSequencesPass) {
  std::ostringstream out;
  {
    const ControlFreeStream safe(out);
    write_control(out, "\x1b[2K");
    out << "name \x1b[31m";
    write_control(out, "\x1b[J");
  }
  EXPECT_EQ(out.str(), "\x1b[2Kname \\x1b[31m\x1b[J");
  // Without a filter, write_control writes as it is.
  std::ostringstream plain;
  write_control(plain, "\x1b[1A\r");
  EXPECT_EQ(plain.str(), "\x1b[1A\r");
}

}  // namespace
}  // namespace granular::client
