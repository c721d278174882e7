// A figure as data: panels of labelled axes holding series. The commands build figures from their
// results (what is plotted is exactly what the result holds); render.hpp draws them with PLplot.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace concal::plot {

// Okabe & Ito's colour-blind-safe palette (Okabe & Ito 2008), then black and a light grey.
enum class Colour { blue, vermillion, green, purple, orange, sky, yellow, black, grey };

enum class SeriesStyle {
  line,        // polyline through (x, y)
  points,      // a marker at each (x, y)
  crosses,     // a cross at each (x, y): rejected or excluded samples
  error_bars,  // a vertical bar from y_low to y_high at each x (with a marker at y)
  band,        // filled area between y_low and y_high over x (a confidence band)
  spans,       // shaded vertical strips from x_low to x_high over the whole panel (kept windows)
  vertical_lines,  // a vertical line at each x across the panel (a measured value, a limit)
};

struct Series {
  SeriesStyle style = SeriesStyle::line;
  Colour colour = Colour::blue;
  std::string label;  // legend entry; empty: not in the legend
  bool dashed = false;
  std::vector<double> x, y;
  std::vector<double> y_low, y_high;      // error_bars and band
  std::vector<double> x_low, x_high;      // spans
  std::vector<std::string> point_labels;  // points: a text beside each (empty: none)
};

inline Series series(SeriesStyle style, Colour colour, std::string label) {
  Series s;
  s.style = style;
  s.colour = colour;
  s.label = std::move(label);
  return s;
}

struct Panel {
  std::string title;
  std::string x_label, y_label;  // with the unit: "speed (rev/s)"
  bool log_x = false, log_y = false;
  bool y_from_zero = false;   // the y range starts at 0 (torques, heights)
  std::optional<std::array<double, 2>> x_range, y_range;  // otherwise from the data
  std::vector<Series> series;
};

struct Figure {
  std::string title;
  std::vector<Panel> panels;
  int columns = 1;  // panels fill rows left to right
  int width_px = 960;
  int panel_height_px = 420;
};

}  // namespace concal::plot
