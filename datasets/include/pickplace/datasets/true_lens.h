// The lens a synthetic dataset was rendered with: a camera model plus an optional smooth radial
// residual that no fitted model of the same family can express exactly (the learned radial
// correction needs a residual to exist). The residual displaces each pixel radially about
// `center_px`:
//   r' = r + amplitude_px * sin(2 pi r / period_px),
// where r is the distance of the model's pixel from the centre. It is zero at the centre and
// invertible while 2 pi amplitude_px / period_px < 1.
#pragma once

#include <Eigen/Core>
#include <string>

#include "pickplace/camera/camera.h"

namespace pickplace::datasets {

struct LensResidual {
  double amplitude_px = 0.0;  // peak radial displacement [px]; 0 disables the residual
  double period_px = 300.0;   // radial period of the ripple [px]
  Eigen::Vector2d center_px = Eigen::Vector2d::Zero();  // centre of the displacement [px]

  bool IsZero() const { return amplitude_px == 0.0; }
  // False (with the reason) for non-finite values, a non-positive period, or a displacement that
  // is not invertible (2 pi amplitude / period >= 1).
  bool IsValid(std::string* why) const;
  // A residual centred on the image centre of a width x height image.
  static LensResidual Centered(int width_px, int height_px, double amplitude_px, double period_px);
};

class TrueLens {
 public:
  // Throws pickplace::Error when the residual is invalid.
  explicit TrueLens(camera::Camera camera, LensResidual residual = {});

  // The model's projection followed by the residual; false outside the model's domain.
  bool Project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* pixel) const;
  // The residual's inverse (a few Newton steps) followed by the model's unprojection.
  bool Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const;
  bool IsInImage(const Eigen::Vector2d& pixel, double border_px = 0.0) const {
    return camera_.IsInImage(pixel, border_px);
  }

  const camera::Camera& camera() const { return camera_; }
  const LensResidual& residual() const { return residual_; }
  int width() const { return camera_.width(); }
  int height() const { return camera_.height(); }

 private:
  camera::Camera camera_;
  LensResidual residual_;
};

}  // namespace pickplace::datasets
