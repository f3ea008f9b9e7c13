// The motion section, from a trajectory (`pickplace plan --out`'s CSV, read into a
// pickplace-trajectory document with the robot's limits): joint positions, velocities and
// accelerations against their limits; for an executed trajectory, the tracking error per joint.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "internal/html.h"
#include "internal/json_fields.h"
#include "internal/section.h"
#include "internal/statistics.h"

namespace pickplace::report::internal {
namespace {

// A sample within this fraction of a limit counts as on it (the planner's polynomials end on a
// limit up to rounding) [fraction of the limit].
constexpr double kLimitTolerance = 1e-6;

// Per-joint series [joint][sample] of `key`, each of `samples` values.
std::vector<std::vector<double>> JointSeries(const JsonField& doc, std::string_view key,
                                             size_t joints, size_t samples, bool allow_null) {
  const JsonField f = doc[key];
  if (f.ArraySize() != joints)
    f.Fail(fmt::format("must hold {} joints, got {}", joints, f.ArraySize()));
  std::vector<std::vector<double>> out;
  for (size_t j = 0; j < joints; ++j) {
    out.push_back(f.At(j).AsDoubles(static_cast<int>(samples), allow_null));
  }
  return out;
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v)
    if (std::isfinite(x)) m = std::max(m, std::abs(x));
  return m;
}

}  // namespace

Section BuildMotionSection(const SectionInput& in) {
  Section s;
  const JsonField doc(in.document->json, in.document->source);
  const std::vector<double> t = doc["t_s"].AsDoubles();
  if (t.empty()) doc["t_s"].Fail("the trajectory has no samples");
  for (size_t i = 1; i < t.size(); ++i) {
    if (!(t[i] > t[i - 1]))
      doc["t_s"].At(i).Fail(fmt::format("times must increase, got {} after {}", t[i], t[i - 1]));
  }
  const size_t joints = doc["q_deg"].ArraySize();
  if (joints == 0) doc["q_deg"].Fail("no joints");
  const auto q = JointSeries(doc, "q_deg", joints, t.size(), false);
  const auto qd = JointSeries(doc, "qd_deg_s", joints, t.size(), false);
  const auto qdd = JointSeries(doc, "qdd_deg_s2", joints, t.size(), false);

  s.title = "Motion: a planned trajectory";
  s.provenance = {
      {"trajectory", doc.StringOr("source_file", in.document->source)},
      {"robot", doc.StringOr("robot", "")},
      {"written by",
       doc.Has("pickplace_version") ? "pickplace " + doc["pickplace_version"].AsString() : ""}};

  nlohmann::json limits = nlohmann::json::array();
  std::vector<std::string> names;
  if (const auto js = doc.Find("joints")) {
    if (js->ArraySize() != joints)
      js->Fail(fmt::format("must describe the {} joints, got {}", joints, js->ArraySize()));
    for (size_t j = 0; j < joints; ++j) {
      const JsonField l = js->At(j);
      names.push_back(l.StringOr("name", fmt::format("J{}", j + 1)));
      limits.push_back({{"name", names.back()},
                        {"min_deg", l["min_deg"].AsDouble()},
                        {"max_deg", l["max_deg"].AsDouble()},
                        {"max_velocity_deg_s", l["max_velocity_deg_s"].AsDouble()},
                        {"max_acceleration_deg_s2", l["max_acceleration_deg_s2"].AsDouble()}});
    }
  } else {
    for (size_t j = 0; j < joints; ++j) names.push_back(fmt::format("J{}", j + 1));
    s.notes.push_back("no joint limits in the document: the figures show the motion alone");
  }

  nlohmann::json stats = nlohmann::json::array();
  Table lt({"joint", "range [deg]", "limits [deg]", "peak |velocity| [deg/s]", "of its limit",
            "peak |acceleration| [deg/s&sup2;]", "of its limit", "within limits"});
  bool all_within = true;
  for (size_t j = 0; j < joints; ++j) {
    const double lo = *std::min_element(q[j].begin(), q[j].end());
    const double hi = *std::max_element(q[j].begin(), q[j].end());
    const double v = MaxAbs(qd[j]), a = MaxAbs(qdd[j]);
    nlohmann::json st = {{"joint", names[j]},
                         {"min_deg", lo},
                         {"max_deg", hi},
                         {"peak_velocity_deg_s", v},
                         {"peak_acceleration_deg_s2", a}};
    std::vector<std::string> row = {Escape(names[j]), fmt::format("{:.2f} .. {:.2f}", lo, hi)};
    if (!limits.empty()) {
      const nlohmann::json& l = limits[j];
      const double vmax = l["max_velocity_deg_s"], amax = l["max_acceleration_deg_s2"];
      const double qmin = l["min_deg"], qmax = l["max_deg"];
      const double span = qmax - qmin;
      const bool within =
          lo >= qmin - kLimitTolerance * span && hi <= qmax + kLimitTolerance * span &&
          v <= vmax * (1.0 + kLimitTolerance) && a <= amax * (1.0 + kLimitTolerance);
      all_within = all_within && within;
      st["velocity_fraction"] = v / vmax;
      st["acceleration_fraction"] = a / amax;
      st["within_limits"] = within;
      row.insert(row.end(),
                 {fmt::format("{:.0f} .. {:.0f}", qmin, qmax), Num(v, 1),
                  fmt::format("{:.0f} %", 100.0 * v / vmax), Num(a, 1),
                  fmt::format("{:.0f} %", 100.0 * a / amax), within ? "yes" : "<b>no</b>"});
    } else {
      row.insert(row.end(), {"\u2013", Num(v, 1), "\u2013", Num(a, 1), "\u2013", "\u2013"});
    }
    stats.push_back(st);
    lt.Row(row);
  }

  nlohmann::json qj = nlohmann::json::array(), qdj = nlohmann::json::array(),
                 qddj = nlohmann::json::array();
  for (size_t j = 0; j < joints; ++j) {
    qj.push_back(q[j]);
    qdj.push_back(qd[j]);
    qddj.push_back(qdd[j]);
  }
  const double duration = t.back() - t.front();
  s.data = {{"names", names}, {"limits", limits},       {"t_s", t},
            {"q_deg", qj},    {"qd_deg_s", qdj},        {"qdd_deg_s2", qddj},
            {"stats", stats}, {"duration_s", duration}, {"samples", t.size()}};
  if (!limits.empty()) s.data["within_limits"] = all_within;

  std::string& h = s.body_html;
  h += fmt::format("<p>{} samples over {:.3f} s{}.</p>", t.size(), duration,
                   limits.empty() ? ""
                   : all_within   ? ", every joint within its limits"
                                  : ", <b>a joint exceeds a limit</b>");
  h += lt.Html();
  h += "<div class=\"pp-figures\">";
  h += Figure("jointSeries", "q_deg", "Joint positions [deg] with their limits (dashed).", "");
  h += Figure("jointSeries", "qd_deg_s",
              "Joint velocities [deg/s] with their nominal limits (dashed).", "");
  h += Figure("jointSeries", "qdd_deg_s2",
              "Joint accelerations [deg/s&sup2;] with their nominal limits (dashed).", "");

  if (doc.Has("measured_q_deg")) {
    s.title = "Motion: an executed trajectory";
    const auto measured = JointSeries(doc, "measured_q_deg", joints, t.size(), true);
    nlohmann::json err = nlohmann::json::array();
    nlohmann::json err_stats = nlohmann::json::array();
    Table et({"joint", "samples", "RMS error [deg]", "max |error| [deg]", "mean error [deg]"});
    for (size_t j = 0; j < joints; ++j) {
      std::vector<double> e(t.size());
      nlohmann::json ej = nlohmann::json::array();
      for (size_t i = 0; i < t.size(); ++i) {
        e[i] = measured[j][i] - q[j][i];
        ej.push_back(std::isfinite(e[i]) ? nlohmann::json(e[i]) : nullptr);
      }
      std::vector<double> abs_e;
      for (double x : e) abs_e.push_back(std::abs(x));
      const Stats se = Describe(e), sa = Describe(abs_e);
      err.push_back(ej);
      err_stats.push_back({{"joint", names[j]},
                           {"count", sa.count},
                           {"rms_deg", sa.count ? nlohmann::json(sa.rms) : nullptr},
                           {"max_abs_deg", sa.count ? nlohmann::json(sa.max) : nullptr},
                           {"mean_deg", se.count ? nlohmann::json(se.mean) : nullptr}});
      et.Row({Escape(names[j]), std::to_string(sa.count), Num(sa.rms, 3), Num(sa.max, 3),
              Num(se.mean, 3)});
    }
    s.data["error_deg"] = err;
    s.data["error_stats"] = err_stats;
    h += Figure("jointSeries", "error_deg",
                "Tracking error: measured &minus; planned joint angle [deg] over time.", et.Html());
  }
  h += "</div>";
  return s;
}

}  // namespace pickplace::report::internal
