// The calibration section, from `pickplace calibrate --report`: per-image errors with the
// rejection threshold (the seed's Fig. 6), residual vectors over the image, their histogram,
// error against distance from the image centre, the projection uncertainty map, the
// cross-validation difference map, the board poses in 3D (Figs. 7 and 8) and what was rejected.
#include <fmt/format.h>

#include <cmath>

#include "internal/html.h"
#include "internal/json_fields.h"
#include "internal/section.h"
#include "internal/statistics.h"

namespace pickplace::report::internal {
namespace {

// Bins of the residual histogram and of error against radius.
constexpr int kHistogramBins = 24;
constexpr int kRadiusBins = 10;

// The model's parameters with their standard deviations.
std::string ParametersTable(const JsonField& doc) {
  Table t({"parameter", "value", "&sigma;"});
  if (const auto params = doc.Find("parameters")) {
    const auto sigmas = doc.Find("parameter_sigmas");
    for (const auto& [name, value] : params->json().items()) {
      const double v = (*params)[name].AsDouble();
      const double s = sigmas && sigmas->Has(name) ? (*sigmas)[name].AsDouble() : std::nan("");
      t.Row({Escape(name), fmt::format("{:.8g}", v),
             std::isfinite(s) ? (s > 0.0 ? fmt::format("{:.3g}", s) : "fixed") : "\u2013"});
    }
  }
  return t.Html();
}

// A grid map (uncertainty or cross-validation difference) as data and a numbers table.
nlohmann::json GridJson(const JsonField& grid, std::string_view values_key, std::string* table) {
  const int cols = grid["grid_cols"].AsInt();
  const int rows = grid["grid_rows"].AsInt();
  if (cols < 1 || rows < 1) grid["grid_cols"].Fail("the grid must have at least one cell");
  const std::vector<double> v = grid[values_key].AsDoubles(cols * rows, true);
  nlohmann::json values = nlohmann::json::array();
  for (double x : v) values.push_back(std::isfinite(x) ? nlohmann::json(x) : nullptr);
  nlohmann::json region = nlohmann::json::array();
  if (const auto r = grid.Find("in_board_region")) {
    if (r->ArraySize() != static_cast<size_t>(cols * rows))
      r->Fail(fmt::format("must have {} flags, got {}", cols * rows, r->ArraySize()));
    for (size_t i = 0; i < r->ArraySize(); ++i) region.push_back(r->At(i).AsBool());
  }
  std::vector<std::string> header = {"row \\ col"};
  for (int c = 0; c < cols; ++c) header.push_back(std::to_string(c));
  Table t(header, "pp-grid");
  for (int r = 0; r < rows; ++r) {
    std::vector<std::string> cells = {std::to_string(r)};
    for (int c = 0; c < cols; ++c) cells.push_back(Num(v[r * cols + c], 3));
    t.Row(cells);
  }
  *table = t.Html();
  return {{"cols", cols}, {"rows", rows}, {"values", values}, {"in_board_region", region}};
}

}  // namespace

Section BuildCalibrationSection(const SectionInput& in) {
  Section s;
  const JsonField doc(in.document->json, in.document->source);
  const std::vector<double> size = doc["image_size"].AsDoubles(2);
  const int width = static_cast<int>(size[0]), height = static_cast<int>(size[1]);
  if (width < 1 || height < 1) doc["image_size"].Fail("must be positive");
  const std::string model = doc["model"].AsString();
  const std::string dataset = doc["dataset"].AsString();
  s.title = fmt::format("Intrinsic calibration: {}", model);
  s.provenance = {
      {"camera", fmt::format("{} ({} model, {}x{} px)", doc.StringOr("camera_file", "not written"),
                             model, width, height)},
      {"dataset", dataset + (doc.StringOr("dataset_description", "").empty()
                                 ? ""
                                 : " \u2014 " + doc["dataset_description"].AsString())},
      {"board", doc.StringOr("board", "")},
      {"written by", "pickplace " + doc.StringOr("pickplace_version", "(version not recorded)")}};

  // Per image.
  const JsonField images = doc["images"];
  const size_t n = images.ArraySize();
  nlohmann::json images_json = nlohmann::json::array();
  nlohmann::json poses = nlohmann::json::array();
  nlohmann::json rejected_images = nlohmann::json::array();
  std::vector<double> res_x, res_y, res_dx, res_dy;
  std::vector<int> res_image, res_corner, res_used;
  std::string first_used_file;
  Table per_image({"#", "image", "used", "corners", "used corners", "mean error [px]",
                   "max error [px]", "tilt [deg]", "distance [mm]", "reason"});
  for (size_t i = 0; i < n; ++i) {
    const JsonField im = images.At(i);
    const std::string file = im["file"].AsString();
    const bool used = im["used"].AsBool();
    const std::string reason = im.StringOr("reason", "");
    const double mean = im.Has("mean_error_px") ? im["mean_error_px"].AsDouble() : std::nan("");
    const double max = im.Has("max_error_px") ? im["max_error_px"].AsDouble() : std::nan("");
    const double tilt = im.Has("tilt_deg") ? im["tilt_deg"].AsDouble() : std::nan("");
    const double distance = im.Has("distance_mm") ? im["distance_mm"].AsDouble() : std::nan("");
    const int corners = im["corners"].AsInt();
    const int corners_used = im.Has("corners_used") ? im["corners_used"].AsInt() : 0;
    images_json.push_back(
        {{"file", file},
         {"used", used},
         {"reason", reason},
         {"corners", corners},
         {"corners_used", corners_used},
         {"mean_error_px", std::isfinite(mean) ? nlohmann::json(mean) : nullptr},
         {"max_error_px", std::isfinite(max) ? nlohmann::json(max) : nullptr},
         {"tilt_deg", std::isfinite(tilt) ? nlohmann::json(tilt) : nullptr},
         {"distance_mm", std::isfinite(distance) ? nlohmann::json(distance) : nullptr}});
    per_image.Row({std::to_string(i), Escape(file), used ? "yes" : "<b>no</b>",
                   std::to_string(corners), std::to_string(corners_used), Num(mean, 4), Num(max, 4),
                   Num(tilt, 1), Num(distance, 1), Escape(reason)});
    if (!used) {
      rejected_images.push_back({{"file", file}, {"reason", reason}});
      continue;
    }
    if (first_used_file.empty()) first_used_file = file;
    if (im.Has("camera_T_board")) {
      poses.push_back(
          {{"image", i}, {"file", file}, {"camera_T_board", im["camera_T_board"].AsPoseRows()}});
    }
    if (const auto residuals = im.Find("residuals")) {
      for (size_t k = 0; k < residuals->ArraySize(); ++k) {
        const JsonField row = residuals->At(k);
        if (row.ArraySize() != 6) row.Fail("must be [corner, x_px, y_px, dx_px, dy_px, used]");
        const double dx = row.At(3).AsDoubleOrNaN(), dy = row.At(4).AsDoubleOrNaN();
        if (!std::isfinite(dx) || !std::isfinite(dy)) continue;  // no projection
        res_image.push_back(static_cast<int>(i));
        res_corner.push_back(row.At(0).AsInt());
        res_x.push_back(row.At(1).AsDouble());
        res_y.push_back(row.At(2).AsDouble());
        res_dx.push_back(dx);
        res_dy.push_back(dy);
        res_used.push_back(row.At(5).AsInt() != 0 ? 1 : 0);
      }
    }
  }

  // Residual figures over the used corners.
  std::vector<double> norms, radii;
  const double cx = 0.5 * (width - 1), cy = 0.5 * (height - 1);
  for (size_t k = 0; k < res_dx.size(); ++k) {
    if (!res_used[k]) continue;
    norms.push_back(std::hypot(res_dx[k], res_dy[k]));
    radii.push_back(std::hypot(res_x[k] - cx, res_y[k] - cy));
  }
  const double max_radius = std::hypot(0.5 * width, 0.5 * height);
  const Stats residual_stats = Describe(norms);
  const nlohmann::json histogram = Histogram(norms, kHistogramBins);
  const nlohmann::json radius_bins = BinnedBy(radii, norms, max_radius, kRadiusBins);

  // The image threshold applies only when the run rejected outliers.
  double threshold = std::nan("");
  if (const auto o = doc.Find("options")) {
    const bool rejecting = !o->Has("reject_outliers") || (*o)["reject_outliers"].AsBool();
    if (rejecting && o->Has("max_image_mean_error_px"))
      threshold = (*o)["max_image_mean_error_px"].AsDouble();
  }
  const nlohmann::json summary = {
      {"termination", doc.StringOr("termination", "")},
      {"rms_px", doc["rms_px"].AsDouble()},
      {"mean_error_px", doc["mean_error_px"].AsDouble()},
      {"residual_sigma_px", doc.DoubleOr("residual_sigma_px", std::nan(""))},
      {"images_used", doc["images_used"].AsInt()},
      {"images_rejected", doc["images_rejected"].AsInt()},
      {"corners_used", doc["corners_used"].AsInt()},
      {"corners_rejected", doc["corners_rejected"].AsInt()},
      {"threshold_px", std::isfinite(threshold) ? nlohmann::json(threshold) : nullptr}};

  nlohmann::json rejected_corners = nlohmann::json::array();
  Table dropped_table({"image", "corner", "pixel [px]", "error [px]", "reason"});
  if (const auto dropped = doc.Find("dropped_corners")) {
    for (size_t k = 0; k < dropped->ArraySize(); ++k) {
      const JsonField d = dropped->At(k);
      const std::vector<double> px = d["pixel"].AsDoubles(2);
      rejected_corners.push_back({{"file", d["file"].AsString()},
                                  {"corner", d["corner"].AsInt()},
                                  {"pixel", px},
                                  {"error_px", d["error_px"].AsDouble()},
                                  {"reason", d["reason"].AsString()}});
      dropped_table.Row({Escape(d["file"].AsString()), std::to_string(d["corner"].AsInt()),
                         fmt::format("({:.1f}, {:.1f})", px[0], px[1]),
                         Num(d["error_px"].AsDouble(), 3), Escape(d["reason"].AsString())});
    }
  }

  s.data = {
      {"image_size", {width, height}},
      {"model", model},
      {"summary", summary},
      {"images", images_json},
      {"residuals",
       {{"image", res_image},
        {"corner", res_corner},
        {"x", res_x},
        {"y", res_y},
        {"dx", res_dx},
        {"dy", res_dy},
        {"used", res_used}}},
      {"residual_stats", StatsJson(residual_stats)},
      {"histogram", histogram},
      {"radius", {{"centre_px", {cx, cy}}, {"max_radius_px", max_radius}, {"bins", radius_bins}}},
      {"poses", poses},
      {"rejected_images", rejected_images},
      {"rejected_corners", rejected_corners}};
  if (const auto g = doc.Find("board_geometry")) {
    s.data["board"] = {{"squares_rows", (*g)["squares_rows"].AsInt()},
                       {"squares_cols", (*g)["squares_cols"].AsInt()},
                       {"square_mm", (*g)["square_mm"].AsDouble()},
                       {"margin_mm", g->DoubleOr("margin_mm", 0.0)}};
  } else {
    s.notes.push_back("no board_geometry: the 3D views need the board's size");
  }
  if (!first_used_file.empty()) {
    s.data["backdrop"] = EmbedPhoto(
        in, {(std::filesystem::path(dataset) / first_used_file).string(), "backdrop image"}, &s);
  }

  // The page.
  std::string& h = s.body_html;
  Table overview({"termination", "images used", "images rejected", "corners used",
                  "corners rejected", "RMS [px]", "mean error [px]", "noise &sigma; [px]",
                  "image threshold [px]"});
  overview.Row({Escape(summary["termination"].get<std::string>()),
                std::to_string(summary["images_used"].get<int>()),
                std::to_string(summary["images_rejected"].get<int>()),
                std::to_string(summary["corners_used"].get<int>()),
                std::to_string(summary["corners_rejected"].get<int>()), Num(summary["rms_px"], 4),
                Num(summary["mean_error_px"], 4), Num(summary["residual_sigma_px"], 4),
                Num(summary["threshold_px"], 2)});
  h += "<div class=\"pp-row\">" + overview.Html() + "</div>";
  h += "<details class=\"pp-params\"><summary>Parameters</summary>" + ParametersTable(doc) +
       "</details>";
  h += "<div class=\"pp-figures\">";
  h += Figure("imageErrors", "images",
              "Mean reprojection error per image (the seed's Fig. 6), the overall mean and the "
              "rejection threshold; rejected images in grey.",
              per_image.Html(), true);
  if (!res_dx.empty()) {
    Table stats({"corners", "mean |r| [px]", "RMS [px]", "median [px]", "p95 [px]", "max [px]"});
    stats.Row({std::to_string(residual_stats.count), Num(residual_stats.mean, 4),
               Num(residual_stats.rms, 4), Num(residual_stats.median, 4),
               Num(residual_stats.p95, 4), Num(residual_stats.max, 4)});
    h += Figure("residualField", "residuals",
                "Residual vectors (detected &minus; projected, magnified) over the image, "
                "coloured by image; rejected corners as red crosses. Hover a corner for its "
                "numbers.",
                stats.Html(), true);
    Table bins({"from [px]", "to [px]", "corners"});
    for (size_t b = 0; b < histogram["counts"].size(); ++b) {
      const bool last = b + 1 == histogram["counts"].size();
      bins.Row({Num(histogram["edges"][b], 4), last ? "&infin;" : Num(histogram["edges"][b + 1], 4),
                std::to_string(histogram["counts"][b].get<int>())});
    }
    h += Figure("histogram", "histogram", "Histogram of the residual lengths |r| (used corners).",
                bins.Html());
    Table rt({"radius from [px]", "to [px]", "corners", "mean [px]", "median [px]", "p95 [px]"});
    for (const nlohmann::json& b : radius_bins) {
      rt.Row({Num(b["from"], 0), Num(b["to"], 0), std::to_string(b["count"].get<int>()),
              Num(b["mean"], 4), Num(b["median"], 4), Num(b["p95"], 4)});
    }
    h += Figure("errorVsRadius", "radius",
                "Residual length against distance from the image centre; the line is each "
                "radius bin's median.",
                rt.Html());
  } else {
    s.notes.push_back("no per-corner residuals in the report: the residual figures are left out");
  }
  if (const auto u = doc.Find("uncertainty")) {
    std::string table;
    s.data["uncertainty"] = GridJson(*u, "sigma_px", &table);
    s.data["uncertainty"]["label"] = "projection \u03c3 [px]";
    s.data["uncertainty"]["max_px"] = u->DoubleOr("max_sigma_px", std::nan(""));
    s.data["uncertainty"]["median_px"] = u->DoubleOr("median_sigma_px", std::nan(""));
    s.data["uncertainty"]["max_board_region_px"] =
        u->DoubleOr("max_sigma_board_region_px", std::nan(""));
    h += Figure("heatmap", "uncertainty",
                fmt::format("Projection uncertainty: the worst-direction &sigma; of a pixel's "
                            "projection from the parameter covariance (median {} px, max {} px, "
                            "max over the board region {} px; cells outside it hatched).",
                            Num(u->DoubleOr("median_sigma_px", std::nan("")), 3),
                            Num(u->DoubleOr("max_sigma_px", std::nan("")), 3),
                            Num(u->DoubleOr("max_sigma_board_region_px", std::nan("")), 3)),
                table);
  }
  if (const auto x = doc.Find("cross_validation")) {
    if (const auto d = x->Find("difference")) {
      std::string table;
      s.data["cross_validation"] = GridJson(*d, "difference_px", &table);
      s.data["cross_validation"]["label"] = "difference [px]";
      s.data["cross_validation"]["split"] = x->StringOr("split", "");
      s.data["cross_validation"]["consistent"] = (*x)["consistent"].AsBool();
      s.data["cross_validation"]["rms_board_region_px"] = (*d)["rms_board_region_px"].AsDouble();
      s.data["cross_validation"]["max_board_region_px"] = (*d)["max_board_region_px"].AsDouble();
      s.data["cross_validation"]["max_ratio_board_region"] =
          (*x)["max_ratio_board_region"].AsDouble();
      h += Figure(
          "heatmap", "cross_validation",
          fmt::format("Cross-validation ({}): how far the two halves' calibrations project the "
                      "same ray apart; over the board region RMS {} px, max {} px, at most {} "
                      "combined &sigma; ({}).",
                      Escape(x->StringOr("split", "")),
                      Num((*d)["rms_board_region_px"].AsDouble(), 3),
                      Num((*d)["max_board_region_px"].AsDouble(), 3),
                      Num((*x)["max_ratio_board_region"].AsDouble(), 2),
                      (*x)["consistent"].AsBool() ? "consistent" : "<b>not consistent</b>"),
          table);
    } else {
      s.notes.push_back("cross-validation: a half did not calibrate, so there is no map");
    }
  }
  if (s.data.contains("board") && !poses.empty()) {
    Table pt({"image", "camera in board frame [mm]", "distance [mm]", "tilt [deg]"});
    for (const nlohmann::json& p : poses) {
      const nlohmann::json& m = p["camera_T_board"];
      // board_T_camera's translation: -R^T t.
      double c[3];
      for (int i = 0; i < 3; ++i) {
        c[i] = 0.0;
        for (int k = 0; k < 3; ++k) c[i] -= m[k][i].get<double>() * m[k][3].get<double>();
      }
      const nlohmann::json& im = images_json[p["image"].get<size_t>()];
      pt.Row({Escape(p["file"].get<std::string>()),
              fmt::format("({:.1f}, {:.1f}, {:.1f})", c[0], c[1], c[2]), Num(im["distance_mm"], 1),
              Num(im["tilt_deg"], 1)});
    }
    h += Figure("poses3d", "poses:camera",
                "Camera-centred: every board pose as the camera saw it (the seed's Fig. 8). "
                "Drag to turn.",
                pt.Html());
    h += Figure("poses3d", "poses:board",
                "Board-centred: where the camera was for each image (the seed's Fig. 7). Drag to "
                "turn.",
                "");
  }
  h += "</div>";
  h += "<h3>Rejected</h3>";
  if (rejected_images.empty()) {
    h += "<p>No image rejected.</p>";
  } else {
    Table rt({"image", "reason"});
    for (const nlohmann::json& r : rejected_images)
      rt.Row({Escape(r["file"].get<std::string>()), Escape(r["reason"].get<std::string>())});
    h += rt.Html();
  }
  h += rejected_corners.empty()
           ? std::string("<p>No corner rejected.</p>")
           : fmt::format("<details><summary>{} rejected corners</summary>{}</details>",
                         rejected_corners.size(), dropped_table.Html());
  return s;
}

}  // namespace pickplace::report::internal
