// The localization table: base-frame localization error of held-out balls on every corner
// intersection (twin, lab camera, lens residual, 0.3 px corners), one row per stage, pooled over
// seeds, and the error versus image radius (the seed's Fig. 13 as numbers). Ball centroids come
// from rendered images and vision::BallDetector ("detected"), or from the truth plus Gaussian noise
// ("simulated", for comparison); both tables by default.
//
//   registration_table [--seeds N] [--first-seed S] [--model kb4] [--residual-px A]
//                      [--centroids both|detected|simulated] [--json]
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "pickplace/core/error.h"
#include "pickplace/core/stopwatch.h"
#include "pickplace/testing/registration_twin_data.h"
#include "pickplace/testing/registration_twin_detection.h"

namespace {

using namespace pickplace;

constexpr double kRadiusBinPx = 50.0;  // width of the error-vs-radius bins [px]

nlohmann::json CountsJson(const testing::DetectionCounts& c) {
  return {{"images", c.images},
          {"known", c.known},
          {"detected", c.detected},
          {"ambiguous", c.ambiguous}};
}

void Add(testing::DetectionCounts* sum, const testing::DetectionCounts& c) {
  sum->images += c.images;
  sum->known += c.known;
  sum->detected += c.detected;
  sum->ambiguous += c.ambiguous;
}

// Runs the pipeline on `seeds` data sets and prints (or returns as JSON) one table.
nlohmann::json RunTable(const testing::TwinDataOptions& options, const std::string& label,
                        int seeds, uint64_t first_seed, const std::string& model, bool json) {
  const camera::CameraModelType type = camera::ParseCameraModelType(model);
  std::vector<std::string> names;
  std::vector<std::vector<double>> pooled;
  std::vector<double> worst_max;
  // radius bin -> per row errors
  std::vector<std::vector<std::vector<double>>> by_radius;
  int train = 0, test = 0;
  testing::DetectionCounts grid, gripper;
  double refine_time = 0.0;
  // |refined - calibrated| / calibration sigma of the worst parameter, with and without the prior
  std::vector<double> intrinsic_shift, intrinsic_shift_no_prior;
  const Stopwatch watch;
  for (int k = 0; k < seeds; ++k) {
    const testing::PipelineResult r = testing::RunPipeline(options, first_seed + k, type);
    if (!r.failure.empty()) throw Error(fmt::format("seed {}: {}", first_seed + k, r.failure));
    if (names.empty()) {
      for (const auto& row : r.rows) names.push_back(row.name);
      pooled.resize(names.size());
      worst_max.assign(names.size(), 0.0);
    }
    train += r.train_balls;
    test += static_cast<int>(r.test_balls.size());
    Add(&grid, r.grid_counts);
    Add(&gripper, r.gripper_counts);
    refine_time += r.correction.time_s;
    const camera::Camera& cam = r.final_cell->camera;
    auto shift = [&](const camera::Camera& refined) {
      double worst = 0.0;
      for (int i = 0; i < refined.num_params(); ++i) {
        const double var = r.calibration.param_covariance(i, i);
        if (var > 0.0)
          worst = std::max(
              worst, std::abs(refined.params()[i] - r.calibration.params[i]) / std::sqrt(var));
      }
      return worst;
    };
    intrinsic_shift.push_back(shift(cam));
    intrinsic_shift_no_prior.push_back(shift(*r.without_prior_camera));
    const Eigen::Vector2d centre(0.5 * (cam.width() - 1), 0.5 * (cam.height() - 1));
    for (size_t i = 0; i < r.rows.size(); ++i) {
      const testing::ErrorStats s = testing::Stats(r.rows[i].errors_mm);
      worst_max[i] = std::max(worst_max[i], s.max_mm);
      for (size_t b = 0; b < r.test_balls.size(); ++b) {
        const double e = r.rows[i].errors_mm[b];
        pooled[i].push_back(e);
        const int bin =
            static_cast<int>((r.test_balls[b].silhouette_px - centre).norm() / kRadiusBinPx);
        if (static_cast<int>(by_radius.size()) <= bin) by_radius.resize(bin + 1);
        by_radius[bin].resize(names.size());
        by_radius[bin][i].push_back(e);
      }
    }
  }
  nlohmann::json out;
  out["centroids"] = label;
  out["seeds"] = seeds;
  out["model"] = model;
  out["residual_px"] = options.residual_amplitude_px;
  out["corner_noise_px"] = options.corner_noise_px;
  if (!options.ball_finder) out["ball_noise_px"] = options.ball_noise_px;
  out["train_balls"] = train;
  out["test_balls"] = test;
  out["grid_balls"] = CountsJson(grid);
  out["gripper_balls"] = CountsJson(gripper);
  const std::string centroids =
      options.ball_finder ? std::string("detected by vision::BallDetector in rendered images")
                          : fmt::format("simulated: truth + {} px noise", options.ball_noise_px);
  if (!json) {
    fmt::print(
        "## Centroids {}\n\nLocalization of held-out balls on the board's corner intersections "
        "(twin, {} seeds, {} fitted, residual {} px, corners {} px; {} training and {} test "
        "balls in all)\n",
        centroids, seeds, model, options.residual_amplitude_px, options.corner_noise_px, train,
        test);
    fmt::print(
        "balls found: grid {} of {} in {} images ({} ambiguous), held in the gripper {} of {} in "
        "{} images ({} ambiguous)\n\n",
        grid.detected, grid.known, grid.images, grid.ambiguous, gripper.detected, gripper.known,
        gripper.images, gripper.ambiguous);
    fmt::print("| stage | mean [mm] | p95 [mm] | max [mm] |\n|---|---|---|---|\n");
  }
  for (size_t i = 0; i < names.size(); ++i) {
    const testing::ErrorStats s = testing::Stats(pooled[i]);
    out["rows"].push_back(
        {{"stage", names[i]}, {"mean_mm", s.mean_mm}, {"p95_mm", s.p95_mm}, {"max_mm", s.max_mm}});
    if (!json)
      fmt::print("| {} | {:.3f} | {:.3f} | {:.3f} |\n", names[i], s.mean_mm, s.p95_mm, s.max_mm);
  }
  if (!json) {
    fmt::print(
        "\nError versus image radius (distance of the ball's image from the image centre), "
        "mean / max [mm]\n\n| radius [px] | balls |");
    for (const std::string& n : names) fmt::print(" {} |", n);
    std::string rule = "\n|---|---|";
    for (size_t i = 0; i < names.size(); ++i) rule += "---|";
    fmt::print("{}\n", rule);
  }
  for (size_t bin = 0; bin < by_radius.size(); ++bin) {
    if (by_radius[bin].empty() || by_radius[bin][0].empty()) continue;
    nlohmann::json j = {{"radius_min_px", bin * kRadiusBinPx},
                        {"radius_max_px", (bin + 1) * kRadiusBinPx},
                        {"balls", by_radius[bin][0].size()}};
    if (!json)
      fmt::print("| {:.0f}-{:.0f} | {} |", bin * kRadiusBinPx, (bin + 1) * kRadiusBinPx,
                 by_radius[bin][0].size());
    for (size_t i = 0; i < names.size(); ++i) {
      const testing::ErrorStats s = testing::Stats(by_radius[bin][i]);
      j["mean_mm"].push_back(s.mean_mm);
      j["max_mm"].push_back(s.max_mm);
      if (!json) fmt::print(" {:.3f} / {:.3f} |", s.mean_mm, s.max_mm);
    }
    if (!json) fmt::print("\n");
    out["error_vs_radius"].push_back(j);
  }
  const double worst_shift = *std::max_element(intrinsic_shift.begin(), intrinsic_shift.end());
  out["worst_max_mm"] = worst_max;
  out["max_intrinsic_shift_sigmas"] = worst_shift;
  const double worst_shift_no_prior =
      *std::max_element(intrinsic_shift_no_prior.begin(), intrinsic_shift_no_prior.end());
  out["max_intrinsic_shift_sigmas_no_prior"] = worst_shift_no_prior;
  out["time_s"] = watch.ElapsedSeconds();
  out["mean_refine_time_s"] = refine_time / seeds;
  if (!json) {
    fmt::print("\nworst seed's max [mm]:");
    for (size_t i = 0; i < names.size(); ++i) fmt::print(" {:.3f}", worst_max[i]);
    fmt::print(
        "\nlargest intrinsics move of the refinement: {:.2f} calibration sigmas with the prior, "
        "{:.2f} without (worst parameter, worst seed)\njoint refinement with correction: {:.2f} s "
        "per seed; total {:.1f} s\n\n",
        worst_shift, worst_shift_no_prior, refine_time / seeds, watch.ElapsedSeconds());
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("The localization table on the twin");
  int seeds = 5;
  uint64_t first_seed = 1;
  std::string model = "kb4";
  std::string centroids = "both";
  bool json = false;
  testing::TwinDataOptions options;
  app.add_option("--seeds", seeds, "Twin data sets (each: its own noise, arm poses, calibration)")
      ->capture_default_str();
  app.add_option("--first-seed", first_seed)->capture_default_str();
  app.add_option("--model", model, "Camera model fitted by the calibration")->capture_default_str();
  app.add_option("--residual-px", options.residual_amplitude_px,
                 "Amplitude of the lens residual the model cannot express [px]")
      ->capture_default_str();
  app.add_option("--centroids", centroids,
                 "Ball centroids: detected (rendered images, the real detector), simulated "
                 "(truth + noise) or both")
      ->check(CLI::IsMember({"both", "detected", "simulated"}))
      ->capture_default_str();
  app.add_option("--ball-noise-px", options.ball_noise_px, "Simulated centroid noise [px]")
      ->capture_default_str();
  app.add_option("--gripper-poses", options.gripper_poses, "Arm poses holding a ball")
      ->capture_default_str();
  app.add_option("--gripper-visible", options.gripper.min_visible_fraction,
                 "Least visible fraction of the held ball for a pose to be used")
      ->capture_default_str();
  app.add_flag("--json", json, "Print one JSON document");
  CLI11_PARSE(app, argc, argv);
  try {
    nlohmann::json out = nlohmann::json::array();
    if (centroids != "detected")
      out.push_back(RunTable(options, "simulated", seeds, first_seed, model, json));
    if (centroids != "simulated") {
      testing::TwinDataOptions detected = options;
      const testing::TwinData probe(options, first_seed);
      detected.ball_finder = testing::DetectorBallFinder(probe.true_cell());
      out.push_back(RunTable(detected, "detected", seeds, first_seed, model, json));
    }
    if (json) std::cout << out.dump(2) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "registration_table: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
