#pragma once
// Test cases derived from the policy lists (core/type_list.hpp), as the std::tuple of types that
// doctest's TEST_CASE_TEMPLATE_APPLY takes, so that a suite "over every listed policy" follows
// the list: a policy added to the list is tested without editing the test's type list.
//
//   ListCases<Map, L1, L2, ...>   every entry of Map<T>::type (a TypeList) for every T of L1,
//                                 then of L2, ..., in list order, as one std::tuple
//   BothScalars<T>::type          TypeList<WithScalar<T, float>, WithScalar<T, double>>
//
// A Map whose primary template is left undefined makes a list entry without test cases a
// compile error that names the entry (test_camera_models.cpp, test_samplers.cpp).
#include <tuple>
#include <utility>

#include "mvp/core/type_list.hpp"

namespace mvp::test {

template <class T, class S>
struct WithScalar {
  using Type = T;
  using Scalar = S;
};

template <class T>
struct BothScalars {
  using type = TypeList<WithScalar<T, float>, WithScalar<T, double>>;
};

namespace detail {
template <class List>
struct AsTuple;
template <class... Ts>
struct AsTuple<TypeList<Ts...>> {
  using type = std::tuple<Ts...>;
};

template <template <class> class Map, class List>
struct FlatMap;
template <template <class> class Map, class... Ts>
struct FlatMap<Map, TypeList<Ts...>> {
  using type =
      decltype(std::tuple_cat(std::declval<typename AsTuple<typename Map<Ts>::type>::type>()...));
};
}  // namespace detail

template <template <class> class Map, class... Lists>
using ListCases =
    decltype(std::tuple_cat(std::declval<typename detail::FlatMap<Map, Lists>::type>()...));

}  // namespace mvp::test
