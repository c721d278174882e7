// concal: calibrate fresh-concrete rheology. Each subcommand lives in commands.cpp; see
// ARCHITECTURE.md for the path from here to each module.
#include <fmt/format.h>
#include <time.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <fmt/ranges.h>
#include <atomic>
#include <csignal>
#include <filesystem>

#include "commands.hpp"
#include "concal/analytic/errors.hpp"
#include "concal/solver/run_loop.hpp"
#include "concal/solver/simulation.hpp"
#include "report.hpp"

int main(int argc, char** argv) {
  CLI::App app{"concal: fresh-concrete rheology from vane logs, virtual tests and calibration"};
  app.set_version_flag("--version", CONCAL_VERSION);
  app.require_subcommand(1);
  // Options of the app itself may stand before or after the subcommand's.
  app.fallthrough();
  double max_memory_GiB = 0;
  app.add_option("--max-memory-GiB", max_memory_GiB,
                 "Memory a simulation may use (default: what the machine has available); a scene "
                 "that would need more is refused with the spacing that fits")
      ->check(concal::cli::positive_number());

  std::function<int()> run;
  concal::cli::FitArgs fit_args;
  concal::cli::FilterCommandArgs filter_args;
  concal::cli::ConvertArgs convert_args;
  concal::cli::add_fit_command(app, fit_args, run);
  concal::cli::add_filter_command(app, filter_args, run);
  concal::cli::add_convert_command(app, convert_args, run);
  concal::cli::SimulateArgs simulate_args;
  concal::cli::VerifyArgs verify_args;
  concal::cli::add_simulate_command(app, simulate_args, run);
  concal::cli::add_verify_command(app, verify_args, run);
  concal::cli::SlumpArgs slump_args;
  concal::cli::add_slump_command(app, slump_args, run);
  concal::cli::StudyArgs study_args;
  concal::cli::add_study_command(app, study_args, run);
  concal::cli::ValidateSlumpArgs validate_slump_args;
  concal::cli::add_validate_slump_command(app, validate_slump_args, run);
  concal::cli::VaneArgs vane_args;
  concal::cli::add_vane_command(app, vane_args, run);
  concal::cli::PumpArgs pump_args;
  concal::cli::add_pump_command(app, pump_args, run);
  concal::cli::CalibrateArgs calibrate_args;
  concal::cli::add_calibrate_command(app, calibrate_args, run);
  concal::cli::ReportArgs report_args;
  concal::cli::add_report_command(app, report_args, run);
  concal::cli::PlotArgs plot_args;
  concal::cli::add_plot_command(app, plot_args, run);
  concal::cli::add_scene_keys_command(app, run);
  concal::cli::add_info_command(app, run);

  concal::cli::set_command_line(argc, argv);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version print and succeed; every other parse error is a user error (exit 1)
    // in the one form of the README's contract.
    if (e.get_exit_code() == 0) return app.exit(e);
    // A misspelt command is left over as an extra word, which CLI11 reports as "a subcommand is
    // required": name the word and the commands instead.
    if (app.get_subcommands().empty() && !app.remaining().empty()) {
      std::vector<std::string> names;
      for (const CLI::App* sub : app.get_subcommands({})) names.push_back(sub->get_name());
      fmt::print(stderr, "concal: error: unknown command '{}'; commands: {}\n",
                 app.remaining().front(), fmt::join(names, ", "));
      return 1;
    }
    fmt::print(stderr, "concal: error: {} (concal --help, or concal COMMAND --help)\n", e.what());
    return 1;
  }
  // CLI11 reads "nan" and "inf" as numbers; no option of concal means either, and a NaN slips past
  // every range check (a NaN plateau viscosity became the default one). Refused here for all.
  if (const auto bad = concal::cli::non_finite_number(app)) {
    fmt::print(stderr, "concal: error: {}: not a finite number\n", *bad);
    return 1;
  }
  concal::solver::set_memory_limit_bytes(max_memory_GiB * 0x1p30);
  // Ctrl-C or a TERM from a scheduler: every run stops after its step and the command writes what
  // was done, then exits 128 + the signal (130, 143). A signal a second or more after the first
  // ends the process at once; one sooner is the same request delivered twice (coreutils' timeout
  // and batch schedulers signal the process and its group).
  for (int signal : {SIGINT, SIGTERM}) {
    std::signal(signal, [](int s) {
      static std::atomic<long long> first_ns{0};
      timespec now{};
      ::clock_gettime(CLOCK_MONOTONIC, &now);  // async-signal-safe
      const long long ns = now.tv_sec * 1000000000LL + now.tv_nsec;
      if (!concal::solver::stop_requested()) {
        first_ns.store(ns);
        concal::solver::request_stop(s);
      } else if (ns - first_ns.load() >= 1000000000LL) {
        ::_exit(128 + s);
      }
    });
  }
  const auto status = [](int rc) {
    const int signal = concal::solver::stop_requested();
    return signal ? 128 + signal : rc;
  };
  try {
    return status(run());
  } catch (const concal::InputError& e) {
    fmt::print(stderr, "concal: error: {}\n", e.what());
  } catch (const concal::InvalidParameter& e) {
    fmt::print(stderr, "concal: error: {}\n", e.what());
  } catch (const std::filesystem::filesystem_error& e) {
    // A folder that cannot be created or written (a file in its place, no permission).
    fmt::print(stderr, "concal: error: {}: {}\n", e.path1().string(), e.code().message());
  } catch (const std::exception& e) {
    fmt::print(stderr, "concal: internal error: {}\n", e.what());
    return 3;
  }
  return 1;
}
