#pragma once
// The names of an enum's values as one table, read both ways: nameOf(table, value) for what is
// written (events, logs, stored columns) and valueOf(table, text) for what is read back or parsed.
// A table replaces a `switch` name table; the completeness check a switch gets from -Wswitch is
//   static_assert(listsEveryEnumerator(kTable));
// beside the table, which fails to compile when an enumerator is added and not named. Header only,
// no dependencies, in analysis/ (the bottom target) so that every target can use it.

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>
#include <type_traits>

namespace sb {

template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

// Written in whatever order its users want the names listed (a parser's "one of ..." message).
template <class E, std::size_t N>
using EnumNames = std::array<EnumName<E>, N>;

// `fallback` only for a value that is none of the enumerators (a cast from a bad integer).
template <class E, std::size_t N>
constexpr std::string_view nameOf(const EnumNames<E, N>& names, E value, std::string_view fallback = "?") {
  for (const EnumName<E>& n : names) {
    if (n.value == value) return n.name;
  }
  return fallback;
}

template <class E, std::size_t N>
constexpr std::optional<E> valueOf(const EnumNames<E, N>& names, std::string_view name) {
  for (const EnumName<E>& n : names) {
    if (n.name == name) return n.value;
  }
  return std::nullopt;
}

namespace enum_names_detail {

// Whether V is one of its enum's enumerators. C++20 cannot ask; GCC and clang both spell a named
// enumerator in __PRETTY_FUNCTION__ by its name ("V = sb::acq::Device::Store") and any other value
// as a cast ("V = (sb::acq::Device)5"), which is what this reads.
template <auto V>
constexpr bool isEnumerator() {
  constexpr std::string_view spelled = __PRETTY_FUNCTION__;
  constexpr std::size_t at = spelled.find("V = ");
  static_assert(at != std::string_view::npos,
                "enum_names.h: this compiler spells template arguments otherwise");
  return spelled[at + 4] != '(';
}

}  // namespace enum_names_detail

// True when `names` names every enumerator of E exactly once, each by a distinct non-empty name.
// For enums numbered 0, 1, 2, ... (no explicit values), as all of the project's are: the table
// must hold exactly the values 0..N-1 and N must not be an enumerator.
template <class E, std::size_t N>
constexpr bool listsEveryEnumerator(const EnumNames<E, N>& names) {
  static_assert(std::is_enum_v<E> && !std::is_convertible_v<E, std::underlying_type_t<E>>,
                "listsEveryEnumerator: for enum classes");
  std::array<bool, N> seen{};
  for (std::size_t i = 0; i < N; ++i) {
    const auto v = static_cast<long long>(names[i].value);
    if (v < 0 || static_cast<std::size_t>(v) >= N || seen[static_cast<std::size_t>(v)]) return false;
    seen[static_cast<std::size_t>(v)] = true;
    if (names[i].name.empty()) return false;
    for (std::size_t j = 0; j < i; ++j) {
      if (names[j].name == names[i].name) return false;
    }
  }
  return !enum_names_detail::isEnumerator<static_cast<E>(N)>();
}

}  // namespace sb
