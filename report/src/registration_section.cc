// The registration and localization section, from `pickplace register --report`: the board as the
// camera sees it with the localized balls and their errors as arrows (the seed's Fig. 13, with
// the silhouette-centroid prediction), error against radius, and the table of correction steps.
#include <fmt/format.h>

#include <cmath>

#include "internal/html.h"
#include "internal/json_fields.h"
#include "internal/section.h"
#include "internal/statistics.h"

namespace pickplace::report::internal {
namespace {

constexpr int kRadiusBins = 8;

std::string Vec3(const std::vector<double>& v) {
  return fmt::format("({:.2f}, {:.2f}, {:.2f})", v[0], v[1], v[2]);
}

}  // namespace

Section BuildRegistrationSection(const SectionInput& in) {
  Section s;
  const JsonField doc(in.document->json, in.document->source);
  s.title = "Registration and localization";
  std::string balls_from;
  if (const auto b = doc.Find("balls")) {
    for (size_t i = 0; i < b->ArraySize(); ++i)
      balls_from += (balls_from.empty() ? "" : ", ") + b->At(i)["dataset"].AsString();
  }
  s.provenance = {
      {"camera",
       fmt::format(
           "{}{}", doc.StringOr("camera_file", "(not recorded)"),
           doc.Has("camera_model") ? " (" + doc["camera_model"].AsString() + " model)" : "")},
      {"board images", doc.StringOr("board_images_dir", "")},
      {"balls at known places", balls_from},
      {"board", doc.StringOr("board", "")},
      {"work cell written", doc.StringOr("cell_file", "")},
      {"written by", "pickplace " + doc.StringOr("pickplace_version", "(version not recorded)")}};

  std::string& h = s.body_html;
  // Registration.
  const JsonField reg = doc["registration"];
  const std::string termination = reg["termination"].AsString();
  nlohmann::json reg_json = {{"termination", termination},
                             {"message", reg.StringOr("message", "")}};
  Table rt({"step", "termination", "corners", "corner RMS [px]", "balls", "ball RMS [px]",
            "camera in base frame [mm]", "time [s]"});
  if (reg.Has("rms_px")) {
    std::string position = "\u2013";
    if (reg.Has("base_T_camera")) {
      const nlohmann::json m = reg["base_T_camera"].AsPoseRows();
      position = Vec3({m[0][3], m[1][3], m[2][3]});
      reg_json["base_T_camera"] = m;
    }
    reg_json["rms_px"] = reg["rms_px"].AsDouble();
    reg_json["corners_used"] = reg["corners_used"].AsInt();
    rt.Row({"registration (board corners)", Escape(termination),
            std::to_string(reg["corners_used"].AsInt()), Num(reg["rms_px"].AsDouble(), 4), "\u2013",
            "\u2013", position, Num(reg.DoubleOr("time_s", std::nan("")), 3)});
  } else {
    rt.Row({"registration", Escape(termination), "\u2013", "\u2013", "\u2013", "\u2013", "\u2013",
            "\u2013"});
    s.notes.push_back("registration: " + reg.StringOr("message", termination));
  }
  s.data["registration"] = reg_json;
  if (const auto j = doc.Find("joint_refinement")) {
    nlohmann::json jr = {{"termination", (*j)["termination"].AsString()},
                         {"message", j->StringOr("message", "")}};
    std::string position = "\u2013";
    if (j->Has("base_T_camera")) {
      const nlohmann::json m = (*j)["base_T_camera"].AsPoseRows();
      position = Vec3({m[0][3], m[1][3], m[2][3]});
      jr["base_T_camera"] = m;
    }
    if (j->Has("ball_rms_px")) {
      jr["initial_ball_rms_px"] = (*j)["initial_ball_rms_px"].AsDouble();
      jr["ball_rms_px"] = (*j)["ball_rms_px"].AsDouble();
      jr["corner_rms_px"] = (*j)["corner_rms_px"].AsDouble();
    }
    jr["radial_correction"] = j->StringOr("radial_correction", "");
    rt.Row({"joint refinement (corners and balls)", Escape(jr["termination"].get<std::string>()),
            std::to_string(j->Has("corners") ? (*j)["corners"].AsInt() : 0),
            Num(j->DoubleOr("corner_rms_px", std::nan("")), 4),
            std::to_string(j->Has("balls") ? (*j)["balls"].AsInt() : 0),
            fmt::format("{} &rarr; {}", Num(j->DoubleOr("initial_ball_rms_px", std::nan("")), 3),
                        Num(j->DoubleOr("ball_rms_px", std::nan("")), 3)),
            position, Num(j->DoubleOr("time_s", std::nan("")), 3)});
    if (const auto curve = j->Find("radial_correction_curve")) {
      nlohmann::json points = nlohmann::json::array();
      for (size_t i = 0; i < curve->ArraySize(); ++i) points.push_back(curve->At(i).AsDoubles(2));
      jr["correction_curve"] = points;
    }
    s.data["refinement"] = jr;
  }
  h += rt.Html();
  if (s.data.contains("refinement") && !s.data["refinement"]["radial_correction"].empty()) {
    h += fmt::format("<p>Radial correction: {}.</p>",
                     Escape(s.data["refinement"]["radial_correction"].get<std::string>()));
  }
  if (const auto ims = doc.Find("images")) {
    Table it({"board image", "corners", "used", "reason"});
    for (size_t i = 0; i < ims->ArraySize(); ++i) {
      const JsonField im = ims->At(i);
      it.Row({Escape(im["file"].AsString()), std::to_string(im["corners"].AsInt()),
              im["used"].AsBool() ? "yes" : "<b>no</b>", Escape(im.StringOr("reason", ""))});
    }
    h += "<details><summary>Board images</summary>" + it.Html() + "</details>";
  }
  if (const auto b = doc.Find("balls")) {
    Table bt({"ball dataset", "known balls", "detected", "not found", "ambiguous"});
    for (size_t i = 0; i < b->ArraySize(); ++i) {
      const JsonField d = b->At(i);
      bt.Row({Escape(d["dataset"].AsString()), std::to_string(d["known_balls"].AsInt()),
              std::to_string(d["detected"].AsInt()), std::to_string(d["not_found"].AsInt()),
              std::to_string(d["ambiguous"].AsInt())});
    }
    h += "<details><summary>Ball datasets</summary>" + bt.Html() + "</details>";
  }

  const std::optional<JsonField> loc = doc.Find("localization");
  if (!loc) {
    s.notes.push_back(
        "no localization in the report (register ran without --refine and balls): the ball "
        "figures are left out");
    return s;
  }
  // The correction steps, recomputed from each ball's error.
  const JsonField steps = (*loc)["steps"];
  nlohmann::json steps_json = nlohmann::json::array();
  Table st({"step", "balls", "mean [mm]", "RMS [mm]", "p95 [mm]", "max [mm]"});
  for (size_t i = 0; i < steps.ArraySize(); ++i) {
    const JsonField step = steps.At(i);
    const std::vector<double> errors = step["errors_mm"].AsDoubles(-1, true);
    const Stats e = Describe(errors);
    steps_json.push_back({{"name", step["name"].AsString()},
                          {"stats", StatsJson(e)},
                          {"errors_mm", step["errors_mm"].json()}});
    st.Row({Escape(step["name"].AsString()), std::to_string(e.count), Num(e.mean, 3), Num(e.rms, 3),
            Num(e.p95, 3), Num(e.max, 3)});
  }
  s.data["steps"] = steps_json;

  const std::vector<double> size = (*loc)["image_size"].AsDoubles(2);
  const double cx = 0.5 * (size[0] - 1), cy = 0.5 * (size[1] - 1);
  const JsonField balls = (*loc)["balls"];
  nlohmann::json balls_json = nlohmann::json::array();
  std::vector<double> radii, errors;
  Table bt({"ball", "colour", "detected [px]", "predicted [px]", "known [mm]", "located [mm]",
            "error [mm]", "radius [px]"});
  for (size_t i = 0; i < balls.ArraySize(); ++i) {
    const JsonField b = balls.At(i);
    const std::vector<double> px = b["pixel"].AsDoubles(2);
    const std::vector<double> truth = b["true_mm"].AsDoubles(3);
    const double radius = std::hypot(px[0] - cx, px[1] - cy);
    const double error = b.Has("error_mm") ? b["error_mm"].AsDouble() : std::nan("");
    nlohmann::json j = {{"label", b["label"].AsString()},
                        {"color", b.StringOr("color", "")},
                        {"pixel", px},
                        {"true_mm", truth},
                        {"radius_px", radius},
                        {"error_mm", std::isfinite(error) ? nlohmann::json(error) : nullptr}};
    j["predicted_px"] =
        b.Has("predicted_px") ? nlohmann::json(b["predicted_px"].AsDoubles(2)) : nlohmann::json();
    j["located_mm"] =
        b.Has("located_mm") ? nlohmann::json(b["located_mm"].AsDoubles(3)) : nlohmann::json();
    balls_json.push_back(j);
    radii.push_back(radius);
    errors.push_back(error);
    bt.Row({Escape(j["label"].get<std::string>()), Escape(j["color"].get<std::string>()),
            fmt::format("({:.2f}, {:.2f})", px[0], px[1]),
            j["predicted_px"].is_null()
                ? "\u2013"
                : fmt::format("({:.2f}, {:.2f})", j["predicted_px"][0].get<double>(),
                              j["predicted_px"][1].get<double>()),
            Vec3(truth),
            j["located_mm"].is_null() ? "\u2013" : Vec3(j["located_mm"].get<std::vector<double>>()),
            Num(error, 3), Num(radius, 0)});
  }
  const double max_radius = std::hypot(0.5 * size[0], 0.5 * size[1]);
  const nlohmann::json bins = BinnedBy(radii, errors, max_radius, kRadiusBins);
  s.data["balls"] = balls_json;
  s.data["ball_stats"] = StatsJson(Describe(errors));
  s.data["radius"] = {{"centre_px", {cx, cy}}, {"max_radius_px", max_radius}, {"bins", bins}};
  s.data["image_size"] = size;
  const int inner_cols = (*loc)["board_inner_cols"].AsInt();
  const int inner_rows = (*loc)["board_inner_rows"].AsInt();
  const std::vector<double> corners_flat = [&] {
    const JsonField c = (*loc)["board_corners_px"];
    if (c.ArraySize() != static_cast<size_t>(inner_cols * inner_rows))
      c.Fail(fmt::format("must have {} corners, got {}", inner_cols * inner_rows, c.ArraySize()));
    std::vector<double> out;
    for (size_t i = 0; i < c.ArraySize(); ++i) {
      const JsonField p = c.At(i);
      if (p.IsNull()) {
        out.insert(out.end(), {std::nan(""), std::nan("")});
      } else {
        const std::vector<double> v = p.AsDoubles(2);
        out.insert(out.end(), v.begin(), v.end());
      }
    }
    return out;
  }();
  nlohmann::json corners = nlohmann::json::array();
  for (size_t i = 0; i + 1 < corners_flat.size(); i += 2) {
    corners.push_back(std::isfinite(corners_flat[i])
                          ? nlohmann::json{corners_flat[i], corners_flat[i + 1]}
                          : nlohmann::json());
  }
  s.data["board_grid"] = {{"cols", inner_cols}, {"rows", inner_rows}, {"corners_px", corners}};
  if (const auto ims = doc.Find("images"); ims && doc.Has("board_images_dir")) {
    for (size_t i = 0; i < ims->ArraySize(); ++i) {
      if (!ims->At(i)["used"].AsBool()) continue;
      s.data["backdrop"] = EmbedPhoto(in,
                                      {(std::filesystem::path(doc["board_images_dir"].AsString()) /
                                        ims->At(i)["file"].AsString())
                                           .string(),
                                       "backdrop image"},
                                      &s);
      break;
    }
  }

  h += "<h3>Correction steps</h3>" + st.Html();
  h += "<div class=\"pp-figures\">";
  h += Figure("boardView", "balls",
              "The board as the camera sees it through the result: each ball's detected centroid "
              "and an arrow (magnified) from where its known centre's silhouette should appear "
              "(the seed's Fig. 13). Hover a ball for its numbers.",
              bt.Html(), true);
  Table rb({"radius from [px]", "to [px]", "balls", "mean [mm]", "median [mm]", "max [mm]"});
  for (const nlohmann::json& b : bins) {
    rb.Row({Num(b["from"], 0), Num(b["to"], 0), std::to_string(b["count"].get<int>()),
            Num(b["mean"], 3), Num(b["median"], 3), Num(b["max"], 3)});
  }
  h += Figure("ballErrorVsRadius", "balls",
              "Localization error against the ball's distance from the image centre; the line is "
              "each radius bin's median.",
              rb.Html());
  h += Figure("steps", "steps",
              "The correction steps: localization error of the same balls after each step "
              "(mean, p95 and max; the table above).",
              "");
  if (s.data.contains("refinement") && s.data["refinement"].contains("correction_curve")) {
    Table ct({"radius [px]", "displacement [px]"});
    for (const nlohmann::json& p : s.data["refinement"]["correction_curve"])
      ct.Row({Num(p[0], 1), Num(p[1], 4)});
    h += Figure("correctionCurve", "refinement",
                "The radial correction: how far it moves an observed pixel outward against its "
                "radius from the correction's centre.",
                ct.Html());
  }
  h += "</div>";
  h += "<p class=\"pp-muted\">" + Escape((*loc).StringOr("definition", "")) + "</p>";
  return s;
}

}  // namespace pickplace::report::internal
