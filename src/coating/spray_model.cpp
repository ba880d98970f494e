#include "spraypath/spray_model.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "spraypath/error.hpp"

namespace spraypath {

std::string_view toString(SprayModelKind kind) { return kind == SprayModelKind::beta ? "beta" : "double-beta"; }

std::optional<SprayModelKind> parseSprayModelKind(std::string_view text) {
  if (text == "beta") return SprayModelKind::beta;
  if (text == "double-beta") return SprayModelKind::double_beta;
  return std::nullopt;
}

void SprayModel::validate() const {
  auto positive = [](double v, const char* what) {
    if (!(v > 0) || !std::isfinite(v)) throw Error(ErrorKind::usage, fmt::format("{} must be > 0, got {}", what, v));
  };
  auto exponent = [](double v, const char* what) {
    if (!(v >= 1 && v <= 20))
      throw Error(ErrorKind::usage, fmt::format("{} must be in [1, 20] (1: flat top, larger: more peaked), got {}", what, v));
  };
  positive(radius_mm, "spray radius (mm)");
  positive(semi_axis_y_mm, "spray semi-axis a across the pass (mm)");
  positive(semi_axis_x_mm, "spray semi-axis b along the pass (mm)");
  positive(deposition_rate_ml_min, "deposition rate (ml/min)");
  exponent(beta, "spray beta");
  exponent(beta1, "spray beta1");
  exponent(beta2, "spray beta2");
}

double SprayModel::maxRadius() const { return std::max(acrossRadius(), alongRadius()); }

double SprayModel::rate(double x, double y) const {
  const double q = flowMm3PerS();
  if (kind == SprayModelKind::beta) {
    const double s = (x * x + y * y) / (radius_mm * radius_mm);
    if (s >= 1) return 0;
    return q * beta / (std::numbers::pi * radius_mm * radius_mm) * std::pow(1 - s, beta - 1);
  }
  const double a = semi_axis_y_mm, b = semi_axis_x_mm;
  const double c = 1 - y * y / (a * a);
  if (c <= 0) return 0;
  const double s = x * x / (b * b * c);
  if (s >= 1) return 0;
  const double k = q / (a * b * std::beta(0.5, beta1 + 0.5) * std::beta(0.5, beta2));
  return k * std::pow(c, beta1 - 1) * std::pow(1 - s, beta2 - 1);
}

double SprayModel::crossProfile(double y, double v) const {
  const double a = acrossRadius();
  const double c = 1 - y * y / (a * a);
  if (c <= 0) return 0;
  const double q = flowMm3PerS();
  if (kind == SprayModelKind::beta)
    return q * beta * std::beta(0.5, beta) / (std::numbers::pi * radius_mm * v) * std::pow(c, beta - 0.5);
  const double k = q / (semi_axis_y_mm * semi_axis_x_mm * std::beta(0.5, beta1 + 0.5) * std::beta(0.5, beta2));
  return k * semi_axis_x_mm * std::beta(0.5, beta2) / v * std::pow(c, beta1 - 0.5);
}

double SprayModel::rasterMeanThickness(double interval_mm, double v) const { return flowMm3PerS() / (v * interval_mm); }

}  // namespace spraypath
