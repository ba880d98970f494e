#pragma once
/// \file spray_model.hpp
/// The paint-deposition model (DESIGN.md "Spray model"; the paper's introduction cites Chen et al.
/// for it): a beta footprint or an elliptic double-beta footprint on the plane at the nominal
/// standoff, perpendicular to the gun axis. Thickness is this rate integrated over the gun's motion
/// (coating.hpp); the raster's cross-profile has a closed form used by the spacing choice
/// (spacing.hpp) and by the tests.

#include <string_view>
#include <optional>

namespace spraypath {

/// Footprint shape.
enum class SprayModelKind {
  beta,         ///< circular: q(r) = Q·β/(πR²)·(1 − r²/R²)^(β−1), r < R
  double_beta,  ///< elliptic: q = K·(1 − y²/a²)^(β1−1)·(1 − x²/(b²(1 − y²/a²)))^(β2−1)
};

/// "beta" / "double-beta".
[[nodiscard]] std::string_view toString(SprayModelKind kind);
/// Parses "beta" / "double-beta"; nullopt for anything else.
[[nodiscard]] std::optional<SprayModelKind> parseSprayModelKind(std::string_view text);

/// A spray gun's deposition footprint at the nominal standoff. Coordinates are the tool frame's:
/// x along the direction of travel, y across it (path.hpp), mm on the plane at the
/// standoff perpendicular to the gun axis. Rates are dry-film thickness per second (mm/s).
struct SprayModel {
  SprayModelKind kind = SprayModelKind::beta;
  double radius_mm = 125;              ///< R of the beta footprint, mm, > 0 (Table I's spray radius)
  double beta = 2.5;                   ///< β of the beta footprint, [1, 20] (1: flat top; larger: more peaked)
  double semi_axis_y_mm = 125;         ///< a: double-beta semi-axis along the gun's y axis (across the pass), mm, > 0
  double semi_axis_x_mm = 125;         ///< b: double-beta semi-axis along the gun's x axis (travel), mm, > 0
  double beta1 = 2.5;                  ///< β1: double-beta exponent across (y), [1, 20]
  double beta2 = 2.5;                  ///< β2: double-beta exponent along (x), [1, 20]
  double deposition_rate_ml_min = 60;  ///< Q: dry-film volume the gun lays down per minute, cm³/min, > 0
  void validate() const;               ///< throws Error(usage)

  /// Q in mm³/s.
  [[nodiscard]] double flowMm3PerS() const { return deposition_rate_ml_min * 1000.0 / 60.0; }
  /// Extent of the footprint across the pass (gun y), mm: R or a.
  [[nodiscard]] double acrossRadius() const { return kind == SprayModelKind::beta ? radius_mm : semi_axis_y_mm; }
  /// Extent of the footprint along the travel (gun x), mm: R or b.
  [[nodiscard]] double alongRadius() const { return kind == SprayModelKind::beta ? radius_mm : semi_axis_x_mm; }
  /// The larger of the two, mm.
  [[nodiscard]] double maxRadius() const;
  /// Exponent of the cross-profile: the raster's thickness across a pass goes as
  /// (1 − y²/A²)^(e) with A = acrossRadius() and e = crossExponent() = β − ½ (or β1 − ½).
  [[nodiscard]] double crossExponent() const { return (kind == SprayModelKind::beta ? beta : beta1) - 0.5; }

  /// Deposition rate q at (x, y) on the standoff plane, mm/s (thickness per second); 0 outside the
  /// footprint. Integrates to Q over the plane. O(1), two or three pow calls (coating.cpp tabulates).
  [[nodiscard]] double rate(double x, double y) const;
  /// Closed-form thickness across one straight pass at constant speed over a plane at the
  /// standoff, at distance y from the pass line: T(y) = ∫ q(x, y) dx / v, mm. For the beta model
  /// T(y) = (Q β / (π R v))·B(½, β)·(1 − y²/R²)^(β−½).
  [[nodiscard]] double crossProfile(double y, double speed_mm_s) const;
  /// Mean thickness of an endless raster of passes `interval_mm` apart at `speed_mm_s` over a
  /// plane: Q / (v·a), mm (all the paint lands on the plane).
  [[nodiscard]] double rasterMeanThickness(double interval_mm, double speed_mm_s) const;
};

}  // namespace spraypath
