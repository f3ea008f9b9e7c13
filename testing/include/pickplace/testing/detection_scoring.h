// Scoring ball detections against the twin's exact truth; shared by the detector's tests and the
// detection benchmark command (benchmarks/vision/detection_evaluation.cc).
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "pickplace/datasets/dataset.h"
#include "pickplace/vision/ball_detector.h"

namespace pickplace::testing {

// A detection matches a truth ball when its centre is within this fraction of its radius of the
// ball's silhouette centre.
inline constexpr double kMatchRadiusFraction = 0.5;
// The goals cover balls at least this visible.
inline constexpr double kRequiredVisibleFraction = 0.75;
// A ball is complete (nothing hidden) above this visible fraction.
inline constexpr double kCompleteVisibleFraction = 0.999;
// Centre errors above this are listed [px].
inline constexpr double kLargeErrorPx = 1.0;

struct SceneScore {
  int required = 0;            // truth balls at least kRequiredVisibleFraction visible
  int found = 0;               // of those, matched by a detection
  int detections = 0;          // all detections
  int false_detections = 0;    // detections matching no truth ball at all
  int wrong_color = 0;         // matched required balls with the wrong colour
  int wrong_region = 0;        // matched required balls with the wrong on/off-board call
  int off_board_required = 0;  // required balls off the board (truth)
  int off_board_found = 0;     // of those, matched by a detection
  std::vector<double> off_board_errors_px;  // centre error of the matched ones [px]
  std::vector<double> errors_px;            // centre error of matched required balls [px]
  std::vector<double> complete_errors_px;   // ... of those fully visible
  std::vector<double> partial_errors_px;    // ... of those partly hidden
  // Partly hidden balls: distance of the detected centre from the visible part's centroid, and of
  // the full silhouette centre from it (what a blob centroid would be off by) [px].
  std::vector<double> partial_visible_errors_px;
  std::vector<double> partial_visible_offsets_px;
  std::vector<double> radius_ratios;      // fitted / expected radius of matched required balls
  std::vector<double> fill_ratios;        // blob area / fitted circle's area, matched required
  std::vector<double> outline_fractions;  // outline fraction of matched required balls
  std::vector<double> edge_fractions;     // edge fraction of matched required balls
  std::vector<double> chromas;            // median-colour chroma of matched required balls
  std::vector<double> color_distances;    // ... their distance to the nearest shade [sigmas]
  // Measured / true radius of matched required balls (measured sizes only).
  std::vector<double> radius_mm_ratios;
  std::vector<int> chroma_classes;        // ... and their true class (index into the classes)
  std::vector<std::string> problems;      // one line per miss, false detection, wrong call
  std::vector<std::string> large_errors;  // one line per centre error above kLargeErrorPx

  void Add(const SceneScore& other) {
    required += other.required;
    found += other.found;
    detections += other.detections;
    false_detections += other.false_detections;
    wrong_color += other.wrong_color;
    wrong_region += other.wrong_region;
    off_board_required += other.off_board_required;
    off_board_found += other.off_board_found;
    auto append = [](std::vector<double>& a, const std::vector<double>& b) {
      a.insert(a.end(), b.begin(), b.end());
    };
    append(errors_px, other.errors_px);
    append(off_board_errors_px, other.off_board_errors_px);
    append(complete_errors_px, other.complete_errors_px);
    append(partial_errors_px, other.partial_errors_px);
    append(partial_visible_errors_px, other.partial_visible_errors_px);
    append(partial_visible_offsets_px, other.partial_visible_offsets_px);
    append(radius_ratios, other.radius_ratios);
    append(fill_ratios, other.fill_ratios);
    append(outline_fractions, other.outline_fractions);
    append(edge_fractions, other.edge_fractions);
    append(chromas, other.chromas);
    append(color_distances, other.color_distances);
    append(radius_mm_ratios, other.radius_mm_ratios);
    chroma_classes.insert(chroma_classes.end(), other.chroma_classes.begin(),
                          other.chroma_classes.end());
    problems.insert(problems.end(), other.problems.begin(), other.problems.end());
    large_errors.insert(large_errors.end(), other.large_errors.begin(), other.large_errors.end());
  }
};

inline double FillRatio(const vision::DetectedBall& b) {
  return b.area_px / (std::numbers::pi * b.radius_px * b.radius_px);
}

inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}

inline SceneScore ScoreDetections(const datasets::ImageTruth& truth,
                                  const vision::BallDetectionResult& result,
                                  const vision::ColorClasses& classes, const std::string& label) {
  SceneScore score;
  score.detections = static_cast<int>(result.balls.size());
  std::vector<char> used(result.balls.size(), 0);
  for (size_t t = 0; t < truth.balls.size(); ++t) {
    const datasets::BallTruth& ball = truth.balls[t];
    const bool required = ball.visible_fraction >= kRequiredVisibleFraction;
    score.required += required;
    score.off_board_required += required && !ball.on_board;
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t d = 0; d < result.balls.size(); ++d) {
      const vision::DetectedBall& det = result.balls[d];
      const double dist = (det.center_px - ball.silhouette_px).norm();
      if (!used[d] && dist < kMatchRadiusFraction * det.radius_px && dist < best_d) {
        best_d = dist;
        best = static_cast<int>(d);
      }
    }
    if (best < 0) {
      if (required) {
        score.problems.push_back(fmt::format(
            "{}: missed {} ball at ({:.1f}, {:.1f}), {:.0f}% visible", label, ball.color,
            ball.silhouette_px.x(), ball.silhouette_px.y(), 100 * ball.visible_fraction));
      }
      continue;
    }
    used[best] = 1;
    if (!required) continue;
    ++score.found;
    const vision::DetectedBall& det = result.balls[best];
    if (classes.Name(det.color) != ball.color) {
      ++score.wrong_color;
      score.problems.push_back(fmt::format("{}: {} ball at ({:.1f}, {:.1f}) called {}", label,
                                           ball.color, ball.silhouette_px.x(),
                                           ball.silhouette_px.y(), classes.Name(det.color)));
    }
    if (det.region != vision::BallRegion::kUnknown &&
        (det.region == vision::BallRegion::kOnBoard) != ball.on_board) {
      ++score.wrong_region;
      score.problems.push_back(fmt::format(
          "{}: {} ball at ({:.1f}, {:.1f}) called {}", label, ball.color, ball.silhouette_px.x(),
          ball.silhouette_px.y(), vision::BallRegionName(det.region)));
    }
    if (best_d > kLargeErrorPx) {
      score.large_errors.push_back(
          fmt::format("{}: {} ball at ({:.1f}, {:.1f}), {:.0f}% visible: centre off by {:.2f} px{}",
                      label, ball.color, ball.silhouette_px.x(), ball.silhouette_px.y(),
                      100 * ball.visible_fraction, best_d, det.split ? " (split)" : ""));
    }
    score.errors_px.push_back(best_d);
    if (!ball.on_board) {
      ++score.off_board_found;
      score.off_board_errors_px.push_back(best_d);
    }
    score.fill_ratios.push_back(FillRatio(det));
    score.outline_fractions.push_back(det.outline_fraction);
    score.edge_fractions.push_back(det.edge_fraction);
    score.chromas.push_back(det.chroma);
    score.color_distances.push_back(det.color_distance);
    if (det.radius_mm > 0.0 && !det.radius_fixed) {
      score.radius_mm_ratios.push_back(det.radius_mm / ball.radius_mm);
    }
    score.chroma_classes.push_back(classes.Find(ball.color));
    if (det.expected_radius_px > 0.0) {
      score.radius_ratios.push_back(det.radius_px / det.expected_radius_px);
    }
    if (ball.visible_fraction >= kCompleteVisibleFraction) {
      score.complete_errors_px.push_back(best_d);
    } else {
      score.partial_errors_px.push_back(best_d);
      score.partial_visible_errors_px.push_back(
          (det.center_px - ball.visible_silhouette_px).norm());
      score.partial_visible_offsets_px.push_back(
          (ball.silhouette_px - ball.visible_silhouette_px).norm());
    }
  }
  for (size_t d = 0; d < result.balls.size(); ++d) {
    if (used[d]) continue;
    ++score.false_detections;
    const vision::DetectedBall& det = result.balls[d];
    score.problems.push_back(fmt::format(
        "{}: false {} ball at ({:.1f}, {:.1f}) r {:.1f} px ({:.1f} mm, {}), LCh ({:.1f}, {:.1f}, "
        "{:.1f}), "
        "distance {:.2f}, outline {:.2f}, edges {:.2f}",
        label, classes.Name(det.color), det.center_px.x(), det.center_px.y(), det.radius_px,
        det.radius_mm, vision::BallRegionName(det.region), det.lch.lightness, det.lch.chroma,
        det.lch.hue_deg, det.color_distance, det.outline_fraction, det.edge_fraction));
  }
  return score;
}

}  // namespace pickplace::testing
