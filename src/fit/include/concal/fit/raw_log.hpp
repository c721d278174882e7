// Reading a raw vane-rheometer log: a CSV of time, rotational speed and torque samples.
//
// Format (what instruments and spreadsheets export):
// - one header row; `#` comment lines and blank lines anywhere are skipped;
// - delimiter `,`, `;` or tab, detected from the header; with `;` or tab, a decimal comma is
//   accepted;
// - columns found by name, case-insensitive: time (`time`, `t`), speed (`speed`,
//   `rotational speed`, `rotation speed`, `n`), torque (`torque`); other columns are ignored;
// - the unit follows the name in `()` or `[]`, or after an underscore (`torque_Nm`):
//   time s, ms, min; speed rps, rev/s, r/s, rpm, rev/min, 1/min, min-1, rad/s; torque Nm, N·m,
//   N.m, N-m, N m, mNm, mN·m, mN.m, Nmm (N·mm).
//   A name without a unit is read in SI (s, rev/s, N·m) with a warning; an unknown unit is an
//   error.
// Errors name the file, the line and the problem.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace concal::fit {

struct RawLog {
  std::string source;  // file name, for messages
  std::vector<double> time_s;
  std::vector<double> speed_rps;  // magnitude of the rotational speed
  std::vector<double> torque_Nm;  // magnitude of the torque
  std::vector<int> line;          // source line of each sample (1-based)
  std::vector<std::string> warnings;

  std::size_t size() const { return torque_Nm.size(); }
};

// Reads and checks a log: throws concal::InputError("FILE:LINE: problem") for a missing or empty
// file, no header, a missing column, an unknown unit, a non-numeric or non-finite cell, time not
// increasing, no rotation at all, or a torque that never changes.
RawLog read_raw_log(const std::string& path);
RawLog parse_raw_log(std::string_view text, const std::string& source);

// A table of (speed, torque) pairs, one per row, such as plateau points or a paper's table: the
// same format rules, but no time column is needed (time_s stays empty).
RawLog read_point_table(const std::string& path);
RawLog parse_point_table(std::string_view text, const std::string& source);

}  // namespace concal::fit
