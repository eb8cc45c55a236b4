#include "eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"

namespace dimkit::eval {
namespace {
using nlohmann::json;

// Fixed palette (ColorBrewer Set1 and Dark2) so a run keeps its colour between reports.
const char* kColors[] = {"#e41a1c", "#377eb8", "#4daf4a", "#984ea3", "#ff7f00", "#a65628",
                         "#f781bf", "#1b9e77", "#d95f02", "#7570b3", "#66a61e", "#e6ab02"};

std::string Num(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string CsvCell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

struct Column {
  std::string key, title;
  bool lower_is_better;
  int decimals;
};

std::string Label(const ReportRun& r) {
  return r.eval.value("label", std::string()).empty() ? r.source : r.eval["label"].get<std::string>();
}

std::string Tag(const ReportRun& r, const std::string& tag) {
  if (!r.eval.contains("tags") || !r.eval["tags"].contains(tag)) return "";
  const json& v = r.eval["tags"][tag];
  return v.is_string() ? v.get<std::string>() : v.dump();
}

std::optional<double> Value(const ReportRun& r, const std::string& key) {
  const json& m = r.eval["metrics"];
  if (!m.contains(key) || m[key].is_null()) return std::nullopt;
  return m[key].get<double>();
}

using Series = std::vector<std::tuple<std::string, std::string, std::vector<std::pair<double, double>>>>;

// Polyline SVG plot; series = (label, colour, points). legend = false for the panels of small
// multiples (their legend is drawn once, above them).
std::string SvgPlot(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                    double xmax, double ymax, const Series& series, bool legend = true) {
  const int W = legend ? 720 : 400, H = legend ? 360 : 260, L = 55, R = legend ? 230 : 12, T = 30, B = 40;
  const double pw = W - L - R, ph = H - T - B;
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
    << "\" viewBox=\"0 0 " << W << " " << H << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  s << "<text x=\"" << L << "\" y=\"18\" font-size=\"13\" font-weight=\"bold\">" << Escape(title) << "</text>\n";
  s << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (int k = 0; k <= 5; ++k) {
    const double fx = L + pw * k / 5, fy = T + ph - ph * k / 5;
    s << "<line x1=\"" << Num(fx, 1) << "\" y1=\"" << T << "\" x2=\"" << Num(fx, 1) << "\" y2=\"" << T + ph
      << "\" stroke=\"#ddd\"/>\n";
    s << "<line x1=\"" << L << "\" y1=\"" << Num(fy, 1) << "\" x2=\"" << L + pw << "\" y2=\"" << Num(fy, 1)
      << "\" stroke=\"#ddd\"/>\n";
    s << "<text x=\"" << Num(fx, 1) << "\" y=\"" << T + ph + 14 << "\" text-anchor=\"middle\">"
      << Num(xmax * k / 5, xmax >= 10 ? 0 : 1) << "</text>\n";
    s << "<text x=\"" << L - 5 << "\" y=\"" << Num(fy + 4, 1) << "\" text-anchor=\"end\">"
      << Num(ymax * k / 5, ymax >= 10 ? 0 : 1) << "</text>\n";
  }
  s << "<text x=\"" << L + pw / 2 << "\" y=\"" << H - 8 << "\" text-anchor=\"middle\">" << Escape(xlabel) << "</text>\n";
  s << "<text transform=\"translate(14," << T + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
    << Escape(ylabel) << "</text>\n";
  int row = 0;
  for (const auto& [label, colour, pts] : series) {
    s << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"1.6\" points=\"";
    for (const auto& [x, y] : pts)
      s << Num(L + pw * std::min(x / xmax, 1.0), 1) << "," << Num(T + ph - ph * std::min(y / ymax, 1.0), 1) << " ";
    s << "\"/>\n";
    if (!legend) continue;
    const double ly = T + 12 + 15 * row++;
    s << "<line x1=\"" << L + pw + 10 << "\" y1=\"" << ly << "\" x2=\"" << L + pw + 28 << "\" y2=\"" << ly
      << "\" stroke=\"" << colour << "\" stroke-width=\"2\"/>\n";
    s << "<text x=\"" << L + pw + 32 << "\" y=\"" << ly + 4 << "\">" << Escape(label.substr(0, 30)) << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace

void ReportOptions::Check() const {
  DIMKIT_REQUIRE(thumbnail_px >= 16 && thumbnail_px <= 4096, "--thumbnail: expected 16 to 4096 pixels");
}

std::string Base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
    out += k[v >> 18]; out += k[(v >> 12) & 63]; out += k[(v >> 6) & 63]; out += k[v & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t v = uint8_t(in[i]) << 16;
    out += k[v >> 18]; out += k[(v >> 12) & 63]; out += "==";
  } else if (i + 2 == in.size()) {
    const uint32_t v = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8);
    out += k[v >> 18]; out += k[(v >> 12) & 63]; out += k[(v >> 6) & 63]; out += '=';
  }
  return out;
}

void CheckEvalJson(const json& j, const std::string& source) {
  DIMKIT_REQUIRE(j.is_object() && j.value("dimkit", "") == "eval", source,
                 ": not a dimkit eval result (expected \"dimkit\": \"eval\"; write one with "
                 "'dimkit eval --json')");
  DIMKIT_REQUIRE(j.contains("metrics") && j["metrics"].is_object(), source,
                 ": field 'metrics' is missing or not an object");
  for (const char* k : {"mae", "sigma", "nmad", "completeness", "n_evaluated"})
    DIMKIT_REQUIRE(j["metrics"].contains(k), source, ": field 'metrics.", k, "' is missing");
  DIMKIT_REQUIRE(j.contains("gsd") && j["gsd"].is_number(), source, ": field 'gsd' is missing");
  DIMKIT_REQUIRE(j.contains("histogram") && j["histogram"].contains("cumulative"), source,
                 ": field 'histogram.cumulative' is missing");
}

ReportFiles BuildReport(const std::vector<ReportRun>& runs, const ReportOptions& o,
                        const std::function<std::string(const std::string&)>& load_png) {
  o.Check();
  DIMKIT_REQUIRE(!runs.empty(), "report: no eval result given");
  for (const ReportRun& r : runs) CheckEvalJson(r.eval, r.source);

  // Columns: the paper's, with every D_x any run has, in increasing x.
  std::vector<Column> cols = {{"mae", "&mu; (MAE)", true, 4}, {"sigma", "&sigma;", true, 4},
                              {"nmad", "NMAD", true, 4}};
  std::map<double, std::string> dkeys;
  for (const ReportRun& r : runs)
    for (auto it = r.eval["metrics"].begin(); it != r.eval["metrics"].end(); ++it)
      if (it.key().rfind("d_", 0) == 0) dkeys[std::stod(it.key().substr(2))] = it.key();
  for (const auto& [x, key] : dkeys) cols.push_back({key, "D<sub>" + key.substr(2) + "&times;GSD</sub> %", false, 2});
  cols.push_back({"completeness", "completeness %", false, 2});

  // Grouping tag: as asked, else "views" when every run has it.
  std::string group = o.group_by;
  if (group.empty()) {
    bool all = true;
    for (const ReportRun& r : runs) all &= !Tag(r, "views").empty();
    if (all) group = "views";
  }
  std::vector<size_t> order(runs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  if (!group.empty())
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return Tag(runs[a], group) < Tag(runs[b], group); });

  // Best per column within each group.
  std::map<std::pair<std::string, std::string>, double> best;
  for (size_t i : order) {
    const std::string g = group.empty() ? "" : Tag(runs[i], group);
    for (const Column& c : cols) {
      const auto v = Value(runs[i], c.key);
      if (!v) continue;
      const auto key = std::make_pair(g, c.key);
      auto it = best.find(key);
      const double cmp = c.lower_is_better ? std::abs(*v) : *v;
      if (it == best.end() || (c.lower_is_better ? cmp < it->second : cmp > it->second)) best[key] = cmp;
    }
  }
  auto is_best = [&](size_t i, const Column& c) {
    const auto v = Value(runs[i], c.key);
    if (!v) return false;
    const std::string g = group.empty() ? "" : Tag(runs[i], group);
    const double cmp = c.lower_is_better ? std::abs(*v) : *v;
    return std::abs(cmp - best[{g, c.key}]) <= 1e-12 * std::max(1.0, std::abs(cmp));
  };
  auto cell = [&](size_t i, const Column& c) {
    const auto v = Value(runs[i], c.key);
    return v ? Num(*v, c.decimals) : std::string("null");
  };

  ReportFiles f;
  // ---- Markdown --------------------------------------------------------------------------
  std::ostringstream md;
  md << "# " << o.title << "\n\n";
  auto plain = [](std::string t) {
    for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
             {"&mu;", "mu"}, {"&sigma;", "sigma"}, {"&times;", "x"}, {"<sub>", "_"}, {"</sub>", ""}})
      for (size_t p; (p = t.find(from)) != std::string::npos;) t.replace(p, from.size(), to);
    return t;
  };
  md << "| run |" << (group.empty() ? "" : " " + group + " |");
  for (const Column& c : cols) md << " " << plain(c.title) << " |";
  md << "\n|---|" << (group.empty() ? "" : "---|");
  for (size_t k = 0; k < cols.size(); ++k) md << "---:|";
  md << "\n";
  for (size_t i : order) {
    md << "| " << Label(runs[i]) << " |" << (group.empty() ? "" : " " + Tag(runs[i], group) + " |");
    for (const Column& c : cols) md << " " << (is_best(i, c) ? "**" + cell(i, c) + "**" : cell(i, c)) << " |";
    md << "\n";
  }
  md << "\nUnits: those of the rasters (metres for depth and height maps). GSD = "
     << runs[order[0]].eval["gsd"].get<double>() << "; inlier threshold = "
     << runs[order[0]].eval.value("inlier_threshold", 0.0)
     << ". mu, sigma and NMAD over the inliers; D_x and completeness in percent of the evaluated "
        "pixels. Bold: best in its group.\n";
  for (const ReportSection& sec : o.sections) {
    md << "\n## " << sec.title << "\n\n";
    for (const std::string& p : sec.paragraphs) md << p << "\n\n";
    if (sec.header.empty()) continue;
    md << "|";
    for (const std::string& c : sec.header) md << " " << c << " |";
    md << "\n|";
    for (size_t k = 0; k < sec.header.size(); ++k) md << (k == 0 ? "---|" : "---:|");
    md << "\n";
    for (const auto& row : sec.rows) {
      md << "|";
      for (const std::string& c : row) md << " " << c << " |";
      md << "\n";
    }
  }
  f.markdown = md.str();

  // ---- CSV -------------------------------------------------------------------------------
  std::set<std::string> tag_names, metric_names;
  for (const ReportRun& r : runs) {
    if (r.eval.contains("tags"))
      for (auto it = r.eval["tags"].begin(); it != r.eval["tags"].end(); ++it) tag_names.insert(it.key());
    for (auto it = r.eval["metrics"].begin(); it != r.eval["metrics"].end(); ++it) metric_names.insert(it.key());
  }
  std::ostringstream csv;
  csv << "label,source";
  for (const auto& t : tag_names) csv << ",tag:" << CsvCell(t);
  for (const auto& m : metric_names) csv << "," << m;
  csv << "\n";
  for (size_t i : order) {
    csv << CsvCell(Label(runs[i])) << "," << CsvCell(runs[i].source);
    for (const auto& t : tag_names) csv << "," << CsvCell(Tag(runs[i], t));
    for (const auto& m : metric_names) {
      const json& v = runs[i].eval["metrics"].value(m, json(nullptr));
      csv << "," << (v.is_number() ? Num(v.get<double>(), 6) : std::string(""));
    }
    csv << "\n";
  }
  f.csv = csv.str();

  // ---- HTML ------------------------------------------------------------------------------
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << Escape(o.title)
    << "</title>\n<style>body{font-family:sans-serif;margin:2em;color:#222}"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px}"
       "td.n{text-align:right;font-variant-numeric:tabular-nums}tr.g td{background:#eef}"
       ".thumbs{display:flex;flex-wrap:wrap;gap:12px}.thumbs figure{margin:0}"
       "figcaption{font-size:12px;color:#555}.panels{display:flex;flex-wrap:wrap;gap:8px}"
       ".legend span{margin-right:16px;white-space:nowrap}table.grid td{vertical-align:top}"
       "table.grid{width:100%}table.grid img{width:100%}</style></head><body>\n";
  h << "<h1>" << Escape(o.title) << "</h1>\n<table>\n<tr><th>run</th>";
  if (!group.empty()) h << "<th>" << Escape(group) << "</th>";
  for (const Column& c : cols) h << "<th>" << c.title << "</th>";
  h << "</tr>\n";
  std::string last_group = "\x01";
  for (size_t i : order) {
    const std::string g = group.empty() ? "" : Tag(runs[i], group);
    if (!group.empty() && g != last_group) {
      h << "<tr class=\"g\"><td colspan=\"" << cols.size() + 2 << "\">" << Escape(group) << " = "
        << Escape(g) << "</td></tr>\n";
      last_group = g;
    }
    h << "<tr><td>" << Escape(Label(runs[i])) << "</td>";
    if (!group.empty()) h << "<td>" << Escape(g) << "</td>";
    for (const Column& c : cols)
      h << "<td class=\"n\">" << (is_best(i, c) ? "<b>" + cell(i, c) + "</b>" : cell(i, c)) << "</td>";
    h << "</tr>\n";
  }
  h << "</table>\n<p>Units: those of the rasters (metres for depth and height maps). &mu;, "
       "&sigma; and NMAD over the inliers (|e| &lt; threshold); D<sub>x</sub> = share of evaluated "
       "pixels with |e| &le; x&times;GSD; completeness = inliers / evaluated. Bold: best in its group.</p>\n";
  for (const ReportSection& sec : o.sections) {
    h << "<h2>" << Escape(sec.title) << "</h2>\n";
    for (const std::string& p : sec.paragraphs) h << "<p>" << Escape(p) << "</p>\n";
    if (sec.header.empty()) continue;
    h << "<table>\n<tr>";
    for (const std::string& c : sec.header) h << "<th>" << Escape(c) << "</th>";
    h << "</tr>\n";
    for (const auto& row : sec.rows) {
      h << "<tr>";
      for (size_t k = 0; k < row.size(); ++k) h << (k == 0 ? "<td>" : "<td class=\"n\">") << Escape(row[k]) << "</td>";
      h << "</tr>\n";
    }
    h << "</table>\n";
  }

  // Cumulative curves and histograms, x in multiples of GSD. With groups (view counts), small
  // multiples: one panel per group on the same axes, one colour per method (run label) in every
  // panel, one legend above them; 19 runs on one plot could not be told apart.
  std::vector<std::string> methods, groups;  // first-appearance order
  for (size_t i : order) {
    if (std::find(methods.begin(), methods.end(), Label(runs[i])) == methods.end()) methods.push_back(Label(runs[i]));
    const std::string g = group.empty() ? "" : Tag(runs[i], group);
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  }
  auto colour_of = [&](const std::string& label) {
    const size_t k = std::find(methods.begin(), methods.end(), label) - methods.begin();
    return std::string(kColors[k % (sizeof(kColors) / sizeof(kColors[0]))]);
  };
  std::map<std::string, Series> cum, hist;  // by group
  double xmax = 0, hmax = 0;
  for (size_t i : order) {
    const ReportRun& r = runs[i];
    const double gsd = r.eval["gsd"].get<double>();
    const json& hj = r.eval["histogram"];
    const double bw = hj.value("bin_width", gsd / 4);
    std::vector<std::pair<double, double>> c{{0, 0}}, hh;
    const auto& cv = hj["cumulative"];
    const auto& counts = hj.value("counts", json::array());
    const double ne = r.eval["metrics"].value("n_evaluated", 1.0);
    for (size_t b = 0; b < cv.size(); ++b) {
      c.emplace_back((b + 1) * bw / gsd, cv[b].get<double>());
      if (b < counts.size()) {
        const double pct = 100.0 * counts[b].get<double>() / ne;
        hh.emplace_back(b * bw / gsd, pct);
        hh.emplace_back((b + 1) * bw / gsd, pct);
        hmax = std::max(hmax, pct);
      }
    }
    xmax = std::max(xmax, cv.size() * bw / gsd);
    const std::string g = group.empty() ? "" : Tag(r, group);
    cum[g].emplace_back(Label(r), colour_of(Label(r)), c);
    hist[g].emplace_back(Label(r), colour_of(Label(r)), hh);
  }
  // The curves are flat beyond a few GSD: show up to twice the largest D_x multiplier.
  double max_multiplier = 0;
  for (const auto& [x, key] : dkeys) max_multiplier = std::max(max_multiplier, x);
  if (max_multiplier > 0) xmax = std::min(xmax, 2 * max_multiplier);
  const bool multiples = groups.size() > 1;
  auto legend_html = [&] {
    std::ostringstream l;
    l << "<p class=\"legend\">";
    for (const std::string& m : methods)
      l << "<span><svg width=\"22\" height=\"10\"><line x1=\"0\" y1=\"5\" x2=\"22\" y2=\"5\" stroke=\"" << colour_of(m)
        << "\" stroke-width=\"3\"/></svg> " << Escape(m) << "</span>";
    l << "</p>\n";
    return l.str();
  };
  auto plots = [&](const std::string& heading, const std::string& title, const std::string& ylabel, double ymax,
                   std::map<std::string, Series>& by_group) {
    h << "<h2>" << heading << "</h2>\n";
    if (!multiples) {
      h << SvgPlot(title, "|e| in multiples of GSD", ylabel, std::max(xmax, 1e-9), ymax, by_group[groups.front()]);
      return;
    }
    h << legend_html() << "<div class=\"panels\">\n";
    for (const std::string& g : groups) {
      double panel_max = ymax;
      if (panel_max <= 0) {  // the panel's own highest value
        for (const auto& [label, colour, pts] : by_group[g])
          for (const auto& [x, y] : pts) panel_max = std::max(panel_max, y);
        panel_max = std::max(panel_max * 1.05, 1e-9);
      }
      h << SvgPlot(group + " = " + g, "|e| in multiples of GSD", ylabel, std::max(xmax, 1e-9), panel_max, by_group[g], false);
    }
    h << "</div>\n";
  };
  plots("Cumulative error", "share of evaluated pixels with |e| below x", "% of evaluated pixels", 100, cum);
  // Histograms: each panel scaled to its own highest bin (the GT's spike would flatten the
  // matchers' panels); the y labels give each panel's scale.
  plots("Error histograms", "|e| over the inliers, bins of GSD/4", "% of evaluated pixels per bin",
        multiples ? 0 : std::max(hmax * 1.05, 1e-9), hist);

  // The pictures eval wrote: with groups, a grid per kind, one row per group and one column per
  // method; each caption names the run, its group and its image.
  auto picture = [&](size_t i, const char* key) -> std::string {
    if (!runs[i].eval.contains("outputs") || !runs[i].eval["outputs"].contains(key)) return "";
    std::string png;
    try {
      png = load_png(runs[i].eval["outputs"][key].get<std::string>());
    } catch (const std::exception&) {
      return "";  // moved or deleted since: the report still stands without it
    }
    std::string caption = Label(runs[i]);
    if (!group.empty()) caption += ", " + group + " " + Tag(runs[i], group);
    if (!Tag(runs[i], "image").empty()) caption += ", image " + Tag(runs[i], "image");
    caption += std::string(": ") + (std::string(key) == "error_map" ? "error map" : "hillshade");
    return "<figure><img alt=\"" + std::string(key) + "\" src=\"data:image/png;base64," + Base64(png) +
           "\"><figcaption>" + Escape(caption) + "</figcaption></figure>";
  };
  std::ostringstream pics;
  for (const char* key : {"error_map", "hillshade"}) {
    std::map<std::pair<std::string, std::string>, std::string> cells;  // (group, method) -> figure
    for (size_t i : order) {
      const std::string fig = picture(i, key);
      if (fig.empty()) continue;
      std::string& c = cells[{group.empty() ? "" : Tag(runs[i], group), Label(runs[i])}];
      c += fig;
    }
    if (cells.empty()) continue;
    pics << "<h3>" << (std::string(key) == "error_map" ? "Error maps" : "Hillshades") << "</h3>\n";
    if (!multiples) {
      pics << "<div class=\"thumbs\">\n";
      for (const auto& [k, fig] : cells) pics << fig << "\n";
      pics << "</div>\n";
      continue;
    }
    std::vector<std::string> cols_used;
    for (const std::string& m : methods)
      for (const std::string& g : groups)
        if (cells.count({g, m})) {
          cols_used.push_back(m);
          break;
        }
    pics << "<table class=\"grid\">\n<tr><th>" << Escape(group) << "</th>";
    for (const std::string& m : cols_used) pics << "<th>" << Escape(m) << "</th>";
    pics << "</tr>\n";
    for (const std::string& g : groups) {
      pics << "<tr><th>" << Escape(g) << "</th>";
      for (const std::string& m : cols_used) {
        auto it = cells.find({g, m});
        pics << "<td>" << (it == cells.end() ? "" : it->second) << "</td>";
      }
      pics << "</tr>\n";
    }
    pics << "</table>\n";
  }
  if (!pics.str().empty())
    h << "<h2>Error maps and hillshades</h2>\n<p>Error maps: blue = prediction below the ground truth "
         "(a depth nearer, a height lower), red = above (a depth farther, a height higher), white = 0, "
         "grey = no value.</p>\n"
      << pics.str();
  h << "<h2>Runs</h2>\n<ul>\n";
  for (size_t i : order) {
    h << "<li>" << Escape(Label(runs[i])) << ": <code>" << Escape(runs[i].source) << "</code>";
    if (runs[i].eval.contains("tags") && !runs[i].eval["tags"].empty())
      h << " &mdash; tags <code>" << Escape(runs[i].eval["tags"].dump()) << "</code>";
    h << "</li>\n";
  }
  h << "</ul>\n</body></html>\n";
  f.html = h.str();
  return f;
}

}  // namespace dimkit::eval
