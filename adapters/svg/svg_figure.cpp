#include "adapters/svg/svg_figure.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <system_error>

#include "core/common/input_error.hpp"

namespace startrack::adapters::svg {

namespace {

// Margins of a panel around its data area, px: room for tick labels, axis labels, title.
constexpr double kLeft = 72.0, kRight = 16.0, kTop = 34.0, kBottom = 100.0;

std::string num(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.2f", v);
  return s;
}

std::string tick_text(double v, double step) {
  char s[32];
  const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(s, sizeof s, "%.*f", std::clamp(decimals, 0, 9),
                std::abs(v) < 1e-12 * step ? 0.0 : v);
  return s;
}

}  // namespace

std::string escaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '\'':
        out += "&apos;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::vector<double> ticks(double lo, double hi, int count) {
  std::vector<double> t;
  if (!(hi > lo) || count < 1) return t;
  const double raw = (hi - lo) / count;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= 0.7 * raw) break;
  }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) {
    t.push_back(v);
  }
  return t;
}

Plot::Plot(std::string title, Axis x, Axis y, bool equal_aspect)
    : title_(std::move(title)), x_(std::move(x)), y_(std::move(y)) {
  if (!(x_.hi > x_.lo)) x_.hi = x_.lo + 1.0;
  if (!(y_.hi > y_.lo)) y_.hi = y_.lo + 1.0;
  plot_w_ = kWidthPx - kLeft - kRight;
  plot_h_ = kHeightPx - kTop - kBottom;
  if (equal_aspect) {
    const double k = std::min(plot_w_ / (x_.hi - x_.lo), plot_h_ / (y_.hi - y_.lo));
    plot_w_ = k * (x_.hi - x_.lo);
    plot_h_ = k * (y_.hi - y_.lo);
  }
}

double Plot::sx(double x) const {
  return kLeft + (x - x_.lo) / (x_.hi - x_.lo) * plot_w_;
}

double Plot::sy(double y) const {
  const double f = (y - y_.lo) / (y_.hi - y_.lo);
  return kTop + (y_.downwards ? f : 1.0 - f) * plot_h_;
}

void Plot::point(double x, double y, const std::string& colour, double radius_px) {
  body_.push_back("<circle cx='" + num(sx(x)) + "' cy='" + num(sy(y)) + "' r='" + num(radius_px) +
                  "' fill='" + colour + "'/>");
}

void Plot::line(double x0, double y0, double x1, double y1, const std::string& colour,
                double width_px) {
  body_.push_back("<line x1='" + num(sx(x0)) + "' y1='" + num(sy(y0)) + "' x2='" + num(sx(x1)) +
                  "' y2='" + num(sy(y1)) + "' stroke='" + colour + "' stroke-width='" +
                  num(width_px) + "'/>");
}

void Plot::arrow(double x0, double y0, double x1, double y1, const std::string& colour) {
  line(x0, y0, x1, y1, colour);
  const double ax = sx(x1) - sx(x0), ay = sy(y1) - sy(y0), len = std::hypot(ax, ay);
  if (len < 1e-6) return;
  const double ux = ax / len, uy = ay / len, h = std::min(5.0, 0.4 * len);
  const double bx = sx(x1) - h * ux, by = sy(y1) - h * uy;
  body_.push_back("<polygon points='" + num(sx(x1)) + "," + num(sy(y1)) + " " +
                  num(bx - 0.5 * h * uy) + "," + num(by + 0.5 * h * ux) + " " +
                  num(bx + 0.5 * h * uy) + "," + num(by - 0.5 * h * ux) + "' fill='" + colour +
                  "'/>");
}

void Plot::bar(double x0, double x1, double y0, double y1, const std::string& colour) {
  const double left = std::min(sx(x0), sx(x1)), top = std::min(sy(y0), sy(y1));
  body_.push_back("<rect x='" + num(left) + "' y='" + num(top) + "' width='" +
                  num(std::abs(sx(x1) - sx(x0))) + "' height='" + num(std::abs(sy(y1) - sy(y0))) +
                  "' fill='" + colour + "'/>");
}

void Plot::polyline(const std::vector<std::pair<double, double>>& xy, const std::string& colour) {
  std::string p;
  for (const auto& [x, y] : xy) p += num(sx(x)) + "," + num(sy(y)) + " ";
  body_.push_back("<polyline fill='none' stroke='" + colour + "' stroke-width='1.5' points='" + p +
                  "'/>");
}

void Plot::scale_arrow(double length, const std::string& label, const std::string& colour) {
  // Under the data area, right-aligned: drawn in screen px from the data length.
  const double len_px = length / (x_.hi - x_.lo) * plot_w_;
  const double y = kTop + plot_h_ + 54.0, x1 = kLeft + plot_w_, x0 = x1 - len_px;
  body_.push_back("<g class='scale-arrow'><line x1='" + num(x0) + "' y1='" + num(y) + "' x2='" +
                  num(x1) + "' y2='" + num(y) + "' stroke='" + colour +
                  "' stroke-width='2'/><polygon points='" + num(x1) + "," + num(y) + " " +
                  num(x1 - 6) + "," + num(y - 3) + " " + num(x1 - 6) + "," + num(y + 3) +
                  "' fill='" + colour + "'/><text x='" + num(x0 - 6) + "' y='" + num(y + 4) +
                  "' font-size='11' text-anchor='end'>" + escaped(label) + "</text></g>");
}

void Plot::legend(const std::string& text, const std::string& colour) {
  legend_.emplace_back(text, colour);
}

void Plot::note(const std::string& text) {
  notes_.push_back(text);
}

std::string Plot::render(double left_px, double top_px) const {
  std::string o = "<g transform='translate(" + num(left_px) + "," + num(top_px) + ")'>\n";
  o += "<text class='title' x='" + num(kLeft + 0.5 * plot_w_) +
       "' y='20' font-size='14' text-anchor='middle'>" + escaped(title_) + "</text>\n";
  o += "<rect class='frame' x='" + num(kLeft) + "' y='" + num(kTop) + "' width='" + num(plot_w_) +
       "' height='" + num(plot_h_) + "' fill='white' stroke='black'/>\n";
  // Axes: ticks and their labels.
  const std::vector<double> xt = ticks(x_.lo, x_.hi), yt = ticks(y_.lo, y_.hi);
  const double xstep = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  o += "<g class='x-axis' font-size='11' text-anchor='middle'>";
  for (double v : xt) {
    const double x = sx(v), y = kTop + plot_h_;
    o += "<line x1='" + num(x) + "' y1='" + num(y) + "' x2='" + num(x) + "' y2='" + num(y + 5) +
         "' stroke='black'/><text class='tick' x='" + num(x) + "' y='" + num(y + 17) + "'>" +
         tick_text(v, xstep) + "</text>";
  }
  o += "<text class='axis-label' x='" + num(kLeft + 0.5 * plot_w_) + "' y='" +
       num(kTop + plot_h_ + 36) + "' font-size='12'>" + escaped(x_.label) + "</text></g>\n";
  o += "<g class='y-axis' font-size='11' text-anchor='end'>";
  for (double v : yt) {
    const double y = sy(v);
    o += "<line x1='" + num(kLeft - 5) + "' y1='" + num(y) + "' x2='" + num(kLeft) + "' y2='" +
         num(y) + "' stroke='black'/><text class='tick' x='" + num(kLeft - 8) + "' y='" +
         num(y + 4) + "'>" + tick_text(v, ystep) + "</text>";
  }
  const double ly = kTop + 0.5 * plot_h_;
  o += "<text class='axis-label' x='16' y='" + num(ly) +
       "' font-size='12' text-anchor='middle' "
       "transform='rotate(-90 16 " +
       num(ly) + ")'>" + escaped(y_.label) + "</text></g>\n";
  for (const std::string& b : body_) o += b + "\n";
  double y = kTop + 14.0;
  for (const auto& [text, colour] : legend_) {
    o += "<g class='legend'><rect x='" + num(kLeft + 8) + "' y='" + num(y - 9) +
         "' width='10' height='10' fill='" + colour + "'/><text x='" + num(kLeft + 22) + "' y='" +
         num(y) + "' font-size='11'>" + escaped(text) + "</text></g>\n";
    y += 15.0;
  }
  y = kTop + plot_h_ + 74.0;
  for (const std::string& n : notes_) {
    o += "<text class='note' x='" + num(kLeft) + "' y='" + num(y) + "' font-size='10'>" +
         escaped(n) + "</text>\n";
    y += 14.0;
  }
  return o + "</g>\n";
}

std::string document(const std::string& title, const std::vector<Plot>& panels) {
  const double width = std::max<double>(1.0, static_cast<double>(panels.size())) * Plot::kWidthPx;
  const double height = Plot::kHeightPx + 40.0;
  std::string o =
      "<?xml version='1.0' encoding='UTF-8'?>\n<svg xmlns='http://www.w3.org/2000/svg' "
      "width='" +
      num(width) + "' height='" + num(height) + "' font-family='sans-serif'>\n";
  o += "<title>" + escaped(title) + "</title>\n<rect width='100%' height='100%' fill='white'/>\n";
  o += "<text class='figure-title' x='" + num(0.5 * width) +
       "' y='22' font-size='16' text-anchor='middle'>" + escaped(title) + "</text>\n";
  for (std::size_t i = 0; i < panels.size(); ++i) {
    o += panels[i].render(static_cast<double>(i) * Plot::kWidthPx, 30.0);
  }
  return o + "</svg>\n";
}

void write_file(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!out) throw InputError("figure " + tmp.string() + ": cannot write");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError("figure " + path.string() + ": cannot rename the temporary file into place");
  }
}

}  // namespace startrack::adapters::svg
