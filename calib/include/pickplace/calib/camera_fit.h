// Fits one camera model to another: the target model's parameters that best reproduce the source
// camera's pixels for the same rays, by least squares over a dense pixel grid of the image. This
// converts a calibration between models (MATLAB's Scaramuzza lens to OpenCV's kb4, for
// config/lab_camera_kb4.yaml) and measures how well one model can express another.
#pragma once

#include <string>

#include "pickplace/camera/camera.h"

namespace pickplace::calib {

struct CameraFitOptions {
  // Spacing of the pixel grid the fit uses, covering the whole image edge to edge [px].
  double grid_step_px = 4.0;
  // Spacing of the grid the summary's errors are measured on [px]; 1 = every pixel.
  double evaluation_step_px = 1.0;
  // Levenberg-Marquardt iterations; the fits here converge in 10-30.
  int max_iterations = 200;
  // Relative cost change at which the solver stops; the fit is then converged to rounding.
  double function_tolerance = 1e-15;

  bool IsValid(std::string* why) const;
};

struct CameraFitSummary {
  enum class Termination {
    kConverged,      // the solver converged
    kNoConvergence,  // iterations ran out; the result is the best found
    kFailed,         // no usable fit (the target cannot see the whole image, or the solver failed)
  };
  Termination termination = Termination::kFailed;
  std::string message;
  int num_samples = 0;        // grid pixels the fit used
  int iterations = 0;         // solver iterations
  int num_evaluated = 0;      // pixels the errors below were measured on
  double rms_error_px = 0.0;  // RMS over the evaluation grid of |target(ray) - source pixel|
  double max_error_px = 0.0;  // largest such error
  double time_s = 0.0;        // wall time of the fit and the evaluation

  bool IsUsable() const { return termination != Termination::kFailed; }
  // "kb4 fit to scaramuzza: converged in 14 iterations, RMS 0.0123 px, max 0.0456 px over
  // 480000 pixels (0.21 s)".
  std::string BriefReport() const;
};

// The camera of model `target` closest to `source` (same image size). Throws pickplace::Error for
// invalid options; an unusable fit is reported in the summary (termination kFailed) and the
// returned camera is then the initial guess.
camera::Camera FitCameraModel(const camera::Camera& source, camera::CameraModelType target,
                              const CameraFitOptions& options, CameraFitSummary* summary);

}  // namespace pickplace::calib
