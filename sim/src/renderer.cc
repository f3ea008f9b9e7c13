#include "pickplace/sim/renderer.h"

#include <opencv2/imgproc.hpp>

#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>
#include <vector>

#include "internal/hash_random.h"
#include "internal/scene_geometry.h"
#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"

namespace pickplace::sim {
namespace {

using internal::Primitive;
using internal::SceneGeometry;
using internal::Surface;
using internal::SurfaceHit;

// Image tiles share one culled primitive list; 16 px keeps the lists short and the cone tests few.
constexpr int kTilePx = 16;
// Rays start this far from the camera centre (the lens has no near plane otherwise) [mm].
constexpr double kNearMm = 1.0;
constexpr double kFarMm = 1e6;
// Radiance where a ray meets nothing (the lab's dark surroundings beyond the table).
constexpr double kBackground = 0.06;
// Entries of the linear -> sRGB table; 1/16384 steps keep the dark end below 0.25 of a code.
constexpr int kEncodeTableSize = 16384;
// Highest supersampling factor accepted (N x N rays per pixel).
constexpr int kMaxSupersampling = 16;
// Probe spacing for measuring the sub-pixel ray interpolation error [px].
constexpr int kInterpolationProbeStridePx = 7;
// The contact shadow of a ball never removes more than this fraction of the ambient light.
constexpr double kMaxBallOcclusion = 0.85;
// Soft edge of a ball's directional shadow, as fractions of its radius (umbra to full light).
constexpr double kShadowUmbraRadii = 0.75;
constexpr double kShadowPenumbraRadii = 1.2;
// The plate's cut edges and the bare plate look slightly darker than the printed face.
constexpr double kPlateSideShade = 0.75;

// Wood grain of the table, in mm of the base frame (a few sines: cheap and smooth).
Eigen::Vector3d WoodAlbedo(const Appearance& look, double x, double y) {
  // Grain lines along base x, wavering; a slow variation in tone across the table.
  const double warp = 2.0 * std::sin(x / 41.0) + 0.9 * std::sin(x / 13.3 + y / 57.0);
  const double rings =
      0.5 + 0.5 * std::sin(2.0 * std::numbers::pi * (y + warp) / look.wood_ring_mm);
  const double tone = 0.5 + 0.5 * std::sin(x / 97.0 + 0.7 * std::sin(y / 71.0));
  const double mix = std::clamp(0.45 * rings * rings * rings + 0.55 * tone, 0.0, 1.0);
  return look.wood_light + mix * (look.wood_dark - look.wood_light);
}

double SmoothStep(double lo, double hi, double x) {
  const double t = std::clamp((x - lo) / (hi - lo), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Light directions and the lamp in the camera frame, computed once per image.
struct LightFrame {
  Eigen::Vector3d toward_light;  // unit, camera frame
  Eigen::Vector3d lamp;          // camera frame [mm]
  Eigen::Vector3d color;         // tint * level
};

struct Tile {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double half_angle = 0.0;  // [rad]
  bool any_valid = false;
};

// Area of the convex polygon `poly` clipped to the rectangle [x0, x1] x [y0, y1]
// (Sutherland-Hodgman; a quadrilateral clipped by four edges has at most 8 vertices).
double ClippedArea(const std::array<Eigen::Vector2d, 4>& quad, double x0, double x1, double y0,
                   double y1) {
  constexpr int kMaxVertices = 12;
  std::array<Eigen::Vector2d, kMaxVertices> a, b;
  int na = 4;
  std::copy(quad.begin(), quad.end(), a.begin());
  // Each clip keeps the side where sign * (p[axis] - bound) >= 0.
  const std::array<std::tuple<int, double, double>, 4> planes = {
      std::tuple{0, x0, 1.0}, {0, x1, -1.0}, {1, y0, 1.0}, {1, y1, -1.0}};
  for (const auto& [axis, bound, sign] : planes) {
    int nb = 0;
    for (int i = 0; i < na; ++i) {
      const Eigen::Vector2d& p = a[i];
      const Eigen::Vector2d& q = a[(i + 1) % na];
      const double dp = sign * (p[axis] - bound);
      const double dq = sign * (q[axis] - bound);
      if (dp >= 0.0) b[nb++] = p;
      if ((dp >= 0.0) != (dq >= 0.0)) b[nb++] = p + (q - p) * (dp / (dp - dq));
    }
    std::copy(b.begin(), b.begin() + nb, a.begin());
    na = nb;
    if (na == 0) return 0.0;
  }
  double area2 = 0.0;
  for (int i = 0; i < na; ++i) {
    const Eigen::Vector2d& p = a[i];
    const Eigen::Vector2d& q = a[(i + 1) % na];
    area2 += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * std::abs(area2);
}

// The exact share of black ink in a pixel's footprint on the board (the quadrilateral through
// the board points of its four corner rays): the box filter of the checkerboard in closed form.
double InkFraction(const std::array<Eigen::Vector2d, 4>& quad, const cell::Board& board) {
  const double s = board.square_mm;
  Eigen::Vector2d lo = quad[0], hi = quad[0];
  for (const Eigen::Vector2d& q : quad) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const double total = ClippedArea(quad, lo.x(), hi.x(), lo.y(), hi.y());
  if (!(total > 0.0)) return board.IsBlackAt(lo.x(), lo.y()) ? 1.0 : 0.0;
  double ink = 0.0;
  // Square (c, r) spans x in [(c - 1) s, c s] and y in [(r - 1) s, r s] (cell/board.h).
  for (int c = static_cast<int>(std::floor(lo.x() / s)) + 1;
       c <= static_cast<int>(std::floor(hi.x() / s)) + 1; ++c) {
    for (int r = static_cast<int>(std::floor(lo.y() / s)) + 1;
         r <= static_cast<int>(std::floor(hi.y() / s)) + 1; ++r) {
      if (c < 0 || r < 0 || c >= board.squares_cols || r >= board.squares_rows) continue;
      if ((c + r) % 2 != 0) continue;
      ink += ClippedArea(quad, (c - 1) * s, c * s, (r - 1) * s, r * s);
    }
  }
  return std::clamp(ink / total, 0.0, 1.0);
}

bool ConeMeetsSphere(const Tile& tile, const Sphere& s) {
  if (!std::isfinite(s.radius)) return true;
  const double d = s.center.norm();
  if (d <= s.radius) return true;
  const double angle = std::acos(std::clamp(tile.axis.dot(s.center) / d, -1.0, 1.0));
  return angle <= tile.half_angle + std::asin(s.radius / d);
}

}  // namespace

bool RenderOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why != nullptr) *why = std::move(message);
    return false;
  };
  if (supersampling < 1 || supersampling > kMaxSupersampling) {
    return fail(
        fmt::format("supersampling must be in [1, {}], got {}", kMaxSupersampling, supersampling));
  }
  for (const auto& [name, value] : {std::pair{"blur_sigma_px", blur_sigma_px},
                                    {"vignetting", vignetting},
                                    {"gain", gain},
                                    {"read_noise", read_noise},
                                    {"shot_noise", shot_noise}}) {
    if (!std::isfinite(value) || value < 0.0) {
      return fail(fmt::format("{} must be a finite number >= 0, got {}", name, value));
    }
  }
  if (vignetting >= 1.0) return fail(fmt::format("vignetting must be < 1, got {}", vignetting));
  return true;
}

RenderOptions RenderOptions::Sharp() {
  RenderOptions o;
  o.blur_sigma_px = 0.0;
  o.vignetting = 0.0;
  o.noise = false;
  o.linear_response = true;
  return o;
}

struct Renderer::Impl {
  explicit Impl(datasets::TrueLens l) : lens(std::move(l)) {
    width = lens.width();
    height = lens.height();
    lattice.resize(static_cast<size_t>(width + 1) * (height + 1));
    lattice_valid.resize(lattice.size());
    for (int y = 0; y <= height; ++y) {
      for (int x = 0; x <= width; ++x) {
        Eigen::Vector3d ray;
        const size_t i = static_cast<size_t>(y) * (width + 1) + x;
        lattice_valid[i] = lens.Unproject({x - 0.5, y - 0.5}, &ray);
        lattice[i] = lattice_valid[i] ? ray : Eigen::Vector3d::UnitZ();
      }
    }
    centers.resize(static_cast<size_t>(width) * height);
    center_valid.resize(centers.size());
    radial.resize(centers.size());
    const Eigen::Vector2d mid(0.5 * (width - 1), 0.5 * (height - 1));
    const double corner2 = mid.squaredNorm();
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        Eigen::Vector3d ray;
        const size_t i = static_cast<size_t>(y) * width + x;
        center_valid[i] = lens.Unproject({double(x), double(y)}, &ray);
        centers[i] = center_valid[i] ? ray : Eigen::Vector3d::UnitZ();
        radial[i] = static_cast<float>((Eigen::Vector2d(x, y) - mid).squaredNorm() / corner2);
      }
    }
    tiles_x = (width + kTilePx - 1) / kTilePx;
    tiles_y = (height + kTilePx - 1) / kTilePx;
    tiles.resize(static_cast<size_t>(tiles_x) * tiles_y);
    for (int ty = 0; ty < tiles_y; ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        Tile& tile = tiles[static_cast<size_t>(ty) * tiles_x + tx];
        const int x0 = tx * kTilePx, x1 = std::min(width, x0 + kTilePx);
        const int y0 = ty * kTilePx, y1 = std::min(height, y0 + kTilePx);
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (int y = y0; y <= y1; ++y) {
          for (int x = x0; x <= x1; ++x) {
            const size_t i = static_cast<size_t>(y) * (width + 1) + x;
            if (lattice_valid[i]) sum += lattice[i];
          }
        }
        if (sum.squaredNorm() == 0.0) continue;
        tile.any_valid = true;
        tile.axis = sum.normalized();
        // The rays vary monotonically across a tile, so its lattice rays bound the cone; the
        // small margin covers the curvature between lattice points.
        double max_angle = 0.0;
        for (int y = y0; y <= y1; ++y) {
          for (int x = x0; x <= x1; ++x) {
            const size_t i = static_cast<size_t>(y) * (width + 1) + x;
            if (!lattice_valid[i]) continue;
            max_angle =
                std::max(max_angle, std::acos(std::clamp(tile.axis.dot(lattice[i]), -1.0, 1.0)));
          }
        }
        constexpr double kConeMargin = 1.02;
        tile.half_angle = max_angle * kConeMargin + 1e-6;
      }
    }
    encode_srgb.resize(kEncodeTableSize);
    encode_linear.resize(kEncodeTableSize);
    for (int i = 0; i < kEncodeTableSize; ++i) {
      const double v = static_cast<double>(i) / (kEncodeTableSize - 1);
      const double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
      encode_srgb[i] = static_cast<uint8_t>(std::lround(std::clamp(s, 0.0, 1.0) * 255.0));
      encode_linear[i] = static_cast<uint8_t>(std::lround(v * 255.0));
    }
  }

  // The ray through pixel position (x, y) (0-based pixel coordinates, inside the footprint of
  // pixel (px, py)), interpolated from the pixel's four corner rays.
  bool SubpixelRay(int px, int py, double fx, double fy, Eigen::Vector3d* ray) const {
    const size_t i00 = static_cast<size_t>(py) * (width + 1) + px;
    const size_t i10 = i00 + 1;
    const size_t i01 = i00 + width + 1;
    const size_t i11 = i01 + 1;
    if (!(lattice_valid[i00] && lattice_valid[i10] && lattice_valid[i01] && lattice_valid[i11])) {
      return lens.Unproject({px - 0.5 + fx, py - 0.5 + fy}, ray);
    }
    const Eigen::Vector3d r = (1 - fy) * ((1 - fx) * lattice[i00] + fx * lattice[i10]) +
                              fy * ((1 - fx) * lattice[i01] + fx * lattice[i11]);
    *ray = r.normalized();
    return true;
  }

  datasets::TrueLens lens;
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3d> lattice;  // rays at pixel corners, (width + 1) x (height + 1)
  std::vector<uint8_t> lattice_valid;
  std::vector<Eigen::Vector3d> centers;  // rays at pixel centres
  std::vector<uint8_t> center_valid;
  std::vector<float> radial;  // squared distance from the image centre / corner's
  int tiles_x = 0;
  int tiles_y = 0;
  std::vector<Tile> tiles;
  std::vector<uint8_t> encode_srgb;    // linear [0, 1] -> sRGB 8-bit
  std::vector<uint8_t> encode_linear;  // linear [0, 1] -> 8-bit
  mutable double max_interpolation_error_px = -1.0;
};

namespace {

// Shades one ray: the surface colour under the scene's light (linear RGB).
class Shader {
 public:
  Shader(const SceneGeometry& geometry, const LightFrame& light)
      : geometry_(geometry), scene_(geometry.scene()), light_(light) {}

  Eigen::Vector3d Trace(const Ray& ray, std::span<const int> candidates,
                        std::span<const int> shadow_balls, int* key) const {
    SurfaceHit hit;
    if (!geometry_.FirstHit(ray, kNearMm, kFarMm, candidates, &hit)) {
      *key = -1;
      return Eigen::Vector3d::Constant(kBackground).cwiseProduct(light_.color);
    }
    *key = hit.Key();
    return Shade(ray, hit, shadow_balls);
  }

 private:
  Eigen::Vector3d Albedo(const SurfaceHit& hit, const Eigen::Vector3d& p_camera) const {
    const Primitive& prim = geometry_.primitives()[hit.primitive];
    const Appearance& look = scene_.appearance;
    switch (prim.surface) {
      case Surface::kPlate:
        switch (hit.region) {
          case internal::kPaper:
            return look.paper;
          case internal::kInk:
            return look.ink;
          case internal::kBarePlate:
            return look.plate;
          default:
            return kPlateSideShade * look.plate;
        }
      case Surface::kTable: {
        const Eigen::Vector3d p_base = geometry_.base_T_camera() * p_camera;
        return WoodAlbedo(look, p_base.x(), p_base.y());
      }
      default:
        return prim.albedo;
    }
  }

  Eigen::Vector3d Shade(const Ray& ray, const SurfaceHit& hit,
                        std::span<const int> shadow_balls) const {
    const Eigen::Vector3d p = ray.At(hit.t);
    const Eigen::Vector3d& n = hit.normal;
    const Lighting& lighting = scene_.lighting;
    const Primitive& prim = geometry_.primitives()[hit.primitive];
    // Occlusion by nearby balls: a sphere's form factor for the ambient light, and a soft
    // shadow for the directional light.
    double ambient_visibility = 1.0;
    double sun_visibility = 1.0;
    for (const int index : shadow_balls) {
      if (index == hit.primitive) continue;
      const Sphere& s = geometry_.spheres()[geometry_.primitives()[index].shape];
      const Eigen::Vector3d to_center = s.center - p;
      const double d2 = to_center.squaredNorm();
      const double d = std::sqrt(d2);
      const double facing = n.dot(to_center) / d;
      if (facing > 0.0) {
        ambient_visibility *=
            1.0 -
            lighting.ball_shadows * std::min(kMaxBallOcclusion, s.radius * s.radius / d2 * facing);
      }
      const double along = to_center.dot(light_.toward_light);
      if (along > 0.0) {
        const double miss = (to_center - along * light_.toward_light).norm();
        const double lit =
            SmoothStep(kShadowUmbraRadii * s.radius, kShadowPenumbraRadii * s.radius, miss);
        sun_visibility *= 1.0 - lighting.ball_shadows * (1.0 - lit);
      }
    }
    const Eigen::Vector3d to_lamp = light_.lamp - p;
    const double lamp_d2 = to_lamp.squaredNorm();
    const Eigen::Vector3d lamp_dir = to_lamp / std::sqrt(lamp_d2);
    const double lamp_gain =
        lighting.lamp * lighting.lamp_reference_mm * lighting.lamp_reference_mm / lamp_d2;
    const double n_sun = std::max(0.0, n.dot(light_.toward_light));
    const double n_lamp = std::max(0.0, n.dot(lamp_dir));
    const double irradiance = lighting.ambient * ambient_visibility +
                              lighting.directional * n_sun * sun_visibility +
                              lamp_gain * n_lamp * sun_visibility;
    Eigen::Vector3d radiance = Albedo(hit, p) * irradiance;
    if (prim.surface == Surface::kBall) {
      // Soft highlights (Blinn-Phong) from both lights.
      const Eigen::Vector3d view = -ray.direction;
      const Eigen::Vector3d h_sun = (view + light_.toward_light).normalized();
      const Eigen::Vector3d h_lamp = (view + lamp_dir).normalized();
      const double highlight =
          lighting.directional * std::pow(std::max(0.0, n.dot(h_sun)), lighting.shininess) +
          lamp_gain * std::pow(std::max(0.0, n.dot(h_lamp)), lighting.shininess);
      radiance.array() += lighting.specular * highlight * sun_visibility;
    }
    return radiance.cwiseProduct(light_.color);
  }

  const SceneGeometry& geometry_;
  const Scene& scene_;
  const LightFrame& light_;
};

}  // namespace

Renderer::Renderer(datasets::TrueLens lens) : impl_(std::make_unique<Impl>(std::move(lens))) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

const datasets::TrueLens& Renderer::lens() const { return impl_->lens; }

double Renderer::MaxInterpolationErrorPx() const {
  const Impl& m = *impl_;
  if (m.max_interpolation_error_px >= 0.0) return m.max_interpolation_error_px;
  double worst = 0.0;
  for (int y = 0; y < m.height; y += kInterpolationProbeStridePx) {
    for (int x = 0; x < m.width; x += kInterpolationProbeStridePx) {
      for (const auto& [fx, fy] : {std::pair{0.5, 0.5}, {0.25, 0.75}, {0.875, 0.125}}) {
        Eigen::Vector3d ray;
        Eigen::Vector2d back;
        if (!m.SubpixelRay(x, y, fx, fy, &ray) || !m.lens.Project(ray, &back)) continue;
        worst = std::max(worst, (back - Eigen::Vector2d(x - 0.5 + fx, y - 0.5 + fy)).norm());
      }
    }
  }
  m.max_interpolation_error_px = worst;
  return worst;
}

RenderOutput Renderer::Render(const Scene& scene, const RenderOptions& options,
                              uint64_t noise_seed) const {
  std::string why;
  if (!options.IsValid(&why)) throw Error("render options: " + why);
  const Stopwatch stopwatch;
  const Impl& m = *impl_;
  const SceneGeometry geometry(scene);
  const Eigen::Isometry3d camera_T_base = geometry.base_T_camera().inverse();
  const LightFrame light{(camera_T_base.linear() * scene.lighting.toward_light_base).normalized(),
                         camera_T_base * scene.lighting.lamp_base_mm,
                         scene.lighting.tint_rgb * scene.lighting.level};
  const Shader shader(geometry, light);
  RenderStats stats;

  // Cull per tile: what a ray may hit, and which balls may shadow what it hits.
  std::vector<std::vector<int>> tile_hits(m.tiles.size());
  std::vector<std::vector<int>> tile_shadows(m.tiles.size());
  const std::vector<Primitive>& prims = geometry.primitives();
  for (size_t t = 0; t < m.tiles.size(); ++t) {
    if (!m.tiles[t].any_valid) continue;
    for (int i = 0; i < static_cast<int>(prims.size()); ++i) {
      const bool hit = ConeMeetsSphere(m.tiles[t], prims[i].bound);
      const bool shadow = prims[i].surface == Surface::kBall &&
                          ConeMeetsSphere(m.tiles[t], prims[i].occlusion_bound);
      if (hit || shadow) tile_hits[t].push_back(i);
      if (shadow) tile_shadows[t].push_back(i);
    }
  }
  auto tile_of = [&m](int x, int y) {
    return static_cast<size_t>(y / kTilePx) * m.tiles_x + x / kTilePx;
  };

  // Pass 1: one ray per pixel centre.
  const int w = m.width, h = m.height;
  cv::Mat linear(h, w, CV_32FC3);
  std::vector<int> keys(static_cast<size_t>(w) * h, -1);
  const int n = options.supersampling;
  const bool everywhere = !options.adaptive;
  for (int y = 0; y < h; ++y) {
    cv::Vec3f* row = linear.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (!m.center_valid[i]) {
        row[x] = cv::Vec3f(0, 0, 0);
        keys[i] = -2;
        continue;
      }
      if (everywhere && n > 1) continue;
      const size_t t = tile_of(x, y);
      int key = -1;
      const Eigen::Vector3d c = shader.Trace({Eigen::Vector3d::Zero(), m.centers[i]}, tile_hits[t],
                                             tile_shadows[t], &key);
      ++stats.rays;
      keys[i] = key;
      row[x] = cv::Vec3f(static_cast<float>(c.x()), static_cast<float>(c.y()),
                         static_cast<float>(c.z()));
    }
  }

  // The plate is primitive 0; its printed regions are paper and ink.
  const int paper_key = internal::kPaper;
  const int ink_key = internal::kInk;
  auto CheckerOnly = [&](const std::vector<int>& k, int x, int y) {
    for (int yy = std::max(0, y - 1); yy <= std::min(h - 1, y + 1); ++yy) {
      for (int xx = std::max(0, x - 1); xx <= std::min(w - 1, x + 1); ++xx) {
        const int key = k[static_cast<size_t>(yy) * w + xx];
        if (key != paper_key && key != ink_key) return false;
      }
    }
    return true;
  };
  const Eigen::Isometry3d& camera_T_board = geometry.camera_T_board();
  const Eigen::Vector3d board_normal = camera_T_board.linear().col(2);
  const double board_offset = board_normal.dot(camera_T_board.translation());
  const Eigen::Isometry3d board_T_camera = camera_T_board.inverse();
  const cell::Board& board = scene.cell.board;
  const Eigen::Vector2d paper_lo = board.MinCorner(), paper_hi = board.MaxCorner();
  const Eigen::Vector3d& paper = scene.appearance.paper;
  const Eigen::Vector3d& ink = scene.appearance.ink;
  auto AnalyticChecker = [&](int x, int y, cv::Vec3f* value) {
    std::array<Eigen::Vector2d, 4> quad;
    // Corners in order around the pixel: (0,0), (1,0), (1,1), (0,1).
    const std::array<std::pair<int, int>, 4> corners = {std::pair{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int c = 0; c < 4; ++c) {
      const size_t li = static_cast<size_t>(y + corners[c].second) * (w + 1) + x + corners[c].first;
      if (!m.lattice_valid[li]) return false;
      const Eigen::Vector3d& d = m.lattice[li];
      const double denom = board_normal.dot(d);
      if (denom == 0.0) return false;
      const double t_hit = board_offset / denom;
      if (!(t_hit > kNearMm)) return false;
      quad[c] = (board_T_camera * (t_hit * d)).head<2>();
      if ((quad[c].array() < paper_lo.array()).any() ||
          (quad[c].array() > paper_hi.array()).any()) {
        return false;
      }
    }
    const double a = InkFraction(quad, board);
    const size_t i = static_cast<size_t>(y) * w + x;
    const Eigen::Vector3d& centre_albedo = keys[i] == ink_key ? ink : paper;
    const Eigen::Vector3d mix = a * ink + (1.0 - a) * paper;
    for (int ch = 0; ch < 3; ++ch) {
      (*value)[ch] = static_cast<float>((*value)[ch] * (mix[ch] / centre_albedo[ch]));
    }
    return true;
  };

  // Pass 2: where the 3x3 neighbourhood is not uniform, the exact checker box filter between
  // squares, N x N jittered rays elsewhere.
  if (n > 1) {
    const double inv_n = 1.0 / n;
    for (int y = 0; y < h; ++y) {
      cv::Vec3f* row = linear.ptr<cv::Vec3f>(y);
      for (int x = 0; x < w; ++x) {
        const size_t i = static_cast<size_t>(y) * w + x;
        if (keys[i] == -2) continue;
        bool uniform = !everywhere;
        for (int dy = -1; dy <= 1 && uniform; ++dy) {
          const int yy = y + dy;
          if (yy < 0 || yy >= h) continue;
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx;
            if (xx < 0 || xx >= w) continue;
            if (keys[static_cast<size_t>(yy) * w + xx] != keys[i]) {
              uniform = false;
              break;
            }
          }
        }
        if (uniform) continue;
        // Between black and white squares only: the box filter in closed form.
        if (!everywhere && CheckerOnly(keys, x, y) && AnalyticChecker(x, y, &row[x])) {
          ++stats.analytic_pixels;
          continue;
        }
        const size_t t = tile_of(x, y);
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        int count = 0;
        for (int sy = 0; sy < n; ++sy) {
          for (int sx = 0; sx < n; ++sx) {
            // Stratified jitter, a fixed function of the pixel: the expected coverage of any
            // edge is exact (no quantisation bias for edges parallel to the pixel grid).
            const uint64_t bits = internal::Hash2(i, static_cast<uint64_t>(sy * n + sx));
            const double fx = (sx + internal::UnitFromBits(bits)) * inv_n;
            const double fy = (sy + internal::UnitFromBits(internal::Mix64(bits))) * inv_n;
            Eigen::Vector3d ray;
            if (!m.SubpixelRay(x, y, fx, fy, &ray)) continue;
            int key = -1;
            sum +=
                shader.Trace({Eigen::Vector3d::Zero(), ray}, tile_hits[t], tile_shadows[t], &key);
            ++count;
          }
        }
        stats.rays += count;
        ++stats.supersampled_pixels;
        if (count > 0) sum /= count;
        row[x] = cv::Vec3f(static_cast<float>(sum.x()), static_cast<float>(sum.y()),
                           static_cast<float>(sum.z()));
      }
    }
  }

  // The camera: vignetting, defocus, gain, noise, sRGB encoding. cv::Mat channels are stored
  // R, G, B here and swapped on output.
  if (options.vignetting > 0.0) {
    for (int y = 0; y < h; ++y) {
      cv::Vec3f* row = linear.ptr<cv::Vec3f>(y);
      for (int x = 0; x < w; ++x) {
        const float q = m.radial[static_cast<size_t>(y) * w + x];
        const float v = 1.0f - static_cast<float>(options.vignetting) * q;
        row[x] *= v;
      }
    }
  }
  if (options.blur_sigma_px > 0.0) {
    cv::GaussianBlur(linear, linear, cv::Size(0, 0), options.blur_sigma_px, options.blur_sigma_px,
                     cv::BORDER_REFLECT);
  }
  cv::Mat image(h, w, CV_8UC3);
  const double read2 = options.read_noise * options.read_noise;
  const double shot2 = options.shot_noise * options.shot_noise;
  const uint64_t noise_key = internal::Mix64(noise_seed);
  const std::vector<uint8_t>& encode = options.linear_response ? m.encode_linear : m.encode_srgb;
  for (int y = 0; y < h; ++y) {
    const cv::Vec3f* in = linear.ptr<cv::Vec3f>(y);
    cv::Vec3b* out = image.ptr<cv::Vec3b>(y);
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        double v = std::max(0.0, static_cast<double>(in[x][c]) * options.gain);
        if (options.noise) {
          const uint64_t counter = (static_cast<uint64_t>(y) * w + x) * 3 + c;
          v += std::sqrt(read2 + shot2 * v) *
               internal::ApproxGaussian(internal::Hash2(noise_key, counter));
        }
        const double clamped = std::clamp(v, 0.0, 1.0);
        out[x][2 - c] = encode[static_cast<int>(clamped * (kEncodeTableSize - 1) + 0.5)];
      }
    }
  }
  stats.time_s = stopwatch.ElapsedSeconds();
  return {image, stats};
}

}  // namespace pickplace::sim
