// Synthetic scene geometry: layout from (preset, seed), exact ray casting and closed-form distance
// functions. What the camera sees of it (textures, lighting, sensor noise): synthetic_render.cpp.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "synthetic_detail.hpp"

namespace slamadapt::runtime {
namespace {

using detail::Box;
using detail::cast;
using detail::Cylinder;
using detail::Hit;
using detail::Material;
using detail::Pattern;
using detail::Sphere;
using Vec3 = Eigen::Vector3d;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-9;

std::uint64_t mix_seed(std::uint64_t seed, SyntheticPreset preset) {
  return detail::mix64(seed * 0x2545F4914F6CDD1Dull + std::uint64_t(preset) + 1);
}

// ---- closed-form distance functions (the oracle for the ray caster) ----------------------------

double sdf_box(const Box& b, const Vec3& p) {
  const Vec3 d = p - b.centre;
  const Vec3 local(b.cos_yaw * d.x() + b.sin_yaw * d.y(), -b.sin_yaw * d.x() + b.cos_yaw * d.y(), d.z());
  const Vec3 q = local.cwiseAbs() - b.half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

double sdf_sphere(const Sphere& s, const Vec3& p) { return (p - s.centre).norm() - s.radius; }

double sdf_cylinder(const Cylinder& c, const Vec3& p) {
  const double dr = std::hypot(p.x() - c.cx, p.y() - c.cy) - c.radius;
  const double dz = std::max(c.z0 - p.z(), p.z() - c.z1);
  return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0)) + std::min(std::max(dr, dz), 0.0);
}

double sdf_room(const Vec3& room, const Vec3& p) {
  // Free space is the inside: positive distance to the nearest wall, floor or ceiling.
  return std::min({p.x(), room.x() - p.x(), p.y(), room.y() - p.y(), p.z(), room.z() - p.z()});
}

// ---- exact ray casting -------------------------------------------------------------------------

// Rejects a ray that misses the bounding sphere (centre c, radius r) or meets it beyond `t_max`.
inline bool may_hit_bound(const Vec3& o, const Vec3& d, double dd, const Vec3& c, double r, double t_max) {
  const Vec3 oc = c - o;
  const double along = oc.dot(d);
  const double perp2 = oc.squaredNorm() - along * along / dd;
  if (perp2 > r * r) return false;
  const double t_near = (along - std::sqrt(std::max(0.0, r * r - perp2) * dd)) / dd;
  return t_near < t_max;
}

void hit_box(const Box& b, const Vec3& o, const Vec3& d, double dd, Hit& hit) {
  if (!may_hit_bound(o, d, dd, b.centre, b.bound_radius, hit.t)) return;
  const Vec3 oc = o - b.centre;
  const Vec3 lo(b.cos_yaw * oc.x() + b.sin_yaw * oc.y(), -b.sin_yaw * oc.x() + b.cos_yaw * oc.y(), oc.z());
  const Vec3 ld(b.cos_yaw * d.x() + b.sin_yaw * d.y(), -b.sin_yaw * d.x() + b.cos_yaw * d.y(), d.z());
  double t_enter = -kInf, t_exit = kInf;
  int axis = -1;
  double sign = 0.0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(ld[k]) < kEps) {
      if (std::abs(lo[k]) > b.half[k]) return;
      continue;
    }
    const double inv = 1.0 / ld[k];
    double t1 = (-b.half[k] - lo[k]) * inv, t2 = (b.half[k] - lo[k]) * inv;
    double s = -1.0;  // entering through the -half face when t1 < t2
    if (t1 > t2) {
      std::swap(t1, t2);
      s = 1.0;
    }
    if (t1 > t_enter) {
      t_enter = t1;
      axis = k;
      sign = s;
    }
    t_exit = std::min(t_exit, t2);
  }
  if (axis < 0 || t_enter > t_exit || t_enter <= 0.0 || t_enter >= hit.t) return;
  hit.t = t_enter;
  Vec3 n_local = Vec3::Zero();
  n_local[axis] = sign;
  hit.normal = Vec3(b.cos_yaw * n_local.x() - b.sin_yaw * n_local.y(),
                    b.sin_yaw * n_local.x() + b.cos_yaw * n_local.y(), n_local.z());
  hit.material = b.material;
}

void hit_sphere(const Sphere& s, const Vec3& o, const Vec3& d, double dd, Hit& hit) {
  const Vec3 oc = o - s.centre;
  const double b = oc.dot(d);
  const double c = oc.squaredNorm() - s.radius * s.radius;
  const double disc = b * b - dd * c;
  if (disc < 0.0) return;
  const double t = (-b - std::sqrt(disc)) / dd;
  if (t <= 0.0 || t >= hit.t) return;
  hit.t = t;
  hit.normal = (oc + t * d) / s.radius;
  hit.material = s.material;
}

void hit_cylinder(const Cylinder& c, const Vec3& o, const Vec3& d, double dd, Hit& hit) {
  if (!may_hit_bound(o, d, dd, c.bound_centre, c.bound_radius, hit.t)) return;
  const double ox = o.x() - c.cx, oy = o.y() - c.cy;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > kEps) {  // side
    const double b = ox * d.x() + oy * d.y();
    const double cc = ox * ox + oy * oy - c.radius * c.radius;
    const double disc = b * b - a * cc;
    if (disc >= 0.0) {
      const double t = (-b - std::sqrt(disc)) / a;
      const double z = o.z() + t * d.z();
      if (t > 0.0 && t < hit.t && z >= c.z0 && z <= c.z1) {
        hit.t = t;
        hit.normal = Vec3((ox + t * d.x()) / c.radius, (oy + t * d.y()) / c.radius, 0.0);
        hit.material = c.material;
      }
    }
  }
  if (std::abs(d.z()) > kEps) {  // caps: the one facing the ray origin
    const bool from_above = o.z() > c.z1;
    const bool from_below = o.z() < c.z0;
    if (from_above || from_below) {
      const double zc = from_above ? c.z1 : c.z0;
      const double t = (zc - o.z()) / d.z();
      const double x = ox + t * d.x(), y = oy + t * d.y();
      if (t > 0.0 && t < hit.t && x * x + y * y <= c.radius * c.radius) {
        hit.t = t;
        hit.normal = Vec3(0.0, 0.0, from_above ? 1.0 : -1.0);
        hit.material = c.material;
      }
    }
  }
}

void hit_room(const SyntheticScene::Impl& s, const Vec3& o, const Vec3& d, Hit& hit) {
  // From inside the room the ray leaves through the face with the smallest exit distance.
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < kEps) continue;
    const bool positive = d[k] > 0.0;
    const double t = ((positive ? s.room[k] : 0.0) - o[k]) / d[k];
    if (t > 0.0 && t < hit.t) {
      hit.t = t;
      hit.normal = Vec3::Zero();
      hit.normal[k] = positive ? -1.0 : 1.0;
      hit.material = k == 2 ? (positive ? s.ceiling_material : s.floor_material)
                            : s.wall_material[2 * k + (positive ? 1 : 0)];
    }
  }
}

}  // namespace

Hit detail::cast(const SyntheticScene::Impl& s, const Vec3& o, const Vec3& d) {
  Hit hit;
  const double dd = d.squaredNorm();
  hit_room(s, o, d, hit);
  for (const Box& b : s.boxes) hit_box(b, o, d, dd, hit);
  for (const Sphere& sp : s.spheres) hit_sphere(sp, o, d, dd, hit);
  for (const Cylinder& c : s.cylinders) hit_cylinder(c, o, d, dd, hit);
  return hit;
}

namespace {

// ---- layout ------------------------------------------------------------------------------------

Material random_material(detail::SplitMix& rng, bool allow_plain) {
  Material m;
  const float hue = float(rng.uniform());
  const float value = float(rng.uniform(0.35, 0.9));
  // A simple hue wheel to RGB, desaturated: indoor colours.
  const Eigen::Vector3f wheel(0.5f + 0.5f * std::cos(6.2832f * hue), 0.5f + 0.5f * std::cos(6.2832f * (hue - 0.333f)),
                              0.5f + 0.5f * std::cos(6.2832f * (hue - 0.667f)));
  m.base = value * (0.55f * Eigen::Vector3f::Ones() + 0.45f * wheel);
  m.alt = float(rng.uniform(0.15, 0.6)) * m.base;
  const int kind = rng.below(allow_plain ? 5 : 4);
  m.pattern = std::array{Pattern::kNoise, Pattern::kStripes, Pattern::kTiles, Pattern::kBlotches,
                         Pattern::kPlain}[std::size_t(kind)];
  m.frequency = float(rng.uniform(2.0, 8.0));
  m.amplitude = m.pattern == Pattern::kPlain ? 0.08f : float(rng.uniform(0.7, 1.0));
  return m;
}

struct LayoutSpec {
  Vec3 room;
  int boxes, spheres, cylinders;
  double clearance_m;
  bool clutter;     // objects anywhere (drone) instead of mostly along the walls
  bool plain_walls; // vacuum: textureless walls and floor
};

LayoutSpec spec_of(SyntheticPreset preset) {
  switch (preset) {
    case SyntheticPreset::kDrone:
      return {{8.0, 6.0, 3.0}, 14, 8, 10, 0.45, true, false};
    case SyntheticPreset::kVacuum:
      return {{10.0, 8.0, 2.6}, 4, 1, 3, 0.45, false, true};
    case SyntheticPreset::kHandheld:
    case SyntheticPreset::kAlternating:
      break;
  }
  return {{6.0, 5.0, 2.8}, 9, 5, 4, 0.55, false, false};
}

template <typename Sdf>
bool clear_of(const std::vector<Vec3>& path, double clearance, const Sdf& sdf) {
  for (const Vec3& p : path) {
    if (sdf(p) < clearance) return false;
  }
  return true;
}

/// Appends a material to the scene's table; returns its index.
int add_material(SyntheticScene::Impl& s, const Material& m) {
  s.materials.push_back(m);
  return int(s.materials.size()) - 1;
}

// The builders below run in this order on one generator (the scene of a (preset, seed) depends on
// it): room materials, boxes, spheres, cylinders. An object whose distance to the camera `path`
// is below spec.clearance_m anywhere is drawn again, at most 400 attempts per kind.

/// Room materials: textured walls and a tiled or wooden floor; plain (textureless) for vacuum.
void add_room_materials(SyntheticScene::Impl& s, const LayoutSpec& spec, detail::SplitMix& rng) {
  for (int k = 0; k < 4; ++k) {
    Material m = random_material(rng, false);
    if (spec.plain_walls) {
      m.pattern = Pattern::kPlain;
      m.amplitude = 0.05f;
      m.frequency = 1.0f;
      m.base = Eigen::Vector3f(0.80f, 0.78f, 0.74f) * float(rng.uniform(0.9, 1.0));
      m.alt = 0.9f * m.base;
    }
    s.wall_material[k] = add_material(s, m);
  }
  Material floor = random_material(rng, false);
  floor.pattern = spec.plain_walls ? Pattern::kPlain : (rng.uniform() < 0.5 ? Pattern::kTiles : Pattern::kStripes);
  floor.frequency = floor.pattern == Pattern::kTiles ? 2.0f : float(rng.uniform(1.5, 3.0));
  if (spec.plain_walls) floor.amplitude = 0.15f;
  s.floor_material = add_material(s, floor);
  Material ceiling;
  ceiling.base = Eigen::Vector3f(0.9f, 0.9f, 0.88f);
  ceiling.alt = Eigen::Vector3f(0.75f, 0.75f, 0.73f);
  ceiling.pattern = Pattern::kPlain;
  ceiling.amplitude = 0.3f;
  ceiling.frequency = 3.0f;
  s.ceiling_material = add_material(s, ceiling);
}

/// Boxes: furniture against the walls (handheld, vacuum) or crates anywhere (drone).
void add_boxes(SyntheticScene::Impl& s, const LayoutSpec& spec, const std::vector<Vec3>& path,
               detail::SplitMix& rng) {
  const Vec3& R = spec.room;
  for (int k = 0, attempts = 0; k < spec.boxes && attempts < 400; ++attempts) {
    Box b;
    b.half = Vec3(rng.uniform(0.2, 0.8), rng.uniform(0.2, 0.45), 0.5 * rng.uniform(0.35, spec.clutter ? 1.2 : 2.0));
    double yaw = rng.uniform(-0.25, 0.25);
    if (spec.clutter) {
      yaw = rng.uniform(0.0, std::numbers::pi);
      b.centre = Vec3(rng.uniform(0.5, R.x() - 0.5), rng.uniform(0.5, R.y() - 0.5), b.half.z());
      if (rng.uniform() < 0.3) b.centre.z() = rng.uniform(b.half.z(), R.z() - b.half.z());  // shelf/hanging
    } else {
      const int wall = rng.below(4);  // against x=0, x=max, y=0, y=max
      const double along = rng.uniform(0.1, 0.9);
      const double gap = 0.02 + b.half.y();
      if (wall < 2) {
        yaw += std::numbers::pi / 2.0;
        b.centre = Vec3(wall == 0 ? gap : R.x() - gap, along * R.y(), b.half.z());
      } else {
        b.centre = Vec3(along * R.x(), wall == 2 ? gap : R.y() - gap, b.half.z());
      }
    }
    b.cos_yaw = std::cos(yaw);
    b.sin_yaw = std::sin(yaw);
    b.bound_radius = b.half.norm();
    b.material = int(s.materials.size());
    if (!clear_of(path, spec.clearance_m, [&](const Vec3& p) { return sdf_box(b, p); })) continue;
    add_material(s, random_material(rng, true));
    s.boxes.push_back(b);
    ++k;
  }
}

/// Spheres: on the floor, on top of boxes, or floating (drone).
void add_spheres(SyntheticScene::Impl& s, const LayoutSpec& spec, const std::vector<Vec3>& path,
                 detail::SplitMix& rng) {
  const Vec3& R = spec.room;
  for (int k = 0, attempts = 0; k < spec.spheres && attempts < 400; ++attempts) {
    Sphere sp;
    sp.radius = rng.uniform(0.1, 0.35);
    if (!s.boxes.empty() && rng.uniform() < 0.5) {
      const Box& b = s.boxes[std::size_t(rng.below(int(s.boxes.size())))];
      sp.radius = std::min(sp.radius, 0.9 * std::min(b.half.x(), b.half.y()));
      sp.centre = b.centre + Vec3(0.0, 0.0, b.half.z() + sp.radius);
    } else {
      sp.centre = Vec3(rng.uniform(0.4, R.x() - 0.4), rng.uniform(0.4, R.y() - 0.4),
                       spec.clutter ? rng.uniform(0.4, R.z() - 0.4) : sp.radius);
    }
    sp.material = int(s.materials.size());
    if (sp.centre.z() + sp.radius > R.z()) continue;
    if (!clear_of(path, spec.clearance_m, [&](const Vec3& p) { return sdf_sphere(sp, p); })) continue;
    add_material(s, random_material(rng, true));
    s.spheres.push_back(sp);
    ++k;
  }
}

/// Cylinders: bins, lamps, pillars (floor to ceiling for the drone's clutter).
void add_cylinders(SyntheticScene::Impl& s, const LayoutSpec& spec, const std::vector<Vec3>& path,
                   detail::SplitMix& rng) {
  const Vec3& R = spec.room;
  for (int k = 0, attempts = 0; k < spec.cylinders && attempts < 400; ++attempts) {
    Cylinder c;
    c.radius = rng.uniform(0.05, 0.3);
    c.cx = rng.uniform(0.4, R.x() - 0.4);
    c.cy = rng.uniform(0.4, R.y() - 0.4);
    c.z0 = 0.0;
    c.z1 = spec.clutter && rng.uniform() < 0.6 ? R.z() : rng.uniform(0.3, 1.8);
    c.bound_centre = Vec3(c.cx, c.cy, 0.5 * (c.z0 + c.z1));
    c.bound_radius = std::hypot(c.radius, 0.5 * (c.z1 - c.z0));
    c.material = int(s.materials.size());
    if (!clear_of(path, spec.clearance_m, [&](const Vec3& p) { return sdf_cylinder(c, p); })) continue;
    add_material(s, random_material(rng, true));
    s.cylinders.push_back(c);
    ++k;
  }
}

}  // namespace

std::optional<SyntheticPreset> parse_synthetic_preset(std::string_view name) {
  if (name == "handheld") return SyntheticPreset::kHandheld;
  if (name == "drone") return SyntheticPreset::kDrone;
  if (name == "vacuum") return SyntheticPreset::kVacuum;
  if (name == "alternating") return SyntheticPreset::kAlternating;
  return std::nullopt;
}

std::string_view to_string(SyntheticPreset preset) {
  switch (preset) {
    case SyntheticPreset::kHandheld:
      return "handheld";
    case SyntheticPreset::kDrone:
      return "drone";
    case SyntheticPreset::kVacuum:
      return "vacuum";
    case SyntheticPreset::kAlternating:
      return "alternating";
  }
  return "?";
}

SyntheticScene SyntheticScene::generate(SyntheticPreset preset, std::uint64_t seed) {
  auto s = std::make_shared<Impl>();
  const LayoutSpec spec = spec_of(preset);
  s->room = spec.room;
  s->light = Vec3(0.5 * spec.room.x(), 0.5 * spec.room.y(), spec.room.z() - 0.2);
  detail::SplitMix rng(mix_seed(seed, preset));
  add_room_materials(*s, spec, rng);

  // Keep the camera path of this (preset, seed) clear of every object.
  const SyntheticTrajectory trajectory(preset, seed);
  std::vector<Vec3> path;
  for (double t = 0.0; t < trajectory.period_s(); t += 0.05) path.push_back(trajectory.T_world_cam(t).translation());

  add_boxes(*s, spec, path, rng);
  add_spheres(*s, spec, path, rng);
  add_cylinders(*s, spec, path, rng);
  return SyntheticScene(std::move(s));
}

std::optional<double> SyntheticScene::cast_ray(const Eigen::Vector3d& origin_world,
                                               const Eigen::Vector3d& direction_world) const {
  const Hit hit = cast(*impl_, origin_world, direction_world);
  if (hit.material < 0) return std::nullopt;
  return hit.t;
}

double SyntheticScene::signed_distance(const Eigen::Vector3d& p) const {
  double d = sdf_room(impl_->room, p);
  for (const Box& b : impl_->boxes) d = std::min(d, sdf_box(b, p));
  for (const Sphere& sp : impl_->spheres) d = std::min(d, sdf_sphere(sp, p));
  for (const Cylinder& c : impl_->cylinders) d = std::min(d, sdf_cylinder(c, p));
  return d;
}

Eigen::Vector3d SyntheticScene::room_size_m() const { return impl_->room; }

int SyntheticScene::object_count() const {
  return int(impl_->boxes.size() + impl_->spheres.size() + impl_->cylinders.size());
}

}  // namespace slamadapt::runtime
