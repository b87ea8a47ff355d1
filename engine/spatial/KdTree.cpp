// KD-tree over cloud points: nanoflann (Blanco & Rai, 2014) with a zero-copy adaptor.
#include "engine/spatial/KdTree.h"

#include "engine/core/Error.h"
#include "engine/spatial/Parallel.h"

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace towerscan::engine {
namespace {

// Reads the caller's points in place.
template <typename Point>
struct PointsAdaptor {
  std::span<const Point> points;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return points.size(); }
  [[nodiscard]] typename Point::Scalar kdtree_get_pt(std::uint32_t i, std::size_t dim) const {
    return points[i][static_cast<Eigen::Index>(dim)];
  }
  template <typename Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

// Collects points with distance ≤ r (nanoflann's own set keeps only < r).
template <typename Dist, typename Out>
class WithinRadius {
 public:
  WithinRadius(Dist sq_radius, Out& out)
      : sq_radius_(sq_radius),
        worst_(std::nextafter(sq_radius, std::numeric_limits<Dist>::infinity())),
        out_(out) {}
  [[nodiscard]] std::size_t size() const { return out_.size(); }
  [[nodiscard]] bool full() const { return true; }
  [[nodiscard]] Dist worstDist() const { return worst_; }
  bool addPoint(Dist sq_distance, std::uint32_t index) {
    if (sq_distance <= sq_radius_) out_.emplace_back(index, sq_distance);
    return true;
  }

 private:
  Dist sq_radius_;
  Dist worst_;
  Out& out_;
};

// Counts points with distance ≤ r, stopping at `limit`.
template <typename Dist>
class CountWithin {
 public:
  CountWithin(Dist sq_radius, std::size_t limit)
      : sq_radius_(sq_radius),
        worst_(std::nextafter(sq_radius, std::numeric_limits<Dist>::infinity())),
        limit_(limit == 0 ? std::numeric_limits<std::size_t>::max() : limit) {}
  [[nodiscard]] std::size_t size() const { return count_; }
  [[nodiscard]] bool full() const { return true; }
  [[nodiscard]] Dist worstDist() const { return worst_; }
  bool addPoint(Dist sq_distance, std::uint32_t) {
    if (sq_distance <= sq_radius_) ++count_;
    return count_ < limit_;
  }

 private:
  Dist sq_radius_;
  Dist worst_;
  std::size_t limit_;
  std::size_t count_ = 0;
};

template <typename Point, int Dim>
struct TreeImpl {
  using Scalar = typename Point::Scalar;
  using Adaptor = PointsAdaptor<Point>;
  using Metric = nanoflann::L2_Simple_Adaptor<Scalar, Adaptor, Scalar, std::uint32_t>;
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<Metric, Adaptor, Dim, std::uint32_t>;

  Adaptor adaptor;
  Tree tree;

  TreeImpl(std::span<const Point> points, const KdTreeParams& params)
      : adaptor{points},
        tree(Dim, adaptor,
             nanoflann::KDTreeSingleIndexAdaptorParams(
                 static_cast<std::size_t>(std::max(1, params.leaf_size)))) {
    if (points.size() > std::numeric_limits<std::uint32_t>::max())
      throw Error("spatial", "more than 2^32 points in one KD-tree");
  }

  std::size_t knn(const Point& q, std::size_t k, std::uint32_t* idx, Scalar* d2,
                  Scalar bound = std::numeric_limits<Scalar>::max()) const {
    if (k == 0 || adaptor.points.empty()) return 0;
    nanoflann::KNNResultSet<Scalar, std::uint32_t, std::size_t> set(k);
    set.init(idx, d2);
    // The set's worst distance is its last slot: seeding it bounds the search.
    d2[k - 1] = bound;
    tree.findNeighbors(set, q.data(), nanoflann::SearchParams());
    return set.size();
  }

  /// The k nearest (all when there are fewer), nearest first, into Out's two vectors.
  template <typename Out>
  Out knnAll(const Point& q, std::size_t k) const {
    Out out;
    k = std::min(k, adaptor.points.size());
    out.indices.resize(k);
    out.sq_distances_mm2.resize(k);
    const std::size_t found = knn(q, k, out.indices.data(), out.sq_distances_mm2.data());
    out.indices.resize(found);
    out.sq_distances_mm2.resize(found);
    return out;
  }

  void radius(const Point& q, Scalar r, std::vector<std::pair<std::uint32_t, Scalar>>& found,
              bool sorted) const {
    found.clear();
    if (adaptor.points.empty() || !(r >= 0)) return;
    WithinRadius<Scalar, std::vector<std::pair<std::uint32_t, Scalar>>> set(r * r, found);
    tree.findNeighbors(set, q.data(), nanoflann::SearchParams());
    if (sorted) {
      std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) {
        return a.second < b.second || (a.second == b.second && a.first < b.first);
      });
    }
  }

  std::size_t count(const Point& q, Scalar r, std::size_t limit) const {
    if (adaptor.points.empty() || !(r >= 0)) return 0;
    CountWithin<Scalar> set(r * r, limit);
    tree.findNeighbors(set, q.data(), nanoflann::SearchParams());
    return set.size();
  }
};

template <typename Found, typename Out>
void unzip(const Found& found, Out& out) {
  out.indices.resize(found.size());
  out.sq_distances_mm2.resize(found.size());
  for (std::size_t i = 0; i < found.size(); ++i) {
    out.indices[i] = found[i].first;
    out.sq_distances_mm2[i] = found[i].second;
  }
}

}  // namespace

struct KdTree::Impl : TreeImpl<LocalPoint, 3> {
  using TreeImpl::TreeImpl;
};

KdTree::KdTree(std::span<const LocalPoint> points, const KdTreeParams& params)
    : impl_(std::make_unique<Impl>(points, params)) {}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

std::size_t KdTree::size() const {
  return impl_->adaptor.points.size();
}

std::size_t KdTree::knn(const LocalPoint& query, std::size_t k, std::uint32_t* indices,
                        float* sq_distances_mm2) const {
  return impl_->knn(query, k, indices, sq_distances_mm2);
}

std::size_t KdTree::knnWithin(const LocalPoint& query, std::size_t k, float max_radius_mm,
                              std::uint32_t* indices, float* sq_distances_mm2) const {
  if (!(max_radius_mm >= 0.f)) return 0;
  return impl_->knn(query, k, indices, sq_distances_mm2, max_radius_mm * max_radius_mm);
}

Neighbours KdTree::knn(const LocalPoint& query, std::size_t k) const {
  return impl_->knnAll<Neighbours>(query, k);
}

std::size_t KdTree::radius(const LocalPoint& query, float radius_mm, Neighbours& out,
                           bool sorted) const {
  thread_local std::vector<std::pair<std::uint32_t, float>> found;
  impl_->radius(query, radius_mm, found, sorted);
  unzip(found, out);
  return found.size();
}

Neighbours KdTree::radius(const LocalPoint& query, float radius_mm) const {
  Neighbours out;
  (void)radius(query, radius_mm, out, true);
  return out;
}

std::size_t KdTree::countWithin(const LocalPoint& query, float radius_mm, std::size_t limit) const {
  return impl_->count(query, radius_mm, limit);
}

struct KdTree2d::Impl : TreeImpl<Eigen::Vector2d, 2> {
  using TreeImpl::TreeImpl;
};

KdTree2d::KdTree2d(std::span<const Eigen::Vector2d> points, const KdTreeParams& params)
    : impl_(std::make_unique<Impl>(points, params)) {}
KdTree2d::~KdTree2d() = default;
KdTree2d::KdTree2d(KdTree2d&&) noexcept = default;
KdTree2d& KdTree2d::operator=(KdTree2d&&) noexcept = default;

std::size_t KdTree2d::size() const {
  return impl_->adaptor.points.size();
}

KdTree2d::Nearest KdTree2d::nearest(const Eigen::Vector2d& query) const {
  if (size() == 0) throw Error("spatial", "nearest-neighbour query on an empty 2-D tree");
  std::uint32_t index = 0;
  double sq = 0.0;
  (void)impl_->knn(query, 1, &index, &sq);
  return {index, std::sqrt(sq)};
}

Neighbours2d KdTree2d::knn(const Eigen::Vector2d& query, std::size_t k) const {
  return impl_->knnAll<Neighbours2d>(query, k);
}

Neighbours2d KdTree2d::radius(const Eigen::Vector2d& query, double radius_mm) const {
  std::vector<std::pair<std::uint32_t, double>> found;
  impl_->radius(query, radius_mm, found, true);
  Neighbours2d out;
  unzip(found, out);
  return out;
}

std::size_t KdTree2d::countWithin(const Eigen::Vector2d& query, double radius_mm,
                                  std::size_t limit) const {
  return impl_->count(query, radius_mm, limit);
}

std::vector<double> nearestDistances(const KdTree2d& tree, std::span<const Eigen::Vector2d> queries,
                                     int threads) {
  if (tree.size() == 0) throw Error("spatial", "nearest distances to an empty point set");
  std::vector<double> out(queries.size());
  const auto n = static_cast<std::ptrdiff_t>(queries.size());
#pragma omp parallel for num_threads(threadsFor(queries.size(), kParallelMinQueries, threads)) \
    schedule(static)
  for (std::ptrdiff_t i = 0; i < n; ++i) out[i] = tree.nearest(queries[i]).distance_mm;
  return out;
}

}  // namespace towerscan::engine
