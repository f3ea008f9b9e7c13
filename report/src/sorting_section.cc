// The sorting section, from `pickplace sort --summary` (docs/REPORT.md): the run's timeline ball
// by ball, outcomes with their reasons, the localization error where the truth is known (the
// twin), and the photos with their overlays.
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <map>

#include "internal/html.h"
#include "internal/json_fields.h"
#include "internal/section.h"
#include "internal/statistics.h"

namespace pickplace::report::internal {
namespace {

constexpr std::array<const char*, 3> kOutcomes = {"sorted", "skipped", "failed"};

nlohmann::json OptionalPoint(const JsonField& ball, std::string_view key) {
  return ball.Has(key) ? nlohmann::json(ball[key].AsDoubles(3)) : nlohmann::json();
}

nlohmann::json OptionalTime(const JsonField& ball, std::string_view key) {
  return ball.Has(key) ? nlohmann::json(ball[key].AsDouble()) : nlohmann::json();
}

std::string Point(const nlohmann::json& p) {
  if (p.is_null()) return "\u2013";
  return fmt::format("({:.1f}, {:.1f}, {:.1f})", p[0].get<double>(), p[1].get<double>(),
                     p[2].get<double>());
}

}  // namespace

Section BuildSortingSection(const SectionInput& in) {
  Section s;
  const JsonField doc(in.document->json, in.document->source);
  s.title = "Sorting run";
  s.provenance = {
      {"backend", doc.StringOr("backend", "")},
      {"camera", doc.StringOr("camera", "")},
      {"work cell", doc.StringOr("cell", "")},
      {"dataset", doc.StringOr("dataset", "")},
      {"started", doc.StringOr("started_utc", "")},
      {"written by",
       doc.Has("pickplace_version") ? "pickplace " + doc["pickplace_version"].AsString() : ""}};

  const JsonField balls = doc["balls"];
  nlohmann::json balls_json = nlohmann::json::array();
  std::map<std::string, int> counted = {{"sorted", 0}, {"skipped", 0}, {"failed", 0}};
  int retries = 0;
  double last_time = 0.0;
  std::vector<double> errors;
  std::vector<PhotoRequest> photos;
  Table bt({"ball", "colour", "outcome", "reason", "retries", "detected [mm]", "true [mm]",
            "error [mm]", "pick [s]", "placed [s]", "bin"});
  for (size_t i = 0; i < balls.ArraySize(); ++i) {
    const JsonField b = balls.At(i);
    const std::string outcome = b["outcome"].AsString();
    if (std::find(kOutcomes.begin(), kOutcomes.end(), outcome) == kOutcomes.end())
      b["outcome"].Fail(fmt::format("must be sorted, skipped or failed, got '{}'", outcome));
    ++counted[outcome];
    const int r = b.Has("retries") ? b["retries"].AsInt() : 0;
    if (r < 0) b["retries"].Fail(fmt::format("must be >= 0, got {}", r));
    retries += r;
    nlohmann::json j = {{"id", b.Has("id") ? b["id"].AsInt() : static_cast<int>(i)},
                        {"color", b["color"].AsString()},
                        {"outcome", outcome},
                        {"reason", b.StringOr("reason", "")},
                        {"retries", r},
                        {"bin", b.StringOr("bin", "")},
                        {"detected_mm", OptionalPoint(b, "detected_mm")},
                        {"true_mm", OptionalPoint(b, "true_mm")},
                        {"pick_start_s", OptionalTime(b, "pick_start_s")},
                        {"pick_end_s", OptionalTime(b, "pick_end_s")},
                        {"place_end_s", OptionalTime(b, "place_end_s")}};
    const auto& ps = j["pick_start_s"];
    const auto& pe = j["pick_end_s"];
    const auto& pl = j["place_end_s"];
    if (ps.is_number() && pe.is_number() && pe.get<double>() < ps.get<double>())
      b["pick_end_s"].Fail("must not be before pick_start_s");
    if (pe.is_number() && pl.is_number() && pl.get<double>() < pe.get<double>())
      b["place_end_s"].Fail("must not be before pick_end_s");
    for (const char* key : {"pick_start_s", "pick_end_s", "place_end_s"}) {
      if (j[key].is_number()) last_time = std::max(last_time, j[key].get<double>());
    }
    double error = std::nan("");
    if (j["detected_mm"].is_array() && j["true_mm"].is_array()) {
      double sum2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double d = j["detected_mm"][k].get<double>() - j["true_mm"][k].get<double>();
        sum2 += d * d;
      }
      error = std::sqrt(sum2);
    }
    j["error_mm"] = std::isfinite(error) ? nlohmann::json(error) : nullptr;
    errors.push_back(error);
    if (b.Has("frame")) {
      photos.push_back({b["frame"].AsString(), fmt::format("ball {} ({})", j["id"].get<int>(),
                                                           j["color"].get<std::string>())});
    }
    bt.Row({std::to_string(j["id"].get<int>()), Escape(j["color"].get<std::string>()),
            outcome == "sorted" ? "sorted" : "<b>" + outcome + "</b>",
            Escape(j["reason"].get<std::string>()), std::to_string(r), Point(j["detected_mm"]),
            Point(j["true_mm"]), Num(error, 2),
            ps.is_number() ? fmt::format("{} .. {}", Num(ps, 2), Num(pe, 2)) : "\u2013", Num(pl, 2),
            Escape(j["bin"].get<std::string>())});
    balls_json.push_back(j);
  }

  // The totals as the run counted them, checked against the list.
  nlohmann::json totals = nlohmann::json::object();
  const nlohmann::json list_totals = {{"balls", static_cast<int>(balls.ArraySize())},
                                      {"sorted", counted["sorted"]},
                                      {"skipped", counted["skipped"]},
                                      {"failed", counted["failed"]},
                                      {"retries", retries}};
  if (const auto t = doc.Find("totals")) {
    for (const char* key : {"balls", "sorted", "skipped", "failed", "retries"}) {
      if (!t->Has(key)) continue;
      totals[key] = (*t)[key].AsInt();
      if (totals[key] != list_totals[key]) {
        s.notes.push_back(fmt::format("totals.{} is {} but the list of balls has {}", key,
                                      totals[key].get<int>(), list_totals[key].get<int>()));
      }
    }
    if (t->Has("duration_s")) totals["duration_s"] = (*t)["duration_s"].AsDouble();
  } else {
    s.notes.push_back("no totals in the summary: counted from the list of balls");
  }
  const double duration =
      totals.contains("duration_s") ? totals["duration_s"].get<double>() : last_time;

  nlohmann::json photo_json = nlohmann::json::array();
  if (const auto frames = doc.Find("frames")) {
    std::vector<PhotoRequest> listed;
    for (size_t i = 0; i < frames->ArraySize(); ++i) {
      const JsonField f = frames->At(i);
      std::string caption = f.StringOr("caption", "");
      if (f.Has("t_s"))
        caption =
            fmt::format("{:.2f} s{}{}", f["t_s"].AsDouble(), caption.empty() ? "" : ": ", caption);
      listed.push_back({f["file"].AsString(), caption.empty() ? f["file"].AsString() : caption});
    }
    photos.insert(photos.begin(), listed.begin(), listed.end());
  }
  // The photos go into the page as images; the embedded data keeps their captions and sizes.
  std::string gallery;
  for (const PhotoRequest& p : photos) {
    const nlohmann::json image = EmbedPhoto(in, p, &s);
    if (image.is_null()) continue;
    photo_json.push_back({{"caption", p.what},
                          {"file", p.path},
                          {"width_px", image["width_px"]},
                          {"height_px", image["height_px"]}});
    gallery += fmt::format(
        "<figure class=\"pp-photo\"><img src=\"{}\" alt=\"{}\">"
        "<figcaption>{}</figcaption></figure>",
        image["url"].get<std::string>(), Escape(p.what), Escape(p.what));
  }

  const Stats e = Describe(errors);
  s.data = {{"balls", balls_json},         {"totals", totals},
            {"counted", list_totals},      {"duration_s", duration},
            {"error_stats", StatsJson(e)}, {"photos", photo_json}};

  std::string& h = s.body_html;
  Table tt({"balls", "sorted", "skipped", "failed", "retries", "duration [s]", "mean error [mm]",
            "max error [mm]"});
  tt.Row({std::to_string(list_totals["balls"].get<int>()), std::to_string(counted["sorted"]),
          std::to_string(counted["skipped"]), std::to_string(counted["failed"]),
          std::to_string(retries), Num(duration, 2), Num(e.count ? e.mean : std::nan(""), 2),
          Num(e.count ? e.max : std::nan(""), 2)});
  h += tt.Html();
  h += "<div class=\"pp-figures\">";
  h += Figure("sortTimeline", "balls",
              "The run ball by ball: reaching and picking (light) then carrying and placing "
              "(dark), in the ball's colour; skipped and failed balls are marked at the left.",
              bt.Html(), true);
  h += Figure("outcomes", "counted", "Outcomes.", "");
  if (e.count > 0) {
    h += Figure("sortErrors", "balls",
                "Localization error per ball: |detected &minus; true| (the twin's truth).", "");
  }
  h += "</div>";
  if (!gallery.empty()) h += "<h3>Photos</h3><div class=\"pp-gallery\">" + gallery + "</div>";
  return s;
}

}  // namespace pickplace::report::internal
