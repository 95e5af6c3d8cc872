#include "cli/report_html.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <vector>

namespace crashsim::cli {
namespace {

namespace fs = std::filesystem;

// Markers for figure and table numbers, replaced in document order once the template is filled. Control
// characters never survive html_escape, so no input text can forge one.
constexpr const char* kFigureMark = "\x01" "F";
constexpr const char* kTableMark = "\x01" "T";

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "–";
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  std::string s = b;
  if (s[0] == '-') s.replace(0, 1, "−");  // a true minus sign
  return s;
}

std::string general(double v) {
  if (!std::isfinite(v)) return "–";
  char b[48];
  std::snprintf(b, sizeof b, "%.4g", v);
  std::string s = b;
  if (s[0] == '-') s.replace(0, 1, "−");
  return s;
}

std::string opt_fixed(const std::optional<double>& v, int decimals, const std::string& none = "–") {
  return v ? fixed(*v, decimals) : none;
}

std::string esc(const std::string& s) { return html_escape(s); }
// A unit for print: "m^2" as "m²".
std::string unit(std::string u) {
  for (const auto& [from, to] : {std::make_pair("^2", "²"), std::make_pair("^3", "³")})
    for (size_t p = u.find(from); p != std::string::npos; p = u.find(from, p)) u.replace(p, 2, to);
  return esc(u);
}
std::string code(const std::string& s) { return "<code>" + esc(s) + "</code>"; }
// A JSON pointer that may break after each "/" on a narrow screen.
std::string pointer(const std::string& s) {
  std::string h = "<code class=\"pointer\">";
  for (size_t at = 0; at < s.size();) {
    const size_t slash = s.find('/', at + 1);
    h += (at ? "<wbr />" : "") + esc(s.substr(at, slash == std::string::npos ? std::string::npos : slash - at));
    at = slash == std::string::npos ? s.size() : slash;
  }
  return h + "</code>";
}

struct Table {
  std::string id, caption, css_class;
  std::vector<std::string> head;               // escaped HTML
  std::vector<std::vector<std::string>> rows;  // escaped HTML cells
  std::vector<bool> numeric;                   // right-aligned columns
};

std::string table_html(const Table& t) {
  // The caption outside the scrolling box: on a phone it wraps to the screen while a wide table scrolls.
  std::string h = "<figure class=\"table\" id=\"" + t.id + "\"><figcaption><span class=\"label\">Table " + kTableMark +
                  ".</span> " + t.caption + "</figcaption>\n<div class=\"table-wrap\"><table class=\"" + t.css_class +
                  "\">\n<thead><tr>";
  const auto cls = [&](size_t c) { return c < t.numeric.size() && t.numeric[c] ? " class=\"n\"" : ""; };
  for (size_t c = 0; c < t.head.size(); ++c) h += std::string("<th scope=\"col\"") + cls(c) + ">" + t.head[c] + "</th>";
  h += "</tr></thead>\n<tbody>\n";
  for (const auto& row : t.rows) {
    h += "<tr>";
    for (size_t c = 0; c < row.size(); ++c) h += std::string("<td") + cls(c) + ">" + row[c] + "</td>";
    h += "</tr>\n";
  }
  return h + "</tbody></table></div></figure>\n";
}

// Width and height from a PNG's IHDR chunk; InputError when the file is not a PNG.
std::pair<unsigned, unsigned> png_size(const std::string& bytes, const std::string& path) {
  if (bytes.size() < 24 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0 || bytes.compare(12, 4, "IHDR") != 0)
    throw InputError(path + ": not a PNG picture");
  const auto be32 = [&](size_t at) {
    unsigned v = 0;
    for (size_t i = 0; i < 4; ++i) v = v << 8 | static_cast<unsigned char>(bytes[at + i]);
    return v;
  };
  return {be32(16), be32(20)};
}

std::string img_html(const std::string& path, const std::string& alt) {
  const std::string bytes = read_file_bytes(path);
  const auto [w, h] = png_size(bytes, path);
  return "<img src=\"data:image/png;base64," + base64(bytes) + "\" width=\"" + std::to_string(w) + "\" height=\"" +
         std::to_string(h) + "\" alt=\"" + esc(alt) + "\" />";
}

struct Figures {
  std::string dir;  // the report's directory: captions name each picture's file relative to it
  int next_id = 1;
  std::string html(const Figure& f) {
    const std::string id = "fig-" + std::to_string(next_id++);
    return "<figure id=\"" + id + "\">" + img_html(f.path, f.caption) + "<figcaption><span class=\"label\">Figure " +
           kFigureMark + ".</span> " + esc(f.caption) + " <span class=\"file\">(" +
           esc(fs::path(f.path).lexically_relative(dir).generic_string()) + ")</span></figcaption></figure>\n";
  }
  std::string all(const std::vector<Figure>& list) {
    std::string h;
    for (const Figure& f : list) h += html(f);
    return h;
  }
};

std::string results_html(const RunReport& r) {
  Table t{"t-results", "Key results of the run", "results", {"Quantity"}, {}, {false}};
  for (const auto& v : r.vehicles) {
    t.head.push_back(esc(v.name));
    t.numeric.push_back(true);
  }
  const auto row = [&](const std::string& label, const std::function<std::string(const VehicleResult&)>& cell) {
    std::vector<std::string> cells{esc(label)};
    for (const auto& v : r.vehicles) cells.push_back(cell(v));
    t.rows.push_back(cells);
  };
  row("Mass (kg)", [](const VehicleResult& v) { return fixed(v.mass_kg, 0); });
  row("Initial speed (km/h)", [](const VehicleResult& v) { return fixed(v.initial_speed_kmh, 1); });
  row("Stopping distance from the first brake input (m)",
      [](const VehicleResult& v) { return opt_fixed(v.stop_distance_m, 2, "does not stop"); });
  row("Stopping time from the first brake input (s)", [](const VehicleResult& v) { return opt_fixed(v.stop_time_s, 2); });
  row("First brake input at (s)", [](const VehicleResult& v) { return opt_fixed(v.brake_on_s, 3, "never"); });
  row("Largest deceleration (m/s²)", [](const VehicleResult& v) { return fixed(v.max_decel_mps2, 2); });
  row("Path length (m)", [](const VehicleResult& v) { return fixed(v.path_length_m, 2); });
  row("Final position x, y (m)",
      [](const VehicleResult& v) { return fixed(v.final_x_m, 2) + ", " + fixed(v.final_y_m, 2); });
  row("Final heading (deg)", [](const VehicleResult& v) { return fixed(v.final_heading_deg, 1); });
  row("Final speed (km/h)", [](const VehicleResult& v) { return fixed(v.final_speed_kmh, 1); });
  std::string h = "<p class=\"run-end\">The run ends by <strong>" + esc(r.end_reason) + "</strong> after " +
                  fixed(r.duration_s, 3) + " s simulated (" + std::to_string(r.steps) + " steps of " +
                  general(r.dt_s) + " s)" + (r.complete ? "." : ": <strong>incomplete</strong>, " + esc(r.diagnostic) + ".") +
                  "</p>\n" + table_html(t);
  if (!r.impacts.empty()) {
    Table k{"t-impacts", "Guardrail impacts: severity after EN 1317-1 (ASI, THIV, PHD) and impact class", "impacts",
            {"Rail", "Start (s)", "Impact speed (km/h)", "Impact angle (deg)", "Exit speed (km/h)", "Exit angle (deg)",
             "Largest force (kN)", "ASI", "THIV (km/h)", "PHD (g)", "Class"},
            {}, {false, true, true, true, true, true, true, true, true, true, false}};
    for (const auto& i : r.impacts)
      k.rows.push_back({std::to_string(i.rail), fixed(i.t_start_s, 3),
                        fixed(i.speed_mps * kKmhPerMps, 1), fixed(i.angle_rad * kDegPerRad, 1),
                        fixed(i.exit_speed_mps * kKmhPerMps, 1), fixed(i.exit_angle_rad * kDegPerRad, 1),
                        fixed(i.max_force_N / kKN, 1), fixed(i.asi, 2), fixed(i.thiv_mps * kKmhPerMps, 1),
                        fixed(i.phd_mps2 / kGravity, 1), esc(i.severity_class)});
    h += table_html(k);
  }
  if (!r.collisions.empty()) {
    Table c{"t-collisions", "Collisions between vehicles: change of velocity (ΔV) per vehicle", "collisions",
            {"Time (s)", "Vehicles", "Closing speed (km/h)", "ΔV (km/h)", "PDOF (deg)", "EES (km/h)"},
            {}, {true, false, true, true, true, true}};
    const auto list = [](const std::vector<double>& v, int d) {
      std::string s;
      for (double x : v) s += (s.empty() ? "" : " / ") + fixed(x, d);
      return s.empty() ? std::string("–") : s;
    };
    for (const auto& x : r.collisions) {
      std::string names;
      for (const auto& n : x.vehicles) names += (names.empty() ? "" : " / ") + esc(n);
      c.rows.push_back({fixed(x.t_s, 3), names, fixed(x.closing_speed_kmh, 1), list(x.delta_v_kmh, 1),
                        list(x.pdof_deg, 0), list(x.ees_kmh, 1)});
    }
    h += table_html(c);
  }
  return h;
}

std::string inputs_html(const CaseInputs& in) {
  Table t{"t-inputs", "Inputs: every value the case sets that differs from its preset's", "inputs",
          {"Input (JSON pointer)", "Value", "Unit", "Preset's value"}, {}, {}};
  for (const auto& v : in.values)
    t.rows.push_back({pointer(v.pointer), esc(v.value), unit(v.unit), v.preset.empty() ? "–" : esc(v.preset)});
  // Presets as blocks, not a table column: their citations are paragraphs, readable on a phone too.
  std::string p = "<div class=\"presets\">\n<h3>Presets and surfaces used, with the sources their asset files cite</h3>\n";
  for (const auto& s : in.presets) {
    const std::string kind = s.kind == "vehicle" ? "Vehicle preset" : s.kind == "brakes" ? "Brake preset" : "Road surface";
    p += "<div class=\"preset\"><h4>" + kind + " <strong>" + esc(s.name) + "</strong> <span class=\"file\">" +
         (s.file.empty() ? "defined in the case" : code("assets/" + s.file)) + "</span></h4>\n<p>" + esc(s.description) +
         "</p>\n";
    if (!s.sources.empty()) {
      p += "<ul class=\"sources\">";
      for (const auto& [key, text] : s.sources) p += "<li><strong>" + esc(key) + "</strong>: " + esc(text) + "</li>";
      p += "</ul>\n";
    }
    p += "</div>\n";
  }
  return table_html(t) + p + "</div>\n";
}

std::string video_html(const RunReport& r, Figures& figs) {
  if (r.video.empty()) return "";
  const std::string id = "fig-" + std::to_string(figs.next_id++);
  const std::string poster = r.video_poster.empty()
                                 ? "<span class=\"no-poster\">" + esc(r.video) + "</span>"
                                 : img_html(r.video_poster, "Poster frame of the animation");
  return "<figure id=\"" + id + "\" class=\"video\"><a href=\"" + esc(r.video) + "\">" + poster +
         "</a><figcaption><span class=\"label\">Figure " + kFigureMark + ".</span> Animation of the run: <a href=\"" +
         esc(r.video) + "\">" + esc(r.video) + "</a> (a file beside this report; the picture is one of its frames)" +
         "</figcaption></figure>\n";
}

std::string reconstruction_html(const ReconstructionReport& r) {
  std::string h = "<p>The fit " + std::string(r.converged ? "converged" : "<strong>did not converge</strong>") +
                  " after " + std::to_string(r.evaluations) + " evaluations; objective (sum of squared residuals, "
                  "each divided by its tolerance) " + general(r.objective) + ".</p>\n";
  if (!r.warnings.empty()) {
    h += "<ul class=\"warnings\">";
    for (const auto& w : r.warnings) h += "<li>" + esc(w) + "</li>";
    h += "</ul>\n";
  }
  Table t{"t-unknowns", "Fitted unknowns with their intervals (where the objective stays within one unit of its minimum)",
          "unknowns", {"Unknown (JSON pointer)", "Unit", "Fitted value", "Interval", "Determined"}, {},
          {false, false, true, true, false}};
  for (const auto& u : r.unknowns)
    t.rows.push_back({pointer(u.pointer), unit(unit_of_key(u.pointer)), general(u.value),
                      general(u.low) + " … " + general(u.high),
                      u.determined ? "yes" : "<strong>no</strong>: the evidence does not fix it"});
  Table e{"t-evidence", "Evidence and the fitted run's residuals", "evidence",
          {"#", "Kind", "Vehicle", "Item", "Residual", "Residual / tolerance"}, {}, {true, false, false, false, true, true}};
  for (size_t i = 0; i < r.evidence.size(); ++i) {
    const auto& x = r.evidence[i];
    e.rows.push_back({std::to_string(i + 1), esc(x.kind), x.vehicle.empty() ? "–" : esc(x.vehicle), esc(x.item),
                      esc(x.residual), general(x.normalised)});
  }
  return h + table_html(t) + table_html(e);
}

std::string uncertainty_html(const UncertaintyReport& u) {
  std::vector<std::string> names;  // every quantile any output has, ascending as each output lists them
  for (const auto& o : u.outputs)
    for (const auto& q : o.quantiles)
      if (std::find(names.begin(), names.end(), q.name) == names.end()) names.push_back(q.name);
  std::sort(names.begin(), names.end(),
            [](const std::string& a, const std::string& b) { return std::stod(a.substr(1)) < std::stod(b.substr(1)); });
  Table t{"t-distributions", "Distributions of the outputs: mean, standard deviation and quantiles, each quantile "
          "with its bootstrap confidence interval (– : the output does not occur in any sample)", "distributions",
          {"Output", "Unit", "Samples", "Mean", "SD"}, {}, {false, false, true, true, true}};
  for (const auto& n : names) t.head.push_back(esc(n)), t.numeric.push_back(true);
  for (const auto& o : u.outputs) {
    std::vector<std::string> row{pointer(o.name), unit(unit_of_key(o.name)), std::to_string(o.count),
                                 o.count ? general(o.mean) : "–", o.count ? general(o.sd) : "–"};
    for (const auto& n : names) {
      const auto q = std::find_if(o.quantiles.begin(), o.quantiles.end(), [&](const Quantile& x) { return x.name == n; });
      if (q == o.quantiles.end()) row.push_back("–");
      else row.push_back(general(q->value) + (q->ci ? "<br /><span class=\"ci\">(" + general(q->ci->first) + " … " +
                                                          general(q->ci->second) + ")</span>" : ""));
    }
    t.rows.push_back(row);
  }
  return "<p>" + std::to_string(u.samples) + " samples, " + std::to_string(u.failed) + " of them failed.</p>\n" +
         table_html(t);
}

std::string sensitivities_html(const UncertaintyReport& u) {
  if (u.sensitivities.empty()) return "";
  Table t{"t-sensitivities", "Sensitivities: rank correlation and first-order (variance-based) index of each input",
          "sensitivities", {"Output", "Input", "Rank correlation", "First-order index"}, {}, {false, false, true, true}};
  for (const auto& s : u.sensitivities)
    if (s.rank_correlation || s.first_order)  // an output that never varies has none
      t.rows.push_back({pointer(s.output), pointer(s.input), s.rank_correlation ? general(*s.rank_correlation) : "–",
                        s.first_order ? general(*s.first_order) : "–"});
  return table_html(t);
}

std::string provenance_html(const ReportData& d, const std::string& report_command) {
  Table t{"t-provenance", "Provenance: what produced these results, and where", "provenance", {"Item", "Value"}, {}, {}};
  const auto row = [&](const std::string& k, const std::string& html) { t.rows.push_back({esc(k), html}); };
  row("Results written by", esc("crashsim " + d.tool_version));
  row("Report written by", esc(std::string("crashsim ") + CRASHSIM_VERSION));
  if (d.run && !d.run->case_file.empty()) row("Case file", code(d.run->case_file));
  row("Case SHA-256", "<code class=\"hash\">" + esc(d.case_sha256.empty() ? "not recorded" : d.case_sha256) + "</code>");
  if (d.info) {
    const RecordedInfo& i = *d.info;
    row("Command line", i.command.empty() ? "not recorded" : code(i.command));
    std::string machine = i.host;
    if (i.cores) machine += ", " + std::to_string(i.cores) + " cores";
    if (!i.system.empty()) machine += ", " + i.system;
    row("Machine", esc(machine));
    row("Build", esc(i.build_type + (i.compiler.empty() ? "" : ", compiler " + i.compiler)));
    row("Wall-clock time of the run (s)", fixed(i.wall_s, 2));
  }
  row("Report command", code(report_command));
  return table_html(t);
}

}  // namespace

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default:
        if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f) out += "\xEF\xBF\xBD";
        else out += ch;
    }
  }
  return out;
}

std::string base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    unsigned v = 0;
    for (size_t j = 0; j < 3; ++j) v = v << 8 | (j < n ? static_cast<unsigned char>(bytes[i + j]) : 0u);
    for (size_t j = 0; j < 4; ++j) out += j <= n ? k[(v >> (18 - 6 * j)) & 63] : '=';
  }
  return out;
}

std::string fill_template(const std::string& tmpl, const std::string& tmpl_path, const Slots& slots) {
  const auto line_of = [&](size_t at) { return std::to_string(1 + std::count(tmpl.begin(), tmpl.begin() + at, '\n')); };
  const auto fail = [&](size_t at, const std::string& what) {
    throw InputError(tmpl_path + ": line " + line_of(at) + ": " + what);
  };
  const auto slot = [&](const std::string& name, size_t at) -> const Slot& {
    const auto it = slots.find(name);
    if (it == slots.end()) fail(at, "unknown placeholder {{" + name + "}} (docs/report.md lists them)");
    return it->second;
  };
  // Expands tmpl[from, to): the blocks of a section are expanded only when it is kept.
  std::function<std::string(size_t, size_t)> expand = [&](size_t from, size_t to) {
    std::string out;
    size_t at = from;
    while (at < to) {
      const size_t open = tmpl.find("{{", at);
      if (open == std::string::npos || open >= to) {
        out.append(tmpl, at, to - at);
        break;
      }
      out.append(tmpl, at, open - at);
      const size_t close = tmpl.find("}}", open);
      if (close == std::string::npos || close >= to) fail(open, "{{ without a closing }}");
      std::string name = tmpl.substr(open + 2, close - open - 2);
      if (name.empty()) fail(open, "empty placeholder {{}}");
      if (name[0] == '!') {  // a comment: dropped, with the line break after it
        at = close + 2 + (tmpl.compare(close + 2, 1, "\n") == 0 ? 1 : 0);
        continue;
      }
      if (name[0] == '/') fail(open, "{{" + name + "}} closes a section that was not opened");
      if (name[0] != '?') {
        const Slot& s = slot(name, open);
        out += s.fragment ? s.content : html_escape(s.content);
        at = close + 2;
        continue;
      }
      name.erase(0, 1);
      const std::string end_tag = "{{/" + name + "}}";
      const size_t end = tmpl.find(end_tag, close);
      if (end == std::string::npos || end >= to) fail(open, "{{?" + name + "}} without its " + end_tag);
      if (!slot(name, open).content.empty()) out += expand(close + 2, end);
      at = end + end_tag.size();
    }
    return out;
  };
  std::string html = expand(0, tmpl.size());
  for (const auto& [mark, count] : {std::make_pair(kFigureMark, 0), std::make_pair(kTableMark, 0)}) {
    int n = count;
    for (size_t p = html.find(mark); p != std::string::npos; p = html.find(mark, p))
      html.replace(p, 2, std::to_string(++n));
  }
  return html;
}

Slots report_slots(const ReportData& d, const std::string& css, const std::string& report_command) {
  Slots s;
  const auto text = [&](const char* k, const std::string& v) { s[k] = Slot{v, false}; };
  const auto html = [&](const char* k, const std::string& v) { s[k] = Slot{v, true}; };
  text("title", d.title);
  text("description", d.inputs ? d.inputs->description : "");
  text("tool_version", d.tool_version);
  text("case_sha256", d.case_sha256);
  text("case_file", d.run ? d.run->case_file : "");
  html("css", css);
  html("inputs", d.inputs ? inputs_html(*d.inputs) : "");
  Figures figs{d.dir};
  html("run", d.run ? "run" : "");
  html("results", d.run ? results_html(*d.run) : "");
  html("run_figures", d.run ? figs.all(d.run->figures) : "");
  html("video", d.run ? video_html(*d.run, figs) : "");
  html("reconstruction", d.reconstruction ? reconstruction_html(*d.reconstruction) : "");
  html("reconstruction_figures", d.reconstruction ? figs.all(d.reconstruction->figures) : "");
  html("uncertainty", d.uncertainty ? uncertainty_html(*d.uncertainty) : "");
  html("sensitivities", d.uncertainty ? sensitivities_html(*d.uncertainty) : "");
  html("uncertainty_figures", d.uncertainty ? figs.all(d.uncertainty->figures) : "");
  html("provenance", provenance_html(d, report_command));
  return s;
}

}  // namespace crashsim::cli
