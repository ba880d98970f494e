#include "spraypath/spline.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>

#include "spraypath/error.hpp"

namespace spraypath {

void SplineOptions::validate() const {
  if (!(knot_spacing_mm > 0) || !std::isfinite(knot_spacing_mm))
    throw Error(ErrorKind::usage, fmt::format("knot spacing must be > 0 mm, got {}", knot_spacing_mm));
  if (!(step_mm > 0) || !std::isfinite(step_mm))
    throw Error(ErrorKind::usage, fmt::format("resampling step must be > 0 mm, got {}", step_mm));
}

namespace {

// Clamped uniform cubic knot vector over [0, L] with m spans.
struct Basis {
  std::vector<double> knots;
  int m = 1;
  double L = 1;
  Basis(int spans, double length) : m(spans), L(length) {
    for (int i = 0; i < 4; ++i) knots.push_back(0);
    for (int i = 1; i < m; ++i) knots.push_back(L * i / m);
    for (int i = 0; i < 4; ++i) knots.push_back(L);
  }
  [[nodiscard]] int controls() const { return m + 3; }
  // Span index s (control points s−3..s are non-zero) and the four basis values at u.
  int eval(double u, std::array<double, 4>& N) const {
    u = std::clamp(u, 0.0, L);
    int span = std::min(m - 1, static_cast<int>(u / L * m)) + 3;
    while (span > 3 && u < knots[static_cast<std::size_t>(span)]) --span;
    while (span < m + 2 && u >= knots[static_cast<std::size_t>(span) + 1]) ++span;
    const auto at = [](int k) { return static_cast<std::size_t>(k); };
    std::array<double, 4> left{}, right{};
    N[0] = 1;
    for (int j = 1; j <= 3; ++j) {
      left[at(j)] = u - knots[at(span + 1 - j)];
      right[at(j)] = knots[at(span + j)] - u;
      double saved = 0;
      for (int r = 0; r < j; ++r) {
        const double den = right[at(r + 1)] + left[at(j - r)];
        const double tmp = den > 0 ? N[at(r)] / den : 0;
        N[at(r)] = saved + right[at(r + 1)] * tmp;
        saved = left[at(j - r)] * tmp;
      }
      N[at(j)] = saved;
    }
    return span;
  }
};

// Resamples a dense polyline at equal arc-length steps, both ends included.
ResampledCurve resamplePolyline(const std::vector<Eigen::Vector3d>& dense, double step) {
  ResampledCurve c;
  std::vector<double> cum(dense.size(), 0.0);
  for (std::size_t i = 1; i < dense.size(); ++i) cum[i] = cum[i - 1] + (dense[i] - dense[i - 1]).norm();
  c.length_mm = cum.back();
  if (c.length_mm < 1e-6) return c;
  const auto n = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(c.length_mm / step)));
  std::size_t seg = 1;
  for (std::size_t k = 0; k <= n; ++k) {
    const double target = c.length_mm * static_cast<double>(k) / static_cast<double>(n);
    while (seg + 1 < dense.size() && cum[seg] < target) ++seg;
    const double len = cum[seg] - cum[seg - 1];
    const double f = len > 0 ? std::clamp((target - cum[seg - 1]) / len, 0.0, 1.0) : 0.0;
    c.points.push_back(dense[seg - 1] + f * (dense[seg] - dense[seg - 1]));
    c.tangents.push_back((dense[seg] - dense[seg - 1]).normalized());
  }
  // Tangents from the resampled neighbours (central differences) are smoother than chord directions.
  for (std::size_t k = 0; k < c.points.size(); ++k) {
    const std::size_t a = k > 0 ? k - 1 : 0, b = std::min(k + 1, c.points.size() - 1);
    const Eigen::Vector3d t = c.points[b] - c.points[a];
    if (t.norm() > 1e-12) c.tangents[k] = t.normalized();
  }
  return c;
}

}  // namespace

ResampledCurve fitAndResample(const std::vector<Eigen::Vector3d>& pts, const SplineOptions& o) {
  o.validate();
  if (pts.size() < 2) return {};
  std::vector<double> u(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) u[i] = u[i - 1] + (pts[i] - pts[i - 1]).norm();
  const double L = u.back();
  if (L < 1e-6) return {};
  std::size_t distinct = 1;
  for (std::size_t i = 1; i < pts.size(); ++i) distinct += (u[i] - u[i - 1]) > 1e-9;
  if (distinct < 4) return resamplePolyline(pts, o.step_mm);
  const int spans =
      std::clamp(static_cast<int>(std::lround(L / o.knot_spacing_mm)), 1, std::max(1, static_cast<int>(distinct) - 3));
  const Basis B(spans, L);
  const int n = B.controls();
  Eigen::MatrixXd AtA = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd AtP = Eigen::MatrixXd::Zero(n, 3);
  std::array<double, 4> N{};
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const int s = B.eval(u[i], N);
    for (int a = 0; a < 4; ++a) {
      const int ra = s - 3 + a;
      AtP.row(ra) += N[static_cast<std::size_t>(a)] * pts[i].transpose();
      for (int b = 0; b < 4; ++b) AtA(ra, s - 3 + b) += N[static_cast<std::size_t>(a)] * N[static_cast<std::size_t>(b)];
    }
  }
  // A tiny second-difference penalty keeps the system regular where data is sparse.
  const double lambda = 1e-8 * static_cast<double>(pts.size());
  for (int i = 0; i + 2 < n; ++i) {
    const double w[3] = {1, -2, 1};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) AtA(i + a, i + b) += lambda * w[a] * w[b];
  }
  const Eigen::MatrixXd C = AtA.ldlt().solve(AtP);
  const auto dense_n = static_cast<std::size_t>(std::max(64.0, std::ceil(L / 0.25)));
  std::vector<Eigen::Vector3d> dense(dense_n + 1);
  for (std::size_t k = 0; k <= dense_n; ++k) {
    const int s = B.eval(L * static_cast<double>(k) / static_cast<double>(dense_n), N);
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int a = 0; a < 4; ++a) p += N[static_cast<std::size_t>(a)] * C.row(s - 3 + a).transpose();
    dense[k] = p;
  }
  ResampledCurve c = resamplePolyline(dense, o.step_mm);
  c.control_points = static_cast<std::size_t>(n);
  return c;
}

ResampledCurve fitAndResampleClosed(const std::vector<Eigen::Vector3d>& pts, const SplineOptions& o) {
  o.validate();
  if (pts.size() < 3) return {};
  std::vector<double> u(pts.size() + 1, 0.0);
  for (std::size_t i = 1; i <= pts.size(); ++i) u[i] = u[i - 1] + (pts[i % pts.size()] - pts[i - 1]).norm();
  const double L = u.back();
  if (L < 1e-6) return {};
  std::size_t distinct = 0;
  for (std::size_t i = 1; i <= pts.size(); ++i) distinct += (u[i] - u[i - 1]) > 1e-9;
  std::vector<Eigen::Vector3d> dense;
  const int n = distinct < 8 ? 0
                             : std::clamp(static_cast<int>(std::lround(L / o.knot_spacing_mm)), 4,
                                          std::max(4, static_cast<int>(distinct) / 2));
  if (n == 0) {
    dense = pts;
  } else {
    const double h = L / n;
    // Uniform periodic cubic basis on span i: control points i..i+3 (mod n), local t in [0, 1).
    auto basis = [](double t, double* b) {
      const double t2 = t * t, t3 = t2 * t;
      b[0] = (1 - 3 * t + 3 * t2 - t3) / 6;
      b[1] = (4 - 6 * t2 + 3 * t3) / 6;
      b[2] = (1 + 3 * t + 3 * t2 - 3 * t3) / 6;
      b[3] = t3 / 6;
    };
    Eigen::MatrixXd AtA = Eigen::MatrixXd::Zero(n, n), AtP = Eigen::MatrixXd::Zero(n, 3);
    double b[4];
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double x = u[i] / h;
      const int span = std::min(n - 1, static_cast<int>(x));
      basis(x - span, b);
      for (int a = 0; a < 4; ++a) {
        const int ra = (span + a) % n;
        AtP.row(ra) += b[a] * pts[i].transpose();
        for (int c = 0; c < 4; ++c) AtA(ra, (span + c) % n) += b[a] * b[c];
      }
    }
    AtA.diagonal().array() += 1e-9 * static_cast<double>(pts.size());
    const Eigen::MatrixXd C = AtA.ldlt().solve(AtP);
    const auto m = static_cast<std::size_t>(std::max(64.0, std::ceil(L / 0.25)));
    for (std::size_t k = 0; k <= m; ++k) {
      const double x = static_cast<double>(k) / static_cast<double>(m) * n;
      const int span = std::min(n - 1, static_cast<int>(x));
      basis(x - span, b);
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      for (int a = 0; a < 4; ++a) p += b[a] * C.row((span + a) % n).transpose();
      dense.push_back(p);
    }
    dense.pop_back();  // equals the first sample
  }
  dense.push_back(dense.front());  // close the polyline for resampling
  ResampledCurve c = resamplePolyline(dense, o.step_mm);
  if (!c.points.empty()) {
    c.points.pop_back();  // the closing sample repeats the first
    c.tangents.pop_back();
    const std::size_t k = c.points.size();
    for (std::size_t i = 0; i < k; ++i) {  // central differences across the seam too
      const Eigen::Vector3d t = c.points[(i + 1) % k] - c.points[(i + k - 1) % k];
      if (t.norm() > 1e-12) c.tangents[i] = t.normalized();
    }
  }
  c.control_points = static_cast<std::size_t>(n);
  return c;
}

}  // namespace spraypath
