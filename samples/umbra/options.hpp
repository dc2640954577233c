// The programs' command-line options, parsed by CLI11: typed values with
// ranges, --opt=value, repeatable options; umbra's own help texts and exit
// codes (0 after -h/--help, 1 for a usage error, printed as "error: ...").
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "umbra/closed_loop.hpp"
#include "umbra/config.hpp"

namespace umbra::cli {

// The most steps a run or drive takes (a day at 0.1 s), and the coarsest cadence.
inline constexpr long long kMaxSteps = 1'000'000;
inline constexpr long long kMaxCadenceSteps = 100;

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct HelpRequested {};

// Runs `parse` (which throws HelpRequested or UsageError): on -h prints
// `help` and gives exit code 0, on a usage error prints it and gives 1;
// otherwise nullopt (go on).
template <class Parse>
std::optional<int> parse_or_exit(Parse&& parse, const char* help) {
  try {
    parse();
  } catch (const HelpRequested&) {
    std::fputs(help, stdout);
    return 0;
  } catch (const UsageError& e) {
    print_error(e.what());
    return 1;
  }
  return std::nullopt;
}

// One command's options. Options write into their variables when given, in
// the order they were added (not the command line's), so --profile and
// --config, added first, set the configuration the others then override.
class OptionSet {
 public:
  explicit OptionSet(const std::string& command);
  CLI::App& app() { return app_; }
  // --profile P (paper or strict) and --config FILE.yaml (whose own
  // `profile:` key wins); `cfg` starts as the paper profile. Add these first.
  void add_profile_and_config(EngineConfig& cfg, std::string* config_file = nullptr);
  // Throws HelpRequested for -h/--help and UsageError for anything wrong,
  // naming the option and ending "; see umbra COMMAND --help".
  void parse(const Args& args);

 private:
  CLI::App app_;
  std::string command_, profile_ = "paper";
};

// The outputs of run and drive: --out DIR, --frames, --report, --video FILE.
struct OutputOptions {
  std::string out;
  bool frames = false, report = false;
  std::string video;
  void add_to(CLI::App& app);
  // After parsing: --frames, --report and --video need --out (UsageError);
  // the report and the video are made of the frames, so they imply --frames.
  void check();
};

// Validators for CLI11 options, on the text before conversion, so that the
// message names what was wrong ("--steps takes a whole number in [0, 1e6],
// got '2.5'").
// A whole number in [lo, hi] (no fraction, exponent or infinity).
CLI::Validator whole_number(long long lo, long long hi);
// A finite number in [lo, hi]; `allow_inf` also takes inf / infinity.
CLI::Validator number_in(double lo, double hi, bool allow_inf = false);
// A finite number > 0.
CLI::Validator positive_number();
// An on|off option writing `b`.
CLI::Option* add_on_off(CLI::App& app, const std::string& name, bool& b, const std::string& what);

// --mode: "ours", "notrack", "baseline", "omniscient", "frenetix-occlusion"; throws UsageError otherwise.
DriveMode parse_mode(const std::string& s);
// The --mode names, in the order help texts list them.
std::vector<std::string> mode_names();
// --add-agent "TYPE,x,y,velocity,step[,orientation]" (TYPE: car, truck,
// bicycle, pedestrian, motorcycle, bus); throws UsageError.
AddedAgent parse_added_agent(const std::string& s);
// --variant: "grid" or "polygon"; throws UsageError otherwise.
void check_variant(const std::string& v);

}  // namespace umbra::cli
