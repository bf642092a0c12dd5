// Plain value types shared by the frame gate and the profile switcher.
//
// Divergences are information divergences (nats for the KL measures) of a frame against its
// reference frame, the last frame passed to SLAM; an MS bound is the pair (M_I, M_D) a profile was
// validated at, in the same units as the divergences it is compared with. Measures:
// docs/divergence.md.
#pragma once

namespace slamadapt::policies {

/// Intensity and depth divergence of one frame. NaN means "not measured" (e.g. no valid depth): a
/// NaN component never triggers anything on its own.
struct Divergence {
  double intensity = 0.0;  ///< delta_I
  double depth = 0.0;      ///< delta_D
};

/// Motion-and-structure bound (M_I, M_D) of a profile.
struct MsBound {
  double intensity = 0.0;  ///< M_I, >= 0, same units as the divergence measure it bounds
  double depth = 0.0;      ///< M_D
  bool operator==(const MsBound&) const = default;
};

/// Frame-gate thresholds (tau_I, tau_D), same units as Divergence.
struct Thresholds {
  double intensity = 0.0;  ///< tau_I
  double depth = 0.0;      ///< tau_D
};

}  // namespace slamadapt::policies
