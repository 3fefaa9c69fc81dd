#pragma once
// The one place the project includes Asio. Boost 1.74's awaitable.hpp uses std::exchange without
// including <utility>, which breaks under C++20 unless <utility> is already in; every file that
// needs Asio includes this header instead of <boost/asio.hpp>.

#include <boost/asio.hpp>
#include <utility>
