#pragma once
// Text from outside (a sweep's names, a worker's error, a path) for a
// terminal: every control character (C0, DEL, C1) written as an escape, so
// a name cannot move the cursor, clear the screen or fake a line of output
// (issue 26, item 8). One helper for every human-readable output; JSON, CSV
// and the store keep the text as it is.
#include <string>
#include <string_view>

namespace cafarm {

// "\n", "\t", "\r", "\\" and "\e" by name, any other control byte (and DEL) as
// "\xHH", a C1 control (U+0080..U+009F in UTF-8) as "\u00HH"; a backslash is
// doubled so that the escaped text says what it was. Everything else,
// multi-byte UTF-8 included, as it is.
std::string printable(std::string_view text);

}  // namespace cafarm
