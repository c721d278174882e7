// Drawing figures with PLplot (5.15, Debian's libplplot): SVG through PLplot's own svg driver
// (text stays text, paths keep the data's coordinates), PNG and PDF through its cairo drivers.
// The format is the file's extension.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "concal/plot/figure.hpp"

namespace concal::plot {

enum class Format { svg, png, pdf };

// The format a path's extension names (.svg, .png, .pdf; any case), or none.
std::optional<Format> format_of(const std::string& path);

// Throws concal::InputError naming `option` and the accepted extensions when the path has none of
// them; used by the commands before any work.
void check_plot_path(const std::string& option, const std::string& path);

// Where a panel's axes landed on the page, so that a reader can map data to the drawing: the box
// in page pixels (x from the left, y from the bottom, as PLplot's svg paths before their flip) and
// the world window it shows (log10 of the data on a log axis).
struct PanelFrame {
  std::array<double, 4> box_px;  // x_min, x_max, y_min, y_max
  std::array<double, 4> world;   // x_min, x_max, y_min, y_max
  bool log_x = false, log_y = false;
};

struct Drawing {
  int width_px = 0, height_px = 0;
  std::vector<PanelFrame> panels;
};

// Draws the figure into `path` (written beside it and renamed into place, so a failed drawing
// leaves no half file and an existing file untouched). Throws concal::InputError naming the path
// when it cannot be written, concal::InvalidParameter when a series' vectors disagree in length.
Drawing render(const Figure& figure, const std::string& path);

// The figure as SVG text (for pages that inline it).
std::string render_svg(const Figure& figure);

// A page pixel of a panel for a data point (x from the left, y from the bottom).
std::array<double, 2> to_page_px(const PanelFrame& frame, double x, double y);

}  // namespace concal::plot
