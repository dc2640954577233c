// umbra: occlusion awareness for automated vehicles, from the command line.
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "umbra/error.hpp"
#include "umbra/memory.hpp"

namespace {

const char* kUsage =
    "usage: umbra <command> [options]\n"
    "\n"
    "commands:\n"
    "  validate FILE...     read CommonRoad files or Lanelet2 maps, print what they hold and every warning\n"
    "  run [SCENARIO]       replay a scenario: visibility, occlusion tracking, phantoms, risk\n"
    "  compare SCENARIO...  grid against polygon variant: areas, IoU, step times\n"
    "  drive [SCENARIO]     closed loop: a Frenet planner with the occlusion module\n"
    "  reproduce [SCENARIO] the paper's T-junction experiments (modes, R_max sweep), with plots\n"
    "  evaluate DIR|FILE... the closed loop over a scenario set: outcomes per mode, in parallel\n"
    "  config               print every parameter with its default and unit (YAML); --parity\n"
    "  report DIR           an HTML page of a run's or drive's output (slider, curves, summary); --video\n"
    "\n"
    "options:\n"
    "  -h, --help           this help; `umbra <command> --help` for a command\n"
    "  --version            print the version\n"
    "\n"
    "Exit codes: 0 success, 1 usage error, 2 unusable input (the message names file and line),\n"
    "3 internal error (a failure umbra cannot explain by its input: please report it).\n";

// The subcommands, each with the function that parses its own options
// (CLI11, samples/umbra/options.hpp) and runs it.
struct Command {
  const char* name;
  int (*run)(const umbra::cli::Args&);
};
constexpr Command kCommands[] = {
    {"validate", umbra::cli::cmd_validate},   {"run", umbra::cli::cmd_run},
    {"compare", umbra::cli::cmd_compare},     {"drive", umbra::cli::cmd_drive},
    {"reproduce", umbra::cli::cmd_reproduce}, {"config", umbra::cli::cmd_config},
    {"report", umbra::cli::cmd_report},       {"evaluate", umbra::cli::cmd_evaluate},
};

}  // namespace

void umbra::cli::print_error(const std::string& what) { std::cerr << "error: " << what << "\n"; }

namespace {

// Which subcommand, and the arguments after its name; or an exit code
// (help, version, usage errors).
int dispatch(int argc, char** argv) {
  CLI::App app("umbra");
  app.set_help_flag();  // umbra's own text (kUsage)
  bool help = false, version = false;
  app.add_flag("-h,--help", help);
  app.add_flag("--version", version);
  app.require_subcommand(0, 1);
  const Command* chosen = nullptr;
  for (const Command& c : kCommands) {
    CLI::App* sub = app.add_subcommand(c.name);
    sub->prefix_command();  // everything after the name is the command's (its own CLI11 parser)
    sub->set_help_flag();
    sub->callback([&chosen, &c] { chosen = &c; });
  }
  app.add_subcommand("help")->callback([&help] { help = true; });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const bool word = argc > 1 && argv[1][0] != '-';
    umbra::cli::print_error(word ? "unknown command '" + std::string(argv[1]) + "'; see umbra --help"
                                 : std::string(e.what()) + "; see umbra --help");
    return umbra::kExitUsage;
  }
  if (version) {
    std::printf("umbra %s\n", UMBRA_VERSION);
    return 0;
  }
  if (help || !chosen) {
    std::fputs(kUsage, help ? stdout : stderr);
    return help ? 0 : umbra::kExitUsage;
  }
  return chosen->run(app.get_subcommand(chosen->name)->remaining());
}

}  // namespace

int main(int argc, char** argv) {
  // A file size limit (ulimit -f) makes a write fail (EFBIG), reported as an
  // error, instead of killing the program.
  std::signal(SIGXFSZ, SIG_IGN);
  // A set evaluation loads one scenario after another: reuse the memory.
  umbra::retain_freed_memory();
  try {
    return dispatch(argc, argv);
  } catch (const umbra::InternalError& e) {
    umbra::cli::print_error(std::string("internal: ") + e.what());
    return umbra::kExitInternal;
  } catch (const std::exception& e) {  // InputError, invalid_argument, length_error
    umbra::cli::print_error(e.what());
    return umbra::kExitBadInput;
  }
}
