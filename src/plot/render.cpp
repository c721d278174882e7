#include "concal/plot/render.hpp"

#include <fmt/format.h>
#include <plplot/plstream.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"

namespace concal::plot {

namespace {

// Map-0 slots: 0 the background, 1 the axes, then the palette opaque and, from kTranslucent on,
// the same colours at a quarter opacity for bands and strips.
constexpr int kPaletteStart = 2;
constexpr int kTranslucent = 16;
constexpr int kColours = 9;
constexpr std::array<std::array<int, 3>, kColours> kRgb = {{
    {0, 114, 178},    // blue
    {213, 94, 0},     // vermillion
    {0, 158, 115},    // green
    {204, 121, 167},  // purple
    {230, 159, 0},    // orange
    {86, 180, 233},   // sky
    {240, 228, 66},   // yellow
    {0, 0, 0},        // black
    {150, 150, 150},  // grey
}};

int opaque(Colour c) {
  return kPaletteStart + static_cast<int>(c);
}
int translucent(Colour c) {
  return kTranslucent + static_cast<int>(c);
}

// Page layout in pixels: a title band over the figure, and in each panel's cell the margins that
// hold the tick labels, the axis labels and the panel's title.
constexpr double kTitleBand_px = 34;
constexpr double kLeft_px = 84, kRight_px = 24, kBottom_px = 50, kTop_px = 30;

bool visible(double v, bool log_axis) {
  return std::isfinite(v) && (!log_axis || v > 0);
}
double axis_value(double v, bool log_axis) {
  return log_axis ? std::log10(v) : v;
}

void check_lengths(const Series& s) {
  auto same = [&](const std::vector<double>& a, const std::vector<double>& b, const char* what) {
    if (a.size() != b.size()) {
      throw InvalidParameter(fmt::format("plot series '{}': {} have {} and {} values", s.label,
                                         what, a.size(), b.size()));
    }
  };
  switch (s.style) {
    case SeriesStyle::line:
    case SeriesStyle::points:
    case SeriesStyle::crosses:
      same(s.x, s.y, "x and y");
      break;
    case SeriesStyle::error_bars:
      same(s.x, s.y, "x and y");
      same(s.x, s.y_low, "x and y_low");
      same(s.x, s.y_high, "x and y_high");
      break;
    case SeriesStyle::band:
      same(s.x, s.y_low, "x and y_low");
      same(s.x, s.y_high, "x and y_high");
      break;
    case SeriesStyle::spans:
      same(s.x_low, s.x_high, "x_low and x_high");
      break;
    case SeriesStyle::vertical_lines:
      break;
  }
}

// The range a panel's data span on one axis, padded by 4 % (a decade's 4 % on a log axis).
std::array<double, 2> data_range(const Panel& panel, bool x_axis) {
  const bool log_axis = x_axis ? panel.log_x : panel.log_y;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  auto take = [&](const std::vector<double>& values) {
    for (double v : values) {
      if (!visible(v, log_axis)) continue;
      lo = std::min(lo, axis_value(v, log_axis));
      hi = std::max(hi, axis_value(v, log_axis));
    }
  };
  for (const auto& s : panel.series) {
    if (x_axis) {
      take(s.x);
      take(s.x_low);
      take(s.x_high);
    } else if (s.style != SeriesStyle::spans && s.style != SeriesStyle::vertical_lines) {
      take(s.y);
      take(s.y_low);
      take(s.y_high);
    }
  }
  if (!std::isfinite(lo)) return {0, 1};
  // A log axis spans whole decades: PLplot labels decades only, so a range inside one decade
  // would carry no label at all.
  if (log_axis) {
    const double first = std::floor(lo), last = std::ceil(hi);
    return {first, last > first ? last : first + 1};
  }
  if (!x_axis && panel.y_from_zero) lo = std::min(lo, 0.0);
  if (hi - lo <= 1e-12 * std::max(std::abs(hi), 1.0)) {
    const double half = std::max(std::abs(hi) * 0.05, 0.5);
    return {lo - half, hi + half};
  }
  const double pad = 0.04 * (hi - lo);
  const bool keep_zero = !x_axis && panel.y_from_zero && lo == 0.0;
  return {keep_zero ? 0.0 : lo - pad, hi + pad};
}

std::array<double, 2> panel_range(const Panel& panel, bool x_axis) {
  const auto& given = x_axis ? panel.x_range : panel.y_range;
  const bool log_axis = x_axis ? panel.log_x : panel.log_y;
  if (given) return {axis_value((*given)[0], log_axis), axis_value((*given)[1], log_axis)};
  return data_range(panel, x_axis);
}

struct Transformed {
  std::vector<PLFLT> x, y;
};

// The points of (x, y) both axes can show, in axis units.
Transformed visible_points(const std::vector<double>& x, const std::vector<double>& y,
                           const Panel& panel) {
  Transformed t;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!visible(x[i], panel.log_x) || !visible(y[i], panel.log_y)) continue;
    t.x.push_back(axis_value(x[i], panel.log_x));
    t.y.push_back(axis_value(y[i], panel.log_y));
  }
  return t;
}

void draw_series(plstream& pls, const Series& s, const Panel& panel,
                 const std::array<double, 4>& world) {
  pls.lsty(s.dashed ? 2 : 1);
  switch (s.style) {
    case SeriesStyle::line: {
      // A log axis drops the points it cannot show; a line is split there, not joined across.
      std::vector<PLFLT> x, y;
      auto flush = [&] {
        if (x.size() >= 2) pls.line(static_cast<PLINT>(x.size()), x.data(), y.data());
        x.clear();
        y.clear();
      };
      pls.col0(opaque(s.colour));
      pls.width(2.0);
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!visible(s.x[i], panel.log_x) || !visible(s.y[i], panel.log_y)) {
          flush();
          continue;
        }
        x.push_back(axis_value(s.x[i], panel.log_x));
        y.push_back(axis_value(s.y[i], panel.log_y));
      }
      flush();
      pls.width(1.0);
      break;
    }
    case SeriesStyle::points:
    case SeriesStyle::crosses: {
      const Transformed t = visible_points(s.x, s.y, panel);
      pls.col0(opaque(s.colour));
      if (!t.x.empty()) {
        pls.string(static_cast<PLINT>(t.x.size()), t.x.data(), t.y.data(),
                   s.style == SeriesStyle::points ? "●" : "×");
      }
      // Labels sit 1.5 % of the panel's width beside their point: to its right, or to its left
      // in the panel's right quarter (where they would run past the axes).
      for (std::size_t i = 0; i < s.point_labels.size() && i < s.x.size(); ++i) {
        if (!visible(s.x[i], panel.log_x) || !visible(s.y[i], panel.log_y)) continue;
        const double x = axis_value(s.x[i], panel.log_x);
        const bool left = x > world[0] + 0.75 * (world[1] - world[0]);
        pls.ptex(x + (left ? -0.015 : 0.015) * (world[1] - world[0]),
                 axis_value(s.y[i], panel.log_y), 1, 0, left ? 1.0 : 0.0,
                 s.point_labels[i].c_str());
      }
      break;
    }
    case SeriesStyle::error_bars: {
      std::vector<PLFLT> x, lo, hi;
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!visible(s.x[i], panel.log_x) || !visible(s.y_low[i], panel.log_y) ||
            !visible(s.y_high[i], panel.log_y)) {
          continue;
        }
        x.push_back(axis_value(s.x[i], panel.log_x));
        lo.push_back(axis_value(s.y_low[i], panel.log_y));
        hi.push_back(axis_value(s.y_high[i], panel.log_y));
      }
      pls.col0(opaque(s.colour));
      if (!x.empty()) pls.erry(static_cast<PLINT>(x.size()), x.data(), lo.data(), hi.data());
      const Transformed t = visible_points(s.x, s.y, panel);
      if (!t.x.empty()) pls.string(static_cast<PLINT>(t.x.size()), t.x.data(), t.y.data(), "●");
      break;
    }
    case SeriesStyle::band: {
      std::vector<PLFLT> x, y;
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!visible(s.x[i], panel.log_x) || !visible(s.y_high[i], panel.log_y)) continue;
        x.push_back(axis_value(s.x[i], panel.log_x));
        y.push_back(axis_value(s.y_high[i], panel.log_y));
      }
      for (std::size_t i = s.x.size(); i-- > 0;) {
        if (!visible(s.x[i], panel.log_x) || !visible(s.y_low[i], panel.log_y)) continue;
        x.push_back(axis_value(s.x[i], panel.log_x));
        y.push_back(axis_value(s.y_low[i], panel.log_y));
      }
      pls.col0(translucent(s.colour));
      if (x.size() >= 3) pls.fill(static_cast<PLINT>(x.size()), x.data(), y.data());
      break;
    }
    case SeriesStyle::spans: {
      pls.col0(translucent(s.colour));
      for (std::size_t i = 0; i < s.x_low.size(); ++i) {
        if (!visible(s.x_low[i], panel.log_x) || !visible(s.x_high[i], panel.log_x)) continue;
        const PLFLT x0 = axis_value(s.x_low[i], panel.log_x);
        const PLFLT x1 = axis_value(s.x_high[i], panel.log_x);
        const std::array<PLFLT, 4> x = {x0, x1, x1, x0};
        const std::array<PLFLT, 4> y = {world[2], world[2], world[3], world[3]};
        pls.fill(4, x.data(), y.data());
      }
      break;
    }
    case SeriesStyle::vertical_lines: {
      pls.col0(opaque(s.colour));
      pls.width(1.5);
      for (double v : s.x) {
        if (!visible(v, panel.log_x)) continue;
        const std::array<PLFLT, 2> x = {axis_value(v, panel.log_x), axis_value(v, panel.log_x)};
        const std::array<PLFLT, 2> y = {world[2], world[3]};
        pls.line(2, x.data(), y.data());
      }
      pls.width(1.0);
      break;
    }
  }
  pls.lsty(1);
}

// The legend's size on the page, estimated from its text: PLplot draws it only once placed.
// At the text scale used (kLegendText of the page's characters) a character is ~9 px wide and a
// row ~17 px high; the sample swatch and the margins add ~60 px.
constexpr PLFLT kLegendText = 0.62, kLegendSpacing = 1.7;
constexpr double kLegendChar_px = 9.0, kLegendRow_px = 22.0, kLegendSwatch_px = 60.0;

struct LegendSize {
  double width_px = 0, height_px = 0;
  int entries = 0;
};

// A series is in its panel's legend when it has a label and something to draw.
bool in_legend(const Series& s) {
  return !s.label.empty() && !(s.x.empty() && s.x_low.empty());
}

LegendSize legend_size(const Panel& panel) {
  LegendSize size;
  std::size_t longest = 0;
  for (const auto& s : panel.series) {
    if (!in_legend(s)) continue;
    ++size.entries;
    // UTF-8: count the characters, not the bytes.
    std::size_t chars = 0;
    for (unsigned char c : s.label) chars += (c & 0xC0) != 0x80;
    longest = std::max(longest, chars);
  }
  size.width_px = kLegendSwatch_px + kLegendChar_px * static_cast<double>(longest);
  size.height_px = 10.0 + kLegendRow_px * size.entries;
  return size;
}

// How much of a panel's data a box in axis units would hide: the vertices of lines (each segment
// sampled 16 times, so a long straight line counts where it passes), points and bars.
int hidden_points(const Panel& panel, const std::array<double, 4>& box) {
  int hidden = 0;
  auto count = [&](double x, double y) {
    hidden += x >= box[0] && x <= box[1] && y >= box[2] && y <= box[3];
  };
  for (const auto& s : panel.series) {
    if (s.style == SeriesStyle::spans || s.style == SeriesStyle::vertical_lines) continue;
    const auto& ys = s.style == SeriesStyle::band ? s.y_high : s.y;
    std::vector<std::pair<double, double>> points;
    for (std::size_t i = 0; i < s.x.size() && i < ys.size(); ++i) {
      if (!visible(s.x[i], panel.log_x) || !visible(ys[i], panel.log_y)) continue;
      points.emplace_back(axis_value(s.x[i], panel.log_x), axis_value(ys[i], panel.log_y));
    }
    for (std::size_t i = 0; i < points.size(); ++i) {
      count(points[i].first, points[i].second);
      if (s.style != SeriesStyle::line && s.style != SeriesStyle::band) continue;
      if (i + 1 == points.size()) continue;
      for (int k = 1; k < 16; ++k) {
        const double f = k / 16.0;
        count(points[i].first + f * (points[i + 1].first - points[i].first),
              points[i].second + f * (points[i + 1].second - points[i].second));
      }
    }
  }
  return hidden;
}

// The legend inside the axes, in the corner where it hides the least data (ties: top right,
// top left, bottom right, bottom left), on an opaque background.
void draw_legend(plstream& pls, const Panel& panel, const std::array<double, 4>& box_px,
                 const std::array<double, 4>& world) {
  const LegendSize size = legend_size(panel);
  if (size.entries == 0) return;
  const double fx = std::min(1.0, size.width_px / (box_px[1] - box_px[0]));
  const double fy = std::min(1.0, size.height_px / (box_px[3] - box_px[2]));
  const double wx = (world[1] - world[0]) * fx, wy = (world[3] - world[2]) * fy;
  struct Corner {
    PLINT position;
    std::array<double, 4> box;
  };
  const std::array<Corner, 4> corners = {{
      {PL_POSITION_TOP | PL_POSITION_RIGHT, {world[1] - wx, world[1], world[3] - wy, world[3]}},
      {PL_POSITION_TOP | PL_POSITION_LEFT, {world[0], world[0] + wx, world[3] - wy, world[3]}},
      {PL_POSITION_BOTTOM | PL_POSITION_RIGHT, {world[1] - wx, world[1], world[2], world[2] + wy}},
      {PL_POSITION_BOTTOM | PL_POSITION_LEFT, {world[0], world[0] + wx, world[2], world[2] + wy}},
  }};
  PLINT position = corners[0].position;
  int least = std::numeric_limits<int>::max();
  for (const auto& c : corners) {
    const int hidden = hidden_points(panel, c.box);
    if (hidden < least) {
      least = hidden;
      position = c.position;
    }
  }
  std::vector<PLINT> opt, text_colour, box_colour, box_pattern, line_colour, line_style,
      symbol_colour, symbol_number;
  std::vector<PLFLT> box_scale, box_width, line_width, symbol_scale;
  std::vector<const char*> text, symbol;
  for (const auto& s : panel.series) {
    if (!in_legend(s)) continue;
    const bool boxed = s.style == SeriesStyle::band || s.style == SeriesStyle::spans;
    const bool marked = s.style == SeriesStyle::points || s.style == SeriesStyle::crosses ||
                        s.style == SeriesStyle::error_bars;
    opt.push_back(boxed ? PL_LEGEND_COLOR_BOX : marked ? PL_LEGEND_SYMBOL : PL_LEGEND_LINE);
    text.push_back(s.label.c_str());
    text_colour.push_back(1);
    box_colour.push_back(boxed ? translucent(s.colour) : 0);
    box_pattern.push_back(0);
    box_scale.push_back(0.8);
    box_width.push_back(1.0);
    line_colour.push_back(opaque(s.colour));
    line_style.push_back(s.dashed ? 2 : 1);
    line_width.push_back(2.0);
    symbol_colour.push_back(opaque(s.colour));
    symbol_scale.push_back(0.8);
    symbol_number.push_back(1);
    symbol.push_back(s.style == SeriesStyle::crosses ? "×" : "●");
  }
  PLFLT width = 0, height = 0;
  pls.legend(&width, &height, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             PL_POSITION_INSIDE | position, 0.01, 0.01, 0.06, 0, opaque(Colour::grey), 1, 0, 0,
             size.entries, opt.data(), 0.8, kLegendText, kLegendSpacing, 0.0, text_colour.data(),
             text.data(), box_colour.data(), box_pattern.data(), box_scale.data(), box_width.data(),
             line_colour.data(), line_style.data(), line_width.data(), symbol_colour.data(),
             symbol_scale.data(), symbol_number.data(), symbol.data());
}

const char* device_name(Format format) {
  switch (format) {
    case Format::svg:
      return "svg";
    case Format::png:
      return "pngcairo";
    case Format::pdf:
      return "pdfcairo";
  }
  return "svg";
}

Drawing draw(const Figure& figure, Format format, const std::string& file) {
  for (const auto& panel : figure.panels) {
    for (const auto& s : panel.series) check_lengths(s);
  }
  const int columns = std::max(1, figure.columns);
  const int panels = std::max<int>(1, static_cast<int>(figure.panels.size()));
  const int rows = (panels + columns - 1) / columns;
  Drawing drawing;
  drawing.width_px = figure.width_px;
  drawing.height_px = static_cast<int>(kTitleBand_px) + rows * figure.panel_height_px;
  const double W = drawing.width_px, H = drawing.height_px;

  plstream pls;
  pls.sdev(device_name(format));
  pls.sfnam(file.c_str());
  pls.spage(0, 0, drawing.width_px, drawing.height_px, 0, 0);
  std::vector<PLINT> r(kTranslucent + kColours), g(r.size()), b(r.size());
  std::vector<PLFLT> a(r.size(), 1.0);
  r[0] = g[0] = b[0] = 255;
  for (int i = 0; i < kColours; ++i) {
    for (int slot : {kPaletteStart + i, kTranslucent + i}) {
      r[slot] = kRgb[i][0];
      g[slot] = kRgb[i][1];
      b[slot] = kRgb[i][2];
    }
    a[kTranslucent + i] = 0.22;
  }
  for (int i = kPaletteStart + kColours; i < kTranslucent; ++i) r[i] = g[i] = b[i] = 0;
  pls.scmap0a(r.data(), g.data(), b.data(), a.data(), static_cast<PLINT>(r.size()));
  pls.init();
  pls.adv(0);
  pls.schr(0, 0.75);

  if (!figure.title.empty()) {
    pls.vpor(0, 1, 1 - kTitleBand_px / H, 1);
    pls.wind(0, 1, 0, 1);
    pls.col0(1);
    pls.ptex(0.5, 0.35, 1, 0, 0.5, figure.title.c_str());
  }
  for (int i = 0; i < static_cast<int>(figure.panels.size()); ++i) {
    const Panel& panel = figure.panels[i];
    const int row = i / columns, column = i % columns;
    const double cell_w = W / columns;
    const double cell_top = H - kTitleBand_px - row * figure.panel_height_px;
    const double x0 = column * cell_w + kLeft_px, x1 = (column + 1) * cell_w - kRight_px;
    const double y0 = cell_top - figure.panel_height_px + kBottom_px, y1 = cell_top - kTop_px;
    const auto xr = panel_range(panel, true);
    const auto yr = panel_range(panel, false);
    pls.vpor(x0 / W, x1 / W, y0 / H, y1 / H);
    pls.wind(xr[0], xr[1], yr[0], yr[1]);
    const std::array<double, 4> world = {xr[0], xr[1], yr[0], yr[1]};
    // Strips and bands go under the grid and the lines.
    for (const auto& s : panel.series) {
      if (s.style == SeriesStyle::spans || s.style == SeriesStyle::band) {
        draw_series(pls, s, panel, world);
      }
    }
    pls.col0(opaque(Colour::grey));
    pls.lsty(3);
    pls.box(panel.log_x ? "gl" : "g", 0, 0, panel.log_y ? "gl" : "g", 0, 0);
    pls.lsty(1);
    pls.col0(1);
    pls.box(panel.log_x ? "bcnstl" : "bcnst", 0, 0, panel.log_y ? "bcnstvl" : "bcnstv", 0, 0);
    pls.mtex("b", 2.8, 0.5, 0.5, panel.x_label.c_str());
    pls.mtex("l", 4.6, 0.5, 0.5, panel.y_label.c_str());
    pls.mtex("t", 1.2, 0.0, 0.0, panel.title.c_str());
    for (const auto& s : panel.series) {
      if (s.style != SeriesStyle::spans && s.style != SeriesStyle::band) {
        draw_series(pls, s, panel, world);
      }
    }
    draw_legend(pls, panel, {x0, x1, y0, y1}, world);
    drawing.panels.push_back({{x0, x1, y0, y1}, world, panel.log_x, panel.log_y});
  }
  return drawing;
}

std::filesystem::path temporary_beside(const std::filesystem::path& target) {
  return target.parent_path() / fmt::format(".{}.tmp.{}{}", target.stem().string(), ::getpid(),
                                            target.extension().string());
}

}  // namespace

std::optional<Format> format_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".svg") return Format::svg;
  if (ext == ".png") return Format::png;
  if (ext == ".pdf") return Format::pdf;
  return std::nullopt;
}

void check_plot_path(const std::string& option, const std::string& path) {
  if (!format_of(path)) {
    throw InputError(fmt::format(
        "{} {}: the plot's format is its extension; use .svg, .png or .pdf", option, path));
  }
}

Drawing render(const Figure& figure, const std::string& path) {
  const auto format = format_of(path);
  if (!format) check_plot_path("plot", path);
  const std::filesystem::path target(path);
  const std::filesystem::path temporary = temporary_beside(target);
  {
    // PLplot ends the process when it cannot open its file: find out first, and say which.
    std::FILE* probe = std::fopen(temporary.c_str(), "wb");
    if (!probe) throw InputError(fmt::format("{}: cannot write the plot", path));
    std::fclose(probe);
  }
  Drawing drawing;
  try {
    drawing = draw(figure, *format, temporary.string());
  } catch (...) {
    std::filesystem::remove(temporary);
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(temporary, target, ec);
  if (ec) {
    std::filesystem::remove(temporary);
    throw InputError(
        fmt::format("{}: cannot move the finished plot into place ({})", path, ec.message()));
  }
  return drawing;
}

std::string render_svg(const Figure& figure) {
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / fmt::format("concal-plot-{}.svg", ::getpid());
  render(figure, file.string());
  std::string text = read_file(file.string(), "the drawn plot");
  std::filesystem::remove(file);
  return text;
}

std::array<double, 2> to_page_px(const PanelFrame& frame, double x, double y) {
  const double ax = frame.log_x ? std::log10(x) : x;
  const double ay = frame.log_y ? std::log10(y) : y;
  const auto& b = frame.box_px;
  const auto& w = frame.world;
  return {b[0] + (ax - w[0]) / (w[1] - w[0]) * (b[1] - b[0]),
          b[2] + (ay - w[2]) / (w[3] - w[2]) * (b[3] - b[2])};
}

}  // namespace concal::plot
