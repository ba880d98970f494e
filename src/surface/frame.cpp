#include "spraypath/frame.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "spraypath/error.hpp"

namespace spraypath {

void FrameOptions::validate() const {
  if (!std::isfinite(angle_deg)) throw Error(ErrorKind::usage, "pass direction angle must be a finite number of degrees");
}

FrameResult alignCloud(const PointCloud& cloud, const FrameOptions& o) {
  o.validate();
  const std::size_t n = cloud.size();
  if (n < 3) throw Error(ErrorKind::bad_input, fmt::format("pose adjustment needs at least 3 points, got {}", n));
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : cloud.points) mean += p.cast<double>();
  mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : cloud.points) {
    const Eigen::Vector3d d = p.cast<double>() - mean;
    cov.noalias() += d * d.transpose();
  }
  cov /= static_cast<double>(n);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  const Eigen::Vector3d& ev = es.eigenvalues();  // ascending
  if (!(ev(1) > 1e-9 * std::max(ev(2), 1e-30)))
    throw Error(ErrorKind::bad_input, "the points are collinear or coincident: no surface to plan on");
  FrameResult r;
  PartFrame& f = r.frame;
  f.centroid = mean;
  f.eigenvalues = Eigen::Vector3d(ev(2), ev(1), ev(0));
  Eigen::Vector3d e3 = es.eigenvectors().col(0);
  if (e3.z() < 0 || (e3.z() == 0 && e3.x() < 0)) e3 = -e3;
  if (o.facing) {
    if (e3.dot(*o.facing) < 0) e3 = -e3;
  } else if (cloud.sensor_origin && !boundingBox(cloud.points).contains(cloud.sensor_origin->cast<float>())) {
    if (e3.dot(*cloud.sensor_origin - mean) < 0) e3 = -e3;
    f.facing_sensor = true;
  }
  Eigen::Vector3d major = es.eigenvectors().col(2);
  f.in_plane_ambiguous = ev(1) > 0.98 * ev(2);
  if (f.in_plane_ambiguous) {
    // Nearly isotropic in plane: the eigenvector is unstable, take base x projected on the plane.
    Eigen::Vector3d x = Eigen::Vector3d::UnitX() - e3 * e3.x();
    if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - e3 * e3.y();
    major = x.normalized();
  }
  auto fixSign = [](Eigen::Vector3d v) {
    const double key = std::abs(v.x()) > 1e-9 ? v.x() : v.y();
    return key < 0 ? Eigen::Vector3d(-v) : v;
  };
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX(), e2 = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d along = o.along ? Eigen::Vector3d(*o.along - e3 * e3.dot(*o.along)) : Eigen::Vector3d::Zero();
  if (along.norm() > 1e-6) {
    e2 = along.normalized();
    e1 = e2.cross(e3);
    f.in_plane_ambiguous = false;  // the passes' direction is given, not the eigenvector's
  } else
    switch (o.direction) {
      case PassDirection::paper:
        e1 = fixSign(major);
        e2 = e3.cross(e1);
        break;
      case PassDirection::longest:
        e2 = fixSign(major);
        e1 = e2.cross(e3);
        break;
      case PassDirection::angle: {
        const double a = o.angle_deg * std::numbers::pi / 180;
        Eigen::Vector3d t(std::cos(a), std::sin(a), 0);
        t -= e3 * e3.dot(t);
        if (t.norm() < 1e-6)
          throw Error(ErrorKind::usage, fmt::format("pass direction {}° is perpendicular to the part's surface", o.angle_deg));
        e2 = t.normalized();
        e1 = e2.cross(e3);
        break;
      }
    }
  f.axes.col(0) = e1.normalized();
  f.axes.col(1) = e3.cross(f.axes.col(0)).normalized();
  f.axes.col(2) = e3;
  r.aligned.resize(n);
  const Eigen::Matrix3d Rt = f.axes.transpose();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) r.aligned[i] = (Rt * (cloud.points[i].cast<double>() - mean)).cast<float>();
  r.aligned_box = boundingBox(r.aligned);
  return r;
}

}  // namespace spraypath
