#pragma once
// Internal: a minimal SVG canvas (lines, rectangles, markers, text) and axis
// helpers, shared by the report's charts (report_svg.cpp) and the block
// history's figure (history_svg.cpp). Plain SVG text: no plotting library,
// no external fonts or scripts.
#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

#include "report_charts.hpp"

namespace standcal::report::charts {

inline constexpr const char* kFont = "DejaVu Sans, Arial, sans-serif";
inline std::string F(double v) {  // coordinates: 0.1 px is plenty
  return fmt::format("{:.1f}", v);
}

class Svg {
 public:
  Svg(int width, int height) : width_(width), height_(height) {
    s_ = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(width) + "\" height=\"" +
         std::to_string(height) + "\" viewBox=\"0 0 " + std::to_string(width) + " " + std::to_string(height) +
         "\" font-family=\"" + kFont + "\">\n";
    s_ += "<rect width=\"" + std::to_string(width) + "\" height=\"" + std::to_string(height) + "\" fill=\"white\"/>\n";
  }
  void Line(double x1, double y1, double x2, double y2, const char* colour, double w = 1, const char* dash = nullptr) {
    s_ += "<line x1=\"" + F(x1) + "\" y1=\"" + F(y1) + "\" x2=\"" + F(x2) + "\" y2=\"" + F(y2) + "\" stroke=\"" +
          colour + "\" stroke-width=\"" + F(w) + "\"" +
          (dash ? std::string(" stroke-dasharray=\"") + dash + "\"" : "") + "/>\n";
  }
  void Rect(double x, double y, double w, double h, const char* fill, const char* stroke = "none", double opacity = 1) {
    s_ += "<rect x=\"" + F(x) + "\" y=\"" + F(y) + "\" width=\"" + F(std::max(0.0, w)) + "\" height=\"" +
          F(std::max(0.0, h)) + "\" fill=\"" + fill + "\" stroke=\"" + stroke + "\"" +
          (opacity < 1 ? " fill-opacity=\"" + F(opacity) + "\"" : "") + "/>\n";
  }
  void Circle(double x, double y, double r, const char* fill, const char* stroke = "none", double sw = 1) {
    s_ += "<circle cx=\"" + F(x) + "\" cy=\"" + F(y) + "\" r=\"" + F(r) + "\" fill=\"" + fill + "\" stroke=\"" +
          stroke + "\" stroke-width=\"" + F(sw) + "\"/>\n";
  }
  void Cross(double x, double y, double r, const char* colour) {
    Line(x - r, y - r, x + r, y + r, colour, 2.2);
    Line(x - r, y + r, x + r, y - r, colour, 2.2);
  }
  void Diamond(double x, double y, double r, const char* fill, const char* stroke) {
    s_ += "<polygon points=\"" + F(x) + "," + F(y - r) + " " + F(x + r) + "," + F(y) + " " + F(x) + "," + F(y + r) +
          " " + F(x - r) + "," + F(y) + "\" fill=\"" + fill + "\" stroke=\"" + stroke + "\" stroke-width=\"1.5\"/>\n";
  }
  void Triangle(double x, double y, double r, bool pointing_right, const char* fill) {
    const double d = pointing_right ? r : -r;
    s_ += "<polygon points=\"" + F(x + d) + "," + F(y) + " " + F(x - d) + "," + F(y - r) + " " + F(x - d) + "," +
          F(y + r) + "\" fill=\"" + fill + "\"/>\n";
  }
  // anchor: start | middle | end
  void Text(double x, double y, std::string_view text, int size = 12, const char* anchor = "start",
            const char* colour = "#222", const char* weight = "normal", double rotate = 0) {
    s_ += "<text x=\"" + F(x) + "\" y=\"" + F(y) + "\" font-size=\"" + std::to_string(size) + "\" text-anchor=\"" +
          anchor + "\" fill=\"" + colour + "\"" +
          (std::string(weight) != "normal" ? std::string(" font-weight=\"") + weight + "\"" : "") +
          (rotate != 0 ? " transform=\"rotate(" + F(rotate) + " " + F(x) + " " + F(y) + ")\"" : "") + ">" +
          XmlEscape(text) + "</text>\n";
  }
  void Raw(const std::string& s) { s_ += s; }
  Chart Done() {
    s_ += "</svg>";
    return Chart{std::move(s_), width_, height_};
  }

 private:
  int width_, height_;
  std::string s_;
};

// A "nice" tick step (1, 2 or 5 × 10^k) giving about `target` intervals over `range`.
inline double NiceStep(double range, int target) {
  if (!(range > 0)) return 1;
  const double raw = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double r = raw / mag;
  return (r < 1.5 ? 1 : r < 3.5 ? 2 : r < 7.5 ? 5 : 10) * mag;
}

inline std::string Tick(double v) {
  if (std::abs(v) < 1e-12) return "0";
  std::string s = fmt::format("{:g}", v);
  if (s[0] == '-') s = "\u2212" + s.substr(1);  // a real minus sign
  return s;
}

}  // namespace standcal::report::charts
