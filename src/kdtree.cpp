#include "spraypath/kdtree.hpp"

#include <nanoflann.hpp>

namespace spraypath {

namespace {
struct Adaptor {
  const std::vector<Eigen::Vector3f>* pts;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return pts->size(); }
  [[nodiscard]] float kdtree_get_pt(std::size_t i, std::size_t d) const { return (*pts)[i][static_cast<Eigen::Index>(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, 3, std::uint32_t>;
}  // namespace

struct KdTree::Impl {
  explicit Impl(const std::vector<Eigen::Vector3f>& p) : adaptor{&p}, tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {
    tree.buildIndex();
  }
  Adaptor adaptor;
  Tree tree;
};

KdTree::KdTree(const std::vector<Eigen::Vector3f>& points) : impl_(std::make_unique<Impl>(points)) {}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

std::size_t KdTree::knn(const Eigen::Vector3f& query, std::size_t k, std::uint32_t* indices,
                        float* squared_distances) const {
  if (k == 0 || impl_->adaptor.pts->empty()) return 0;
  return impl_->tree.knnSearch(query.data(), k, indices, squared_distances);
}

std::size_t KdTree::radius(const Eigen::Vector3f& query, float r, std::vector<std::pair<std::uint32_t, float>>& out,
                           bool sorted) const {
  out.clear();
  if (impl_->adaptor.pts->empty()) return 0;
  nanoflann::SearchParams params;
  params.sorted = sorted;
  return impl_->tree.radiusSearch(query.data(), r * r, out, params);
}

std::size_t KdTree::size() const noexcept { return impl_->adaptor.pts->size(); }
const std::vector<Eigen::Vector3f>& KdTree::points() const noexcept { return *impl_->adaptor.pts; }

}  // namespace spraypath
