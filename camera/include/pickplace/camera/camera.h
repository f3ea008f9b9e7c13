// A camera at run time: a model chosen by type (from a file or the command line), its
// parameters, and the image size. Solvers and the renderer's inner loops call Visit() once to get
// the concrete model and then run its inlined maths; everything else uses Project / Unproject.
//
// Conventions: pixels are 0-based (the centre of the top-left pixel is (0, 0), as in OpenCV); the
// camera frame has x right, y down, z forward; lengths in mm (any unit works: the models only see
// directions).
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <utility>

#include "pickplace/camera/camera_model_type.h"
#include "pickplace/camera/camera_models.h"

namespace pickplace::camera {

class Camera {
 public:
  // Throws pickplace::Error when the size is not positive, `params` has the wrong length (the
  // message lists the model's parameter names), a parameter is not finite, or the model rejects
  // the parameters (e.g. fx <= 0); the message names the parameter and its value.
  Camera(CameraModelType type, int width_px, int height_px, Eigen::VectorXd params);
  // From a concrete model, e.g. the result of a solver working on KannalaBrandt4<double>.
  template <typename Model>
  Camera(const Model& model, int width_px, int height_px)
      : Camera(Model::kType, width_px, height_px, Eigen::VectorXd(model.params())) {}

  CameraModelType type() const { return type_; }
  std::string_view model_name() const { return CameraModelName(type_); }
  int width() const { return width_px_; }
  int height() const { return height_px_; }
  const Eigen::VectorXd& params() const { return params_; }
  int num_params() const { return static_cast<int>(params_.size()); }
  const char* ParamName(int i) const;
  // Largest valid angle between a ray and the optical axis for these parameters [rad].
  double MaxIncidenceAngle() const;

  // Pixel of a point in the camera frame; false when it is outside the model's valid field of
  // view (the pixel may then still be written). Being in the image is a separate question.
  bool Project(const Eigen::Vector3d& p_camera, Eigen::Vector2d* pixel) const;
  // Unit-norm ray through a pixel; false when the pixel has no valid ray.
  bool Unproject(const Eigen::Vector2d& pixel, Eigen::Vector3d* ray) const;
  // True when the pixel lies on the image, whose edges are at -0.5 and width - 0.5 (resp.
  // height - 0.5), at least `border_px` inside them.
  bool IsInImage(const Eigen::Vector2d& pixel, double border_px = 0.0) const;

  // Calls f(const Model<double>&) with the concrete model and returns its result.
  template <typename F>
  decltype(auto) Visit(F&& f) const {
    return std::visit(std::forward<F>(f), model_);
  }

  // "kb4 800x600: fx=270.1 fy=... ": for logs and reports.
  std::string ToString() const;

 private:
  CameraModelType type_;
  int width_px_;
  int height_px_;
  Eigen::VectorXd params_;
  CameraModels::Variant<double> model_;
};

// Largest image side a camera may have [px] (16K video is 15360 wide).
inline constexpr int kMaxImageSidePx = 20000;

// Whether the camera can stand for a lens over its whole image, the check a camera read from a
// file must pass: an image side of at most kMaxImageSidePx, the optical axis (principal point)
// inside the image, and along lines from it to the image's corners and edge midpoints every
// pixel has a ray, the angle from the axis grows strictly outwards (the projection does not fold
// back), projecting the ray returns the pixel, and the image spans at least a degree from the
// axis. False with the first problem (naming the pixel and the angle) in *why.
bool CoversImage(const Camera& camera, std::string* why);

}  // namespace pickplace::camera
