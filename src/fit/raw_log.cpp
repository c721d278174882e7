#include "concal/fit/raw_log.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <span>
#include <sstream>

#include "concal/analytic/errors.hpp"
#include "concal/analytic/files.hpp"

namespace concal::fit {
namespace {

enum class Quantity { time, speed, torque };

const char* quantity_name(Quantity q) {
  switch (q) {
    case Quantity::time:
      return "time";
    case Quantity::speed:
      return "speed";
    case Quantity::torque:
      return "torque";
  }
  return "?";
}

struct Unit {
  std::string_view spelling;  // compared case-sensitively after removing spaces
  double to_si;
};

// Units per quantity, with the factor to s, rev/s and N·m. "N·m" arrives as UTF-8 bytes.
constexpr Unit kTimeUnits[] = {{"s", 1.0}, {"sec", 1.0}, {"ms", 1e-3}, {"min", 60.0}};
constexpr Unit kSpeedUnits[] = {{"rps", 1.0},
                                {"rev/s", 1.0},
                                {"r/s", 1.0},
                                {"1/s", 1.0},
                                {"rpm", 1.0 / 60.0},
                                {"rev/min", 1.0 / 60.0},
                                {"r/min", 1.0 / 60.0},
                                {"1/min", 1.0 / 60.0},
                                {"min-1", 1.0 / 60.0},
                                {"min^-1", 1.0 / 60.0},
                                {"rad/s", 0.15915494309189535}};
// N·m in its spellings, including the UTF-8 middle dot (C2 B7) and dot operator (E2 8B 85).
constexpr Unit kTorqueUnits[] = {
    {"Nm", 1.0},    {"N\xC2\xB7m", 1.0}, {"N\xE2\x8B\x85m", 1.0}, {"N.m", 1.0},   {"N*m", 1.0},
    {"N-m", 1.0},   {"mNm", 1e-3},       {"mN\xC2\xB7m", 1e-3},   {"mN.m", 1e-3}, {"mN*m", 1e-3},
    {"mN-m", 1e-3}, {"Nmm", 1e-3},       {"N\xC2\xB7mm", 1e-3},   {"N.mm", 1e-3}};

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  std::string out(s.substr(b, e - b));
  // Strip one pair of surrounding quotes, as spreadsheets write them.
  if (out.size() >= 2 && out.front() == '"' && out.back() == '"')
    out = out.substr(1, out.size() - 2);
  return out;
}

std::optional<Quantity> quantity_of(std::string name) {
  name = lower(trim(name));
  std::replace(name.begin(), name.end(), '_', ' ');
  std::replace(name.begin(), name.end(), '-', ' ');
  if (name == "time" || name == "t" || name == "elapsed time") return Quantity::time;
  if (name == "speed" || name == "rotational speed" || name == "rotation speed" ||
      name == "rot speed" || name == "n")
    return Quantity::speed;
  if (name == "torque") return Quantity::torque;
  return std::nullopt;
}

std::span<const Unit> units_of(Quantity q) {
  switch (q) {
    case Quantity::time:
      return kTimeUnits;
    case Quantity::speed:
      return kSpeedUnits;
    case Quantity::torque:
      return kTorqueUnits;
  }
  return {};
}

std::string unit_list(Quantity q) {
  std::string out;
  for (const Unit& u : units_of(q)) out += (out.empty() ? "" : ", ") + std::string(u.spelling);
  return out;
}

struct ColumnHeader {
  Quantity quantity;
  double to_si;
  bool unit_given;
};

// "Torque (N·m)", "speed [rpm]", "torque_Nm", "time": the quantity and the factor to SI; an
// unknown unit on a known quantity is an error (returned as a message).
std::optional<ColumnHeader> parse_column_header(const std::string& cell, std::string* error) {
  const std::string text = trim(cell);
  std::string name = text, unit;
  if (auto open = text.find_first_of("(["); open != std::string::npos) {
    const char close = text[open] == '(' ? ')' : ']';
    const auto end = text.find(close, open);
    name = text.substr(0, open);
    unit = text.substr(open + 1, end == std::string::npos ? std::string::npos : end - open - 1);
  } else if (!quantity_of(text)) {
    if (auto underscore = text.rfind('_'); underscore != std::string::npos) {
      name = text.substr(0, underscore);
      unit = text.substr(underscore + 1);
    }
  }
  const auto quantity = quantity_of(name);
  if (!quantity) return std::nullopt;
  unit.erase(
      std::remove_if(unit.begin(), unit.end(), [](unsigned char c) { return std::isspace(c); }),
      unit.end());
  if (unit.empty()) return ColumnHeader{*quantity, 1.0, false};
  for (const Unit& u : units_of(*quantity)) {
    if (lower(u.spelling) == lower(unit)) {
      return ColumnHeader{*quantity, u.to_si, true};
    }
  }
  *error = fmt::format("unknown unit '{}' for the {} column '{}'; known units: {}", unit,
                       quantity_name(*quantity), text, unit_list(*quantity));
  return std::nullopt;
}

std::vector<std::string> split(std::string_view line, char delimiter) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const auto pos = line.find(delimiter, start);
    cells.emplace_back(line.substr(start, pos == std::string_view::npos ? pos : pos - start));
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return cells;
}

char detect_delimiter(std::string_view header) {
  const auto tabs = std::count(header.begin(), header.end(), '\t');
  const auto semicolons = std::count(header.begin(), header.end(), ';');
  const auto commas = std::count(header.begin(), header.end(), ',');
  if (tabs > 0 && tabs >= semicolons && tabs >= commas) return '\t';
  if (semicolons > 0 && semicolons >= commas) return ';';
  return ',';
}

bool looks_numeric(const std::string& cell) {
  const std::string t = trim(cell);
  if (t.empty()) return false;
  double value = 0;
  const auto result = std::from_chars(t.data(), t.data() + t.size(), value);
  return result.ec == std::errc() && result.ptr == t.data() + t.size();
}

// Parses a finite number; `decimal_comma` turns "1,25" into 1.25. Returns nullopt on failure.
std::optional<double> parse_number(std::string cell, bool decimal_comma) {
  cell = trim(cell);
  if (decimal_comma) std::replace(cell.begin(), cell.end(), ',', '.');
  if (cell.empty()) return std::nullopt;
  double value = 0;
  const char* begin = cell.data();
  if (*begin == '+') ++begin;
  const auto result = std::from_chars(begin, cell.data() + cell.size(), value);
  if (result.ec != std::errc() || result.ptr != cell.data() + cell.size()) return std::nullopt;
  return value;
}

bool is_skippable(std::string_view line) {
  for (char c : line) {
    if (c == '#') return true;
    if (!std::isspace(static_cast<unsigned char>(c))) return false;
  }
  return true;  // blank
}

}  // namespace

namespace {

// Shared by raw logs (time, speed, torque) and point tables (speed, torque; time optional).
RawLog parse_table(std::string_view text, const std::string& source, bool is_raw_log) {
  RawLog log;
  log.source = source;
  auto fail = [&](int line, const std::string& problem) -> void {
    throw InputError(line > 0 ? fmt::format("{}:{}: {}", source, line, problem)
                              : fmt::format("{}: {}", source, problem));
  };
  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos) fail(0, "the file is empty");
  if (text.starts_with("\xFF\xFE") || text.starts_with("\xFE\xFF")) {
    fail(0, "the file is UTF-16 text: save it as UTF-8 or ASCII CSV");
  }
  // Control bytes other than tab, CR and LF do not occur in a CSV export: a binary file (a
  // spreadsheet's .xlsx, an instrument's raw dump) given in place of one.
  if (const auto bad = std::find_if(text.begin(), text.end(),
                                    [](char c) {
                                      const auto u = static_cast<unsigned char>(c);
                                      return (u < 0x20 && c != '\t' && c != '\r' && c != '\n') ||
                                             u == 0x7F;
                                    });
      bad != text.end()) {
    const auto offset = static_cast<std::size_t>(bad - text.begin());
    fail(static_cast<int>(std::count(text.begin(), bad, '\n')) + 1,
         fmt::format("byte 0x{:02X} at offset {} is not text: give the rheometer's CSV export",
                     static_cast<unsigned char>(*bad), offset));
  }

  std::vector<std::string_view> lines;
  for (std::size_t start = 0; start <= text.size();) {
    auto end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  if (lines.size() >= 1 && lines[0].size() >= 3 && lines[0].substr(0, 3) == "\xEF\xBB\xBF") {
    lines[0].remove_prefix(3);  // UTF-8 byte-order mark from spreadsheet exports
  }

  std::size_t header_index = 0;
  while (header_index < lines.size() && is_skippable(lines[header_index])) ++header_index;
  if (header_index == lines.size()) fail(0, "the file has only comments and blank lines");
  const int header_line = static_cast<int>(header_index) + 1;
  const char delimiter = detect_delimiter(lines[header_index]);
  // A decimal comma is unambiguous whenever the comma is not the delimiter (`;` or tab).
  const bool decimal_comma = delimiter != ',';
  const std::vector<std::string> header = split(lines[header_index], delimiter);
  if (std::all_of(header.begin(), header.end(), looks_numeric)) {
    fail(header_line,
         "no header row: the first line holds numbers; add a header such as "
         "'time_s,speed_rps,torque_Nm'");
  }

  int column[3] = {-1, -1, -1};
  double to_si[3] = {1, 1, 1};
  for (std::size_t c = 0; c < header.size(); ++c) {
    std::string error;
    const auto parsed = parse_column_header(header[c], &error);
    if (!error.empty()) fail(header_line, error);
    if (!parsed) continue;
    const int q = static_cast<int>(parsed->quantity);
    if (column[q] >= 0) {
      fail(header_line,
           fmt::format("two {} columns ('{}' and '{}')", quantity_name(parsed->quantity),
                       trim(header[column[q]]), trim(header[c])));
    }
    column[q] = static_cast<int>(c);
    to_si[q] = parsed->to_si;
    if (!parsed->unit_given) {
      log.warnings.push_back(fmt::format("{}:{}: column '{}' has no unit; read as {}", source,
                                         header_line, trim(header[c]),
                                         parsed->quantity == Quantity::time    ? "s"
                                         : parsed->quantity == Quantity::speed ? "rev/s"
                                                                               : "N·m"));
    }
  }
  std::string found;
  for (const auto& h : header) found += (found.empty() ? "'" : ", '") + trim(h) + "'";
  for (int q = is_raw_log ? 0 : 1; q < 3; ++q) {
    if (column[q] < 0) {
      fail(header_line, fmt::format("no {} column (found {}); name one 'time_s', 'speed_rps' or "
                                    "'torque_Nm' as appropriate",
                                    quantity_name(static_cast<Quantity>(q)), found));
    }
  }

  double most_negative_speed = 0, most_negative_torque = 0;
  for (std::size_t i = header_index + 1; i < lines.size(); ++i) {
    if (is_skippable(lines[i])) continue;
    const int line_no = static_cast<int>(i) + 1;
    const std::vector<std::string> cells = split(lines[i], delimiter);
    // Cells past the header's are a misaligned row, most often a decimal comma in a
    // comma-separated file ("0,5" read as two cells); an empty trailing cell is harmless.
    if (cells.size() > header.size() &&
        std::any_of(cells.begin() + static_cast<std::ptrdiff_t>(header.size()), cells.end(),
                    [](const std::string& c) { return !trim(c).empty(); })) {
      fail(line_no, fmt::format("{} cells, but the header has {}: with a decimal comma, separate "
                                "the columns with ';' or a tab",
                                cells.size(), header.size()));
    }
    double values[3] = {0, 0, 0};
    for (int q = column[0] < 0 ? 1 : 0; q < 3; ++q) {
      const auto c = static_cast<std::size_t>(column[q]);
      if (c >= cells.size()) {
        fail(line_no, fmt::format("{} cells, but the {} column '{}' is column {}", cells.size(),
                                  quantity_name(static_cast<Quantity>(q)), trim(header[c]), c + 1));
      }
      const auto value = parse_number(cells[c], decimal_comma);
      if (!value) {
        fail(line_no,
             fmt::format("{} value '{}' is not a number", trim(header[c]), trim(cells[c])));
      }
      if (!std::isfinite(*value)) {
        fail(line_no, fmt::format("{} value '{}' is not finite", trim(header[c]), trim(cells[c])));
      }
      values[q] = *value * to_si[q];
      // Beyond any rheometer: the largest concrete rheometers measure ~100 N·m and turn at a few
      // rev/s, so a value 1000× past that is a wrong unit or a corrupt file, and squared in the
      // fit it would overflow (a log scaled by 1e300 fitted to R² = NaN).
      constexpr double kLargest[3] = {std::numeric_limits<double>::infinity(), 100.0, 1e5};
      if (std::abs(values[q]) > kLargest[q]) {
        fail(line_no,
             fmt::format("{} value '{}' is beyond what a rheometer measures (|{}| ≤ {:g} "
                         "{}): check the column's unit",
                         trim(header[c]), trim(cells[c]), quantity_name(static_cast<Quantity>(q)),
                         kLargest[q], q == 1 ? "rev/s" : "N·m"));
      }
    }
    if (is_raw_log && !log.time_s.empty() && !(values[0] > log.time_s.back())) {
      fail(line_no, fmt::format("time {} s does not increase (previous sample: {} s at line {})",
                                values[0], log.time_s.back(), log.line.back()));
    }
    most_negative_speed = std::min(most_negative_speed, values[1]);
    most_negative_torque = std::min(most_negative_torque, values[2]);
    if (column[0] >= 0) log.time_s.push_back(values[0]);
    log.speed_rps.push_back(std::abs(values[1]));
    log.torque_Nm.push_back(std::abs(values[2]));
    log.line.push_back(line_no);
  }
  if (log.torque_Nm.empty()) fail(header_line, "the header is followed by no data rows");
  if (!is_raw_log) return log;
  const double max_speed = *std::max_element(log.speed_rps.begin(), log.speed_rps.end());
  const double max_torque = *std::max_element(log.torque_Nm.begin(), log.torque_Nm.end());
  // Encoder and bridge noise around zero is normal; only a real reversal deserves a word.
  if (most_negative_speed < -0.05 * max_speed || most_negative_torque < -0.05 * max_torque) {
    log.warnings.push_back(fmt::format(
        "{}: negative speed or torque values (down to {} rev/s, {} N·m); their magnitudes are used",
        source, most_negative_speed, most_negative_torque));
  }
  if (!(max_speed > 1e-3)) {
    fail(0,
         fmt::format("no rotation: the speed never exceeds 0.001 rev/s (max {} rev/s)", max_speed));
  }
  const auto [tmin, tmax] = std::minmax_element(log.torque_Nm.begin(), log.torque_Nm.end());
  if (!(*tmax - *tmin > 1e-12 * std::max(1.0, *tmax))) {
    fail(0, fmt::format("the torque is constant ({} N·m) over the whole log: check the sensor "
                        "column",
                        *tmin));
  }
  return log;
}

}  // namespace

RawLog parse_raw_log(std::string_view text, const std::string& source) {
  return parse_table(text, source, true);
}

RawLog read_raw_log(const std::string& path) {
  return parse_raw_log(read_file(path, "the log"), path);
}

RawLog parse_point_table(std::string_view text, const std::string& source) {
  return parse_table(text, source, false);
}

RawLog read_point_table(const std::string& path) {
  return parse_point_table(read_file(path, "the point table"), path);
}

}  // namespace concal::fit
