#include "spraypath/spacing.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "spraypath/error.hpp"

namespace spraypath {

void SpacingOptions::validate() const {
  auto bad = [](const std::string& m) { throw Error(ErrorKind::usage, m); };
  if (!(tolerance > 0 && tolerance < 1)) bad(fmt::format("uniformity tolerance must be in (0, 1), got {}", tolerance));
  if (!(min_ratio > 0 && min_ratio < max_ratio && max_ratio <= 4))
    bad(fmt::format("interval search range must satisfy 0 < min ({}) < max ({}) <= 4 spray radii", min_ratio, max_ratio));
  if (!(step_ratio > 0 && step_ratio <= 0.1))
    bad(fmt::format("interval search step must be in (0, 0.1] radii, got {}", step_ratio));
  if (samples < 16 || samples > 100000) bad(fmt::format("interval search samples must be in [16, 100000], got {}", samples));
}

double rasterCv(const SprayModel& model, double a, std::size_t samples) {
  const double big_a = model.acrossRadius(), e = model.crossExponent();
  if (!(a > 0) || samples == 0) throw Error(ErrorKind::usage, "raster CV needs an interval > 0 and samples > 0");
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < samples; ++i) {
    const double x = (static_cast<double>(i) + 0.5) * a / static_cast<double>(samples);
    const auto k0 = static_cast<long>(std::floor((x - big_a) / a)), k1 = static_cast<long>(std::ceil((x + big_a) / a));
    double t = 0;
    for (long k = k0; k <= k1; ++k) {
      const double y = (x - static_cast<double>(k) * a) / big_a;
      if (std::abs(y) < 1) t += std::pow(1 - y * y, e);
    }
    sum += t, sum2 += t * t;
  }
  const double n = static_cast<double>(samples), mean = sum / n;
  const double var = std::max(0.0, sum2 / n - mean * mean);
  return mean > 0 ? std::sqrt(var) / mean : std::numeric_limits<double>::infinity();
}

SpacingResult optimiseInterval(const SprayModel& model, const SpacingOptions& o) {
  model.validate();
  o.validate();
  SpacingResult r;
  r.tolerance = o.tolerance;
  const double big_a = model.acrossRadius();
  const auto steps = static_cast<std::size_t>(std::floor((o.max_ratio - o.min_ratio) / o.step_ratio + 1e-9)) + 1;
  r.curve.reserve(steps);
  for (std::size_t j = 0; j < steps; ++j) {
    const double a = (o.min_ratio + static_cast<double>(j) * o.step_ratio) * big_a;
    r.curve.push_back({a, rasterCv(model, a, o.samples)});
  }
  auto ok = [&](double a) { return rasterCv(model, a, o.samples) <= o.tolerance; };
  // The crossing between an admissible and an inadmissible interval, to 1e-6·A (at most 60 halvings).
  auto edge = [&](double good, double bad) {
    for (int it = 0; it < 60 && std::abs(bad - good) > 1e-6 * big_a; ++it) {
      const double mid = 0.5 * (good + bad);
      (ok(mid) ? good : bad) = mid;
    }
    return good;
  };
  for (std::size_t j = 0; j < steps;) {
    if (r.curve[j].cv > o.tolerance) {
      ++j;
      continue;
    }
    const double lo = j == 0 ? r.curve[j].interval_mm : edge(r.curve[j].interval_mm, r.curve[j - 1].interval_mm);
    std::size_t k = j;
    while (k + 1 < steps && r.curve[k + 1].cv <= o.tolerance) ++k;
    const double hi = k + 1 == steps ? r.curve[k].interval_mm : edge(r.curve[k].interval_mm, r.curve[k + 1].interval_mm);
    r.windows.emplace_back(lo, hi);
    j = k + 1;
  }
  if (r.windows.empty())
    throw Error(ErrorKind::bad_input,
                fmt::format("no path interval between {:.1f} and {:.1f} mm keeps the film's CV within {:.1f} % for this "
                            "spray footprint; raise the uniformity tolerance",
                            o.min_ratio * big_a, o.max_ratio * big_a, 100 * o.tolerance));
  r.interval_mm = r.windows.back().second;
  r.cv = rasterCv(model, r.interval_mm, o.samples);
  return r;
}

double gunSpeedForThickness(const SprayModel& model, double interval_mm, double thickness_um) {
  if (!(interval_mm > 0) || !(thickness_um > 0) || !std::isfinite(interval_mm) || !std::isfinite(thickness_um))
    throw Error(ErrorKind::usage, fmt::format("a gun speed for a target thickness needs an interval > 0 mm and a "
                                              "thickness > 0 µm (got {} mm, {} µm)",
                                              interval_mm, thickness_um));
  return model.flowMm3PerS() / (thickness_um * 1e-3 * interval_mm);
}

}  // namespace spraypath
