#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace relay::lower {

// `text` in double quotes for an ack reason or a log line: printable ASCII as is, every other
// byte as \xNN, at most `max_bytes` of it (then "..."). A row's text is anyone's input; this
// keeps reasons one line and readable whatever it holds.
std::string quoted(std::string_view text, std::size_t max_bytes = 64);

}  // namespace relay::lower
