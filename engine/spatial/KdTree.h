#pragma once
/// KD-trees over 3-D cloud points and 2-D plan points (nanoflann inside, not exposed).

#include "engine/core/Cloud.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace towerscan::engine {

/// Neighbours of one query, nearest first.
struct Neighbours {
  std::vector<std::uint32_t> indices;   ///< into the points the tree was built on
  std::vector<float> sq_distances_mm2;  ///< squared distances, same order
};

struct KdTreeParams {
  /// Points per leaf; 10–20 balances build time against query time.
  int leaf_size = 16;
};

/// 3-D KD-tree over float points in a cloud's local frame (queries are local points too,
/// see Cloud::local). The tree reads the points in place: they must outlive it and stay
/// unchanged. Built once; const queries are safe to call concurrently from many threads.
class KdTree {
 public:
  explicit KdTree(std::span<const LocalPoint> points, const KdTreeParams& params = {});
  explicit KdTree(const Cloud& cloud, const KdTreeParams& params = {})
      : KdTree(std::span<const LocalPoint>(cloud.points), params) {}
  ~KdTree();
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  [[nodiscard]] std::size_t size() const;

  /// The k nearest points (fewer if the tree is smaller), written into caller buffers of
  /// at least k entries; returns how many were found. No allocation: the hot-loop form.
  [[nodiscard]] std::size_t knn(const LocalPoint& query, std::size_t k, std::uint32_t* indices,
                                float* sq_distances_mm2) const;
  /// The k nearest points, nearest first.
  [[nodiscard]] Neighbours knn(const LocalPoint& query, std::size_t k) const;
  /// The k nearest points closer than max_radius_mm (fewer if fewer are), into caller
  /// buffers of at least k entries: the bound prunes the search like a radius query.
  [[nodiscard]] std::size_t knnWithin(const LocalPoint& query, std::size_t k, float max_radius_mm,
                                      std::uint32_t* indices, float* sq_distances_mm2) const;

  /// Every point with distance ≤ radius_mm, nearest first when `sorted`. Reuses `out`'s
  /// storage, so a loop that keeps one Neighbours per thread does not allocate.
  [[nodiscard]] std::size_t radius(const LocalPoint& query, float radius_mm, Neighbours& out,
                                   bool sorted = true) const;
  /// Every point with distance ≤ radius_mm, nearest first.
  [[nodiscard]] Neighbours radius(const LocalPoint& query, float radius_mm) const;
  /// How many points lie within radius_mm, stopping once `limit` are found (0: no limit).
  [[nodiscard]] std::size_t countWithin(const LocalPoint& query, float radius_mm,
                                        std::size_t limit = 0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Neighbours of one 2-D query, nearest first (double: plan coordinates are double).
struct Neighbours2d {
  std::vector<std::uint32_t> indices;
  std::vector<double> sq_distances_mm2;
};

/// 2-D KD-tree over plan points (a face's frame). Same contract as KdTree: the points
/// must outlive the tree; const queries are safe to call concurrently from many threads.
class KdTree2d {
 public:
  explicit KdTree2d(std::span<const Eigen::Vector2d> points, const KdTreeParams& params = {});
  ~KdTree2d();
  KdTree2d(KdTree2d&&) noexcept;
  KdTree2d& operator=(KdTree2d&&) noexcept;
  KdTree2d(const KdTree2d&) = delete;
  KdTree2d& operator=(const KdTree2d&) = delete;

  [[nodiscard]] std::size_t size() const;

  /// The nearest point's index and distance (not squared), mm. Throws Error("spatial")
  /// on an empty tree.
  struct Nearest {
    std::uint32_t index = 0;
    double distance_mm = 0.0;
  };
  [[nodiscard]] Nearest nearest(const Eigen::Vector2d& query) const;
  /// The k nearest points, nearest first.
  [[nodiscard]] Neighbours2d knn(const Eigen::Vector2d& query, std::size_t k) const;
  /// Every point with distance ≤ radius_mm, nearest first.
  [[nodiscard]] Neighbours2d radius(const Eigen::Vector2d& query, double radius_mm) const;
  /// How many points lie within radius_mm, stopping once `limit` are found (0: no limit).
  [[nodiscard]] std::size_t countWithin(const Eigen::Vector2d& query, double radius_mm,
                                        std::size_t limit = 0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// For each query point, the distance to the nearest point of `tree`, mm (for metrics
/// such as Hausdorff distances and completeness). Parallel over `threads`.
[[nodiscard]] std::vector<double> nearestDistances(const KdTree2d& tree,
                                                   std::span<const Eigen::Vector2d> queries,
                                                   int threads = 1);

}  // namespace towerscan::engine
