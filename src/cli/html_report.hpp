// `concal report`: one self-contained HTML page per mix from the results the commands wrote (a
// fit's, a slump's, a calibration's JSON): the inputs, the plateau table, the fits with their
// intervals and the recommendation, the slump, the calibration, the warnings, the figures inline
// as SVG, and the command and version that made each result. No script, style sheet, font or
// image is fetched: the page is one file that opens anywhere and can be mailed or archived.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "concal/fit/raw_log.hpp"

namespace concal::cli {

// A result file read back, with where it came from.
struct ReportSource {
  std::string path;
  nlohmann::json result;
};

struct ReportInputs {
  std::string title;  // the mix's name
  std::string notes;  // free text from the mix file
  std::optional<ReportSource> fit, slump, calibration;
  // The raw log the fit names, when it can still be read (the log's panels of the fit figure).
  std::optional<fit::RawLog> log;
  std::string generated_utc;  // when the page was made, ISO 8601
};

// Throws concal::InputError naming the file when a result lacks what its section shows (a JSON
// that is not that command's --json, or one from a concal that did not write it).
void check_report_source(const ReportSource& source, const char* kind);

std::string html_report(const ReportInputs& inputs);

// Text made safe to stand in HTML (&, <, >, ").
std::string html_escape(const std::string& text);

}  // namespace concal::cli
