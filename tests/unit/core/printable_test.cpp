// core/printable.hpp: the one escape of control characters for human output (issue 26, item 8).
#include <gtest/gtest.h>

#include <string>

#include "core/printable.hpp"

namespace cafarm {
namespace {

TEST(Printable, EscapesEveryControlCharacterAndKeepsTheRest) {
  EXPECT_EQ(printable("CAS-30-500"), "CAS-30-500");
  EXPECT_EQ(printable("c\x1b[2J"), "c\\e[2J");
  EXPECT_EQ(printable("a\nb\tc\rd"), "a\\nb\\tc\\rd");
  EXPECT_EQ(printable(std::string("x\0y", 3)), "x\\x00y");
  EXPECT_EQ(printable("bell\x07 del\x7f"), "bell\\x07 del\\x7f");
  EXPECT_EQ(printable("csi\xc2\x9b" "31m"), "csi\\u009b31m");  // U+009B, a C1 control
  EXPECT_EQ(printable("back\\slash"), "back\\\\slash");          // so the escaped text says what it was
  // Printable UTF-8 stays as it is, including U+00A0..U+00FF (lead byte 0xc2/0xc3 too).
  EXPECT_EQ(printable("caf\xc3\xa9 \xe2\x86\x92 \xc2\xa0"), "caf\xc3\xa9 \xe2\x86\x92 \xc2\xa0");
  // A lone 0xc2 at the end, or before a byte that is no C1 control, is kept.
  EXPECT_EQ(printable("end\xc2"), "end\xc2");
}

}  // namespace
}  // namespace cafarm
