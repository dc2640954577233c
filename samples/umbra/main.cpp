// umbra: occlusion awareness for automated vehicles, from the command line.
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>

#include "commands.hpp"
#include "umbra/error.hpp"

namespace {

const char* kUsage =
    "usage: umbra <command> [options]\n"
    "\n"
    "commands:\n"
    "  validate FILE...     read CommonRoad files, print what they hold and every warning\n"
    "  run [SCENARIO]       replay a scenario: visibility, occlusion tracking, phantoms, risk\n"
    "  compare SCENARIO...  grid against polygon variant: areas, IoU, step times\n"
    "  drive [SCENARIO]     closed loop: a Frenet planner with the occlusion module\n"
    "  reproduce [SCENARIO] the paper's T-junction experiments (modes, R_max sweep), with plots\n"
    "  config               print every parameter with its default and unit (YAML); --parity\n"
    "  report DIR           an HTML page of a run's or drive's output (slider, curves, summary); --video\n"
    "\n"
    "options:\n"
    "  -h, --help           this help; `umbra <command> --help` for a command\n"
    "  --version            print the version\n"
    "\n"
    "Exit codes: 0 success, 1 usage error, 2 unusable input (the message names file and line),\n"
    "3 internal error (a failure umbra cannot explain by its input: please report it).\n";

}  // namespace

void umbra::cli::print_error(const std::string& what) { std::cerr << "error: " << what << "\n"; }

int main(int argc, char** argv) {
  // A file size limit (ulimit -f) makes a write fail (EFBIG), reported as an
  // error, instead of killing the program.
  std::signal(SIGXFSZ, SIG_IGN);
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 1;
  }
  const std::string cmd = argv[1];
  umbra::cli::Args rest(argv + 2, argv + argc);
  if (cmd == "-h" || cmd == "--help" || cmd == "help") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (cmd == "--version") {
    std::printf("umbra %s\n", UMBRA_VERSION);
    return 0;
  }
  try {
    if (cmd == "validate") return umbra::cli::cmd_validate(rest);
    if (cmd == "run") return umbra::cli::cmd_run(rest);
    if (cmd == "config") return umbra::cli::cmd_config(rest);
    if (cmd == "compare") return umbra::cli::cmd_compare(rest);
    if (cmd == "drive") return umbra::cli::cmd_drive(rest);
    if (cmd == "reproduce") return umbra::cli::cmd_reproduce(rest);
    if (cmd == "report") return umbra::cli::cmd_report(rest);
  } catch (const umbra::InternalError& e) {
    umbra::cli::print_error(std::string("internal: ") + e.what());
    return umbra::kExitInternal;
  } catch (const std::exception& e) {  // InputError, invalid_argument, length_error
    umbra::cli::print_error(e.what());
    return umbra::kExitBadInput;
  }
  umbra::cli::print_error("unknown command '" + cmd + "'; see umbra --help");
  return umbra::kExitUsage;
}
