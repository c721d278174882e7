// The figures: drawn files are well formed in each format, and what they draw is the data they
// were given, at the page position their axes put it (read back from the SVG's paths).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <pugixml.hpp>
#include <sstream>

#include "concal/analytic/errors.hpp"
#include "concal/fit/model_fit.hpp"
#include "concal/fit/plateaus.hpp"
#include "concal/fit/raw_log.hpp"
#include "concal/plot/render.hpp"
#include "plots.hpp"
#include "report.hpp"
#include "temp_dir.hpp"

namespace {

using concal::plot::Colour;
using concal::plot::Figure;
using concal::plot::Panel;
using concal::plot::SeriesStyle;

using PlotFile = concal::testing_support::TempDir;

using Vertices = std::vector<std::array<double, 2>>;

// Every <polyline>'s vertices, in the page's pixels before the svg's y flip (as PanelFrame).
std::vector<Vertices> svg_polylines(const std::string& path) {
  pugi::xml_document doc;
  const pugi::xml_parse_result parsed = doc.load_file(path.c_str());
  EXPECT_TRUE(parsed) << path << ": " << parsed.description();
  std::vector<Vertices> lines;
  for (const auto& node : doc.select_nodes("//polyline")) {
    std::istringstream in(node.node().attribute("points").value());
    Vertices v;
    double x = 0, y = 0;
    char comma = 0;
    while (in >> x >> comma >> y) v.push_back({x, y});
    lines.push_back(v);
  }
  return lines;
}

// Whether some polyline passes through `point` (a vertex within `tol_px`).
bool drawn_at(const std::vector<Vertices>& lines, std::array<double, 2> point, double tol_px) {
  for (const auto& line : lines) {
    for (const auto& v : line) {
      if (std::abs(v[0] - point[0]) <= tol_px && std::abs(v[1] - point[1]) <= tol_px) return true;
    }
  }
  return false;
}

// PLplot maps to an integer device grid (1/24 px in its svg driver) and quantises the axes' box
// to it as well, so a vertex lands within two grid steps (0.083 px) of the exact mapping, and the
// file writes two decimals: 0.1 px. A datum 0.2 px off fails (the mapping shifted by 0.2 px makes
// these tests fail).
constexpr double kTol_px = 0.1;

Figure one_line_figure(bool log_y) {
  Figure f;
  Panel p;
  p.x_label = "x (m)";
  p.y_label = "y (Pa)";
  p.log_y = log_y;
  auto line = concal::plot::series(SeriesStyle::line, Colour::blue, "line");
  line.x = {0.0, 1.0, 2.0, 3.0, 4.0};
  line.y = {1.0, 10.0, 0.0, 1000.0, 100.0};
  p.series.push_back(line);
  f.panels.push_back(p);
  return f;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST_F(PlotFile, AnSvgIsWellFormedAndItsLineGoesThroughTheDataWhereTheAxesPutThem) {
  const auto drawing = concal::plot::render(one_line_figure(false), path("line.svg"));
  ASSERT_EQ(drawing.panels.size(), 1u);
  const auto lines = svg_polylines(path("line.svg"));
  const auto& frame = drawing.panels[0];
  const Figure f = one_line_figure(false);
  for (std::size_t i = 0; i < f.panels[0].series[0].x.size(); ++i) {
    const double x = f.panels[0].series[0].x[i], y = f.panels[0].series[0].y[i];
    EXPECT_TRUE(drawn_at(lines, concal::plot::to_page_px(frame, x, y), kTol_px))
        << "(" << x << ", " << y << ")";
  }
  // A point the data do not hold is not drawn: the check can fail.
  EXPECT_FALSE(drawn_at(lines, concal::plot::to_page_px(frame, 0.5, 700.0), kTol_px));
  // The page is the figure's size.
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_file(path("line.svg").c_str()));
  EXPECT_EQ(std::string(doc.child("svg").attribute("viewBox").value()),
            "0 0 " + std::to_string(drawing.width_px) + " " + std::to_string(drawing.height_px));
}

TEST_F(PlotFile, ALogAxisDrawsDecadesEvenlyAndSplitsTheLineAtAValueItCannotShow) {
  const auto drawing = concal::plot::render(one_line_figure(true), path("log.svg"));
  const auto& frame = drawing.panels[0];
  const auto lines = svg_polylines(path("log.svg"));
  // 1, 10 | 1000, 100: the 0 cannot be shown, so the line is two pieces and 10 → 1000 is not
  // joined.
  for (auto [x, y] : {std::pair{0.0, 1.0}, {1.0, 10.0}, {3.0, 1000.0}, {4.0, 100.0}}) {
    EXPECT_TRUE(drawn_at(lines, concal::plot::to_page_px(frame, x, y), kTol_px));
  }
  // Decades are equal steps on the page.
  const double step1 =
      concal::plot::to_page_px(frame, 0, 10.0)[1] - concal::plot::to_page_px(frame, 0, 1.0)[1];
  const double step2 =
      concal::plot::to_page_px(frame, 0, 1000.0)[1] - concal::plot::to_page_px(frame, 0, 100.0)[1];
  EXPECT_NEAR(step1, step2, 1e-9);
  bool joined = false;
  for (const auto& line : lines) {
    for (std::size_t i = 0; i + 1 < line.size(); ++i) {
      const auto a = concal::plot::to_page_px(frame, 1.0, 10.0);
      const auto b = concal::plot::to_page_px(frame, 3.0, 1000.0);
      joined = joined ||
               (std::abs(line[i][0] - a[0]) < kTol_px && std::abs(line[i + 1][0] - b[0]) < kTol_px);
    }
  }
  EXPECT_FALSE(joined);
}

TEST_F(PlotFile, APngHasTheFiguresSizeAndAPdfIsAPdf) {
  const Figure f = one_line_figure(false);
  const auto drawing = concal::plot::render(f, path("line.png"));
  const std::string png = read_bytes(path("line.png"));
  ASSERT_GT(png.size(), 24u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  // IHDR: width and height, big-endian, at bytes 16–23 (PNG specification, section 11.2.2).
  auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned char>(png[at]) << 24) |
           (static_cast<unsigned char>(png[at + 1]) << 16) |
           (static_cast<unsigned char>(png[at + 2]) << 8) | static_cast<unsigned char>(png[at + 3]);
  };
  EXPECT_EQ(be32(16), f.width_px);
  EXPECT_EQ(be32(20), drawing.height_px);
  EXPECT_EQ(drawing.height_px, 34 + f.panel_height_px);  // the title band and one row
  concal::plot::render(f, path("line.PDF"));
  EXPECT_EQ(read_bytes(path("line.PDF")).substr(0, 5), "%PDF-");
}

TEST_F(PlotFile, AnUnknownExtensionIsRefusedNamingTheOptionAndTheFormats) {
  try {
    concal::plot::check_plot_path("--plot", path("fit.jpg"));
    FAIL() << "a .jpg was accepted";
  } catch (const concal::InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("--plot"), std::string::npos) << message;
    EXPECT_NE(message.find(".svg, .png or .pdf"), std::string::npos) << message;
  }
  EXPECT_NO_THROW(concal::plot::check_plot_path("--plot", path("fit.Svg")));
}

TEST_F(PlotFile, AFailedDrawingLeavesTheFileThatWasThereAndNoTemporary) {
  write("kept.svg", "the earlier plot");
  Figure f = one_line_figure(false);
  f.panels[0].series[0].y.pop_back();  // x and y disagree
  EXPECT_THROW(concal::plot::render(f, path("kept.svg")), concal::InvalidParameter);
  EXPECT_EQ(read_bytes(path("kept.svg")), "the earlier plot");
  int files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir_)) ++files;
  EXPECT_EQ(files, 1);
  EXPECT_THROW(concal::plot::render(one_line_figure(false), path("no/such/folder/a.svg")),
               concal::InputError);
}

// The fit's figure from the bundled E1 log: the bars are the plateaus' mean ± sd, the
// recommended curve is the fitted law's forward model, and the band holds it.
TEST_F(PlotFile, TheFitFigureDrawsThePlateausAndTheFittedCurvesOfTheResult) {
  const auto log = concal::fit::read_raw_log(CONCAL_SOURCE_DIR "/data/logs/E1.csv");
  const auto filtered = concal::fit::filter_plateaus(log, {});
  const concal::fit::FitSetup setup;
  const auto report =
      concal::fit::fit_models(filtered.points, concal::fit::fittable_models(), setup);
  ASSERT_TRUE(report.recommended);
  concal::cli::FitOutputs outputs;
  const concal::fit::FilterOptions filter;
  outputs.input = "E1.csv";
  outputs.filter = &filter;
  outputs.points = &filtered.points;
  outputs.breakdown = filtered.breakdown;
  outputs.log = &log;
  outputs.filtered = &filtered;
  outputs.report = &report;
  const Figure figure = concal::cli::fit_figure(concal::cli::fit_result_json(outputs, setup), &log);
  ASSERT_EQ(figure.panels.size(), 4u);
  const auto drawing = concal::plot::render(figure, path("fit.svg"));
  const auto lines = svg_polylines(path("fit.svg"));
  const auto& flow = drawing.panels[2];
  for (const auto& p : filtered.points) {
    // erry draws each bar from its low to its high end.
    EXPECT_TRUE(drawn_at(
        lines, concal::plot::to_page_px(flow, p.speed_rps, p.torque_Nm - p.torque_sd_Nm), kTol_px));
    EXPECT_TRUE(drawn_at(
        lines, concal::plot::to_page_px(flow, p.speed_rps, p.torque_Nm + p.torque_sd_Nm), kTol_px));
  }
  const concal::fit::ModelFit* chosen = nullptr;
  for (const auto& f : report.fits) {
    if (f.model == *report.recommended) chosen = &f;
  }
  ASSERT_NE(chosen, nullptr);
  for (double speed : {0.2, 0.4}) {
    const auto band = concal::fit::torque_band95_Nm(setup, *chosen, speed);
    ASSERT_TRUE(band);
    const double torque = concal::fit::predicted_torque_Nm(setup, chosen->law, speed);
    EXPECT_LT((*band)[0], torque);
    EXPECT_GT((*band)[1], torque);
  }
  // The curve's vertices: the figure's own speeds through the forward model.
  const auto& curve = [&]() -> const concal::plot::Series& {
    for (const auto& s : figure.panels[2].series) {
      if (s.style == SeriesStyle::line && !s.dashed) return s;
    }
    return figure.panels[2].series.front();
  }();
  for (std::size_t i : {std::size_t{10}, std::size_t{60}, std::size_t{110}}) {
    ASSERT_LT(i, curve.x.size());
    EXPECT_DOUBLE_EQ(curve.y[i], concal::fit::predicted_torque_Nm(setup, chosen->law, curve.x[i]));
    EXPECT_TRUE(drawn_at(lines, concal::plot::to_page_px(flow, curve.x[i], curve.y[i]), kTol_px));
  }
  // The log's panels: one strip per kept window, a cross per rejected sample.
  const auto& torque_panel = figure.panels[1];
  std::size_t strips = 0, crosses = 0;
  for (const auto& s : torque_panel.series) {
    if (s.style == SeriesStyle::spans && s.colour == Colour::blue) strips = s.x_low.size();
    if (s.style == SeriesStyle::crosses) crosses = s.x.size();
  }
  EXPECT_EQ(strips, filtered.points.size());
  EXPECT_EQ(crosses, filtered.rejected_samples.size());
  EXPECT_GT(crosses, 0u);  // E1 has aggregate spikes
}

// The slump's figure from a result written by hand: the curves are its samples, the band the
// theory's, the heap its final profile, and each is drawn where the axes put it.
TEST_F(PlotFile, TheSlumpFigureDrawsTheRunsSamplesTheoryAndFinalHeap) {
  nlohmann::json slump = {
      {"timeseries",
       {{{"time_s", 0.0}, {"slump_mm", 0.0}, {"spread_mm", 200.0}},
        {{"time_s", 0.5}, {"slump_mm", 120.0}, {"spread_mm", 330.0}},
        {{"time_s", 1.0}, {"slump_mm", 205.0}, {"spread_mm", 390.0}}}},
      {"theory",
       {{"abrams_cone", true},
        {"tau_y_Pa", 400.0},
        {"band_low_mm", 224.0},
        {"band_high_mm", 300.0},
        {"roussel_coussot_spread_mm", 396.0},
        {"mould", {{"bottom_radius_mm", 100.0}, {"top_radius_mm", 50.0}, {"height_mm", 300.0}}}}},
      {"final_profile", {{"radius_mm", {15.0, 45.0, 75.0}}, {"height_mm", {95.0, 80.0, 30.0}}}},
      {"cone_clear_s", 0.8},
      {"t500_s", nullptr},
      {"slump_arrest_estimate_mm", 211.0},
      {"spread_arrest_estimate_mm", nullptr},
      {"final_time_s", 1.0}};
  const Figure figure = concal::cli::slump_figure("slump", slump);
  ASSERT_EQ(figure.panels.size(), 3u);
  const auto drawing = concal::plot::render(figure, path("slump.svg"));
  const auto lines = svg_polylines(path("slump.svg"));
  for (const auto& m : slump["timeseries"]) {
    EXPECT_TRUE(drawn_at(
        lines, concal::plot::to_page_px(drawing.panels[0], m["time_s"], m["slump_mm"]), kTol_px));
    EXPECT_TRUE(drawn_at(
        lines, concal::plot::to_page_px(drawing.panels[1], m["time_s"], m["spread_mm"]), kTol_px));
  }
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(
        drawn_at(lines,
                 concal::plot::to_page_px(drawing.panels[2], slump["final_profile"]["radius_mm"][i],
                                          slump["final_profile"]["height_mm"][i]),
                 kTol_px));
  }
  // The mould's rim and the extrapolation to arrest; no T500 line for a spread short of 500 mm.
  EXPECT_TRUE(drawn_at(lines, concal::plot::to_page_px(drawing.panels[2], 50.0, 300.0), kTol_px));
  EXPECT_TRUE(drawn_at(lines, concal::plot::to_page_px(drawing.panels[0], 1.0, 211.0), kTol_px));
  for (const auto& s : figure.panels[1].series) EXPECT_EQ(s.label.find("T500"), std::string::npos);
}

// The study's figure: each coarser spacing's |difference| from the finest against its wall time.
TEST_F(PlotFile, TheStudyFigureShowsEachSpacingsDifferenceFromTheFinestAgainstItsCost) {
  nlohmann::json runs = nlohmann::json::array();
  const double dp[] = {0.02, 0.01, 0.005}, wall[] = {3.0, 30.0, 400.0};
  const double slump[] = {212.0, 209.5, 209.0}, area[] = {330.0, 341.0, 345.0};
  for (int i = 0; i < 3; ++i) {
    runs.push_back({{"sweep", "resolution"},
                    {"dp_m", dp[i]},
                    {"wall_s", wall[i]},
                    {"slump_mm", slump[i]},
                    {"spread_area_mm", area[i]}});
  }
  // A plateau sweep's row is not a resolution's: it is left out.
  runs.push_back({{"sweep", "plateau"},
                  {"dp_m", 0.005},
                  {"wall_s", 1.0},
                  {"slump_mm", 100.0},
                  {"spread_area_mm", 1.0}});
  const nlohmann::json study = {{"model_source", "test"}, {"runs", runs}};
  EXPECT_EQ(concal::cli::result_kind(study), "study");
  const Figure figure = concal::cli::study_figure("study", study);
  const auto& s = figure.panels[0].series;
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].x, (std::vector<double>{3.0, 30.0}));
  EXPECT_DOUBLE_EQ(s[0].y[0], 3.0);
  EXPECT_DOUBLE_EQ(s[0].y[1], 0.5);
  EXPECT_DOUBLE_EQ(s[1].y[0], 15.0);
  EXPECT_EQ(s[0].point_labels[1], "dp 10 mm");
  EXPECT_TRUE(figure.panels[0].log_x && figure.panels[0].log_y);
  const auto drawing = concal::plot::render(figure, path("study.png"));
  EXPECT_EQ(drawing.panels.size(), 1u);
}

// The calibration's figure: a misfit per evaluation and, per measure, what each simulated; a
// T500 not reached is drawn as its bound, apart from the values.
TEST_F(PlotFile, TheCalibrationFigureShowsEveryEvaluationAgainstTheMeasuredValues) {
  const nlohmann::json calibration = {
      {"measured",
       {{"spread_mm", 600.0}, {"spread_sd_mm", 15.0}, {"t500_s", 2.0}, {"t500_sd_s", 0.5}}},
      {"evaluations",
       {{{"fidelity", "dp 0.02 m"},
         {"misfit", 40.0},
         {"simulated",
          {{"spread_mm", 500.0}, {"t500_s", nullptr}, {"t500_not_reached_by_s", 10.0}}}},
        {{"fidelity", "dp 0.01 m"},
         {"misfit", 0.2},
         {"simulated", {{"spread_mm", 595.0}, {"t500_s", 2.2}}}}}}};
  const Figure figure = concal::cli::calibration_figure("calibration", calibration);
  ASSERT_EQ(figure.panels.size(), 3u);            // misfit, spread, T500
  ASSERT_EQ(figure.panels[0].series.size(), 2u);  // a series per fidelity
  EXPECT_EQ(figure.panels[0].series[1].y, (std::vector<double>{0.2}));
  const auto& t500 = figure.panels[2];
  ASSERT_EQ(t500.series.size(), 3u);
  EXPECT_EQ(t500.series[1].y, (std::vector<double>{2.2}));  // the value
  EXPECT_EQ(t500.series[2].x, (std::vector<double>{1.0}));  // the bound, at evaluation 1
  EXPECT_EQ(t500.series[2].y, (std::vector<double>{10.0}));
  EXPECT_EQ(t500.series[0].y_low, (std::vector<double>{1.5, 1.5}));
  concal::plot::render(figure, path("calibration.svg"));
  pugi::xml_document doc;
  EXPECT_TRUE(doc.load_file(path("calibration.svg").c_str()));
}

// The vane's figure: each step's torque ± sd against its speed beside the two models' torques.
TEST_F(PlotFile, TheVaneFigureDrawsEachStepBesideTheModels) {
  concal::virtual_rheometer::VaneResult r;
  r.geometry = concal::analytic::seed_vane_geometry();
  for (int k = 0; k < 3; ++k) {
    concal::virtual_rheometer::VaneStep step;
    step.speed_rps = 0.5 - 0.15 * k;
    step.from_s = 2.0 + 4 * k;
    step.to_s = 4.0 + 4 * k;
    step.torque_Nm = 0.25 - 0.02 * k;
    step.torque_sd_Nm = 0.01;
    step.six_region_torque_Nm = 0.27 - 0.02 * k;
    step.reiner_riwlin_torque_Nm = 0.28 - 0.03 * k;
    step.profile = {{0.05, 1.0, 2.0, 10}, {0.07, 0.4, 1.0, 12}};
    r.steps.push_back(step);
    r.log.push_back({step.to_s, step.speed_rps, step.torque_Nm});
  }
  const Figure figure = concal::cli::vane_figure("vane", r);
  const auto drawing = concal::plot::render(figure, path("vane.svg"));
  const auto lines = svg_polylines(path("vane.svg"));
  for (const auto& step : r.steps) {
    EXPECT_TRUE(drawn_at(lines,
                         concal::plot::to_page_px(drawing.panels[1], step.speed_rps,
                                                  step.torque_Nm + step.torque_sd_Nm),
                         kTol_px));
    EXPECT_TRUE(drawn_at(
        lines,
        concal::plot::to_page_px(drawing.panels[1], step.speed_rps, step.reiner_riwlin_torque_Nm),
        kTol_px));
  }
  EXPECT_EQ(figure.panels[2].series.size(), 4u);  // a turning profile per step, and the tip
}

}  // namespace
