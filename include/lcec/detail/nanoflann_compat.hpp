#pragma once
/// \file
/// The two nanoflann APIs lcec builds against (internal): 1.5 renamed the search options
/// (`SearchParams` -> `SearchParameters`, without the unused `checks` count) and the type of
/// a radius search's hits (`std::pair` -> `ResultItem`, both with `first` = index and
/// `second` = squared distance).

#include <nanoflann.hpp>

#include <cstdint>
#include <utility>
#include <vector>

namespace lcec::detail {

/// A 2-D k-d tree over a nanoflann dataset adaptor of float points, squared distances in double.
template <class Cloud>
using KdTree2f = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud, double>, Cloud, 2, std::uint32_t>;

#if NANOFLANN_VERSION >= 0x150
/// The hits of a radius search of a KdTree2f: (index, squared distance).
using RadiusHits = std::vector<nanoflann::ResultItem<std::uint32_t, double>>;
/// The options of a radius search that leaves its hits unsorted.
inline nanoflann::SearchParameters unsorted_radius_search() { return nanoflann::SearchParameters(0.0f, false); }
#else
using RadiusHits = std::vector<std::pair<std::uint32_t, double>>;
inline nanoflann::SearchParams unsorted_radius_search() { return nanoflann::SearchParams(32, 0.0f, false); }
#endif

}  // namespace lcec::detail
