#pragma once
// One HTML escaper for every page the program writes or serves (the report's index.html and the
// web server's pages), so that both make the same text safe the same way.

#include <string>
#include <string_view>

namespace sb::app {

// Text made safe for HTML content and attribute values (& < > " ').
std::string htmlEscape(std::string_view text);

}  // namespace sb::app
