#pragma once
// TypeList: a compile-time list of policy types, the one place where a policy family is
// enumerated (after COLMAP's single CAMERA_MODEL_CASES list and basalt's GenericCamera). Every
// run-time choice by name (the tool's --depth, calib.json's camera "model"), every help text and
// error message that lists the choices, every test that runs over all of them and every
// benchmark registration is derived from such a list, so that a new policy is one header plus
// one list entry. Each listed type has `static constexpr std::string_view name`.
//
//   for_each_type<List>(f)          calls f.template operator()<T>() for every T, in list order
//   type_names<List>()              std::array of the names, in list order
//   joined_names<List>(sep)         "a, b, c" (for help texts and error messages)
//   visit_by_name<List>(name, f)    calls f.template operator()<T>() for the T named `name`;
//                                   false if none is
//   List::apply<Template>           Template<Ts...> (e.g. std::variant, std::tuple)
#include <algorithm>
#include <array>
#include <cstddef>
#include <string>
#include <string_view>

namespace mvp {

template <class... Ts>
struct TypeList {
  static constexpr std::size_t size = sizeof...(Ts);
  template <template <class...> class Template>
  using apply = Template<Ts...>;
};

template <class List>
struct TypeListOps;

template <class... Ts>
struct TypeListOps<TypeList<Ts...>> {
  template <class F>
  static constexpr void for_each(F&& f) {
    (f.template operator()<Ts>(), ...);
  }
};

template <class List, class F>
constexpr void for_each_type(F&& f) {
  TypeListOps<List>::for_each(f);
}

template <class List>
constexpr auto type_names() {
  std::array<std::string_view, List::size> names{};
  std::size_t i = 0;
  for_each_type<List>([&]<class T>() { names[i++] = T::name; });
  return names;
}

template <class List>
std::string joined_names(std::string_view separator = ", ") {
  std::string out;
  for (const std::string_view name : type_names<List>()) {
    if (!out.empty()) out += separator;
    out += name;
  }
  return out;
}

template <class List, class F>
bool visit_by_name(std::string_view name, F&& f) {
  bool found = false;
  for_each_type<List>([&]<class T>() {
    if (!found && T::name == name) {
      found = true;
      f.template operator()<T>();
    }
  });
  return found;
}

namespace detail {

// A string literal of compile-time parts: JoinedName<a, b>::value is a std::string_view of a + b
// with static storage (for names built from other names, such as Foreground<Inner>::name).
template <const std::string_view&... Parts>
struct JoinedName {
  static constexpr std::size_t length = (Parts.size() + ... + 0);
  static constexpr auto chars = [] {
    std::array<char, length + 1> a{};
    std::size_t i = 0;
    ((std::copy_n(Parts.data(), Parts.size(), a.data() + i), i += Parts.size()), ...);
    return a;
  }();
  static constexpr std::string_view value{chars.data(), length};
};

}  // namespace detail
}  // namespace mvp
