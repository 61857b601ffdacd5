#pragma once
// Figures a person reads, as SVG: panels side by side, each with a title, two axes with ticks,
// tick labels and an axis label that carries the unit ("x (px)", "residual (arcsec)"), and
// primitives in DATA coordinates (points, lines, arrows, bars, polylines, a scale arrow, a
// legend). One small writer; what to plot is the caller's (tools/startrack/cmd_calibrate.cpp).
// Files are written through a temporary file and a rename.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace startrack::adapters::svg {

struct Axis {
  std::string label;  // with the unit, e.g. "x (px)"
  double lo = 0.0, hi = 1.0;
  bool downwards = false;  // y only: lo at the top (image rows)
};

class Plot {
 public:
  // equal_aspect: one data unit is as long on x as on y (a detector).
  Plot(std::string title, Axis x, Axis y, bool equal_aspect = false);

  void point(double x, double y, const std::string& colour, double radius_px = 1.5);
  void line(double x0, double y0, double x1, double y1, const std::string& colour,
            double width_px = 1.0);
  void arrow(double x0, double y0, double x1, double y1, const std::string& colour);
  void bar(double x0, double x1, double y0, double y1, const std::string& colour);
  void polyline(const std::vector<std::pair<double, double>>& xy, const std::string& colour);
  // An arrow of `length` data units along +x at the lower right of the panel, labelled.
  void scale_arrow(double length, const std::string& label, const std::string& colour);
  void legend(const std::string& text, const std::string& colour);
  void note(const std::string& text);  // a line of text under the panel

  // The panel's SVG group at horizontal offset `left_px` of the document.
  std::string render(double left_px, double top_px) const;

  static constexpr double kWidthPx = 480.0, kHeightPx = 420.0;

 private:
  double sx(double x) const;
  double sy(double y) const;
  std::string title_;
  Axis x_, y_;
  double plot_w_ = 0.0, plot_h_ = 0.0;  // the data area, px
  std::vector<std::string> body_;
  std::vector<std::pair<std::string, std::string>> legend_;
  std::vector<std::string> notes_;
};

// Nice tick values (1, 2, 5 x 10^n steps) covering [lo, hi], about `count` of them.
std::vector<double> ticks(double lo, double hi, int count = 5);

// Text with &, <, >, ' and " escaped for XML.
std::string escaped(const std::string& text);

// The document: a title line over the panels side by side.
std::string document(const std::string& title, const std::vector<Plot>& panels);

// Writes `text` to `path` (temporary file, rename); throws InputError naming the file.
void write_file(const std::filesystem::path& path, const std::string& text);

}  // namespace startrack::adapters::svg
