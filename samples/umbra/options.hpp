// The programs' command-line options: usage errors (exit 1), help, values.
#pragma once

#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "umbra/closed_loop.hpp"
#include "umbra/config.hpp"

namespace umbra::cli {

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

// The value after option args[i] (advances i); throws UsageError when it is missing.
std::string option_value(const std::vector<std::string>& args, std::size_t& i);
// A number option's value; throws UsageError naming the option. `allow_inf`
// also takes "inf" / "infinity" (thresholds).
double parse_number(const std::string& opt, const std::string& v, bool allow_inf = false);
// "on" or "off"; throws UsageError naming the option.
bool parse_on_off(const std::string& opt, const std::string& v);

// The configuration the other options start from: the --profile preset
// (default paper; an unknown name is a UsageError) overridden by the
// --config file, whose own `profile:` key wins. `config_file` gets the path.
EngineConfig base_config(const std::vector<std::string>& args, std::string* config_file = nullptr);
// --cadence K: a whole number in [1, 100]; throws UsageError.
int parse_cadence(const std::string& v);

// --variant: "grid" or "polygon"; throws UsageError otherwise.
void check_variant(const std::string& v);
// --mode: "ours", "notrack", "baseline", "omniscient"; throws UsageError otherwise.
DriveMode parse_mode(const std::string& s);
// --add-agent "TYPE,x,y,velocity,step[,orientation]" (TYPE: car, truck,
// bicycle, pedestrian, motorcycle, bus); throws UsageError.
AddedAgent parse_added_agent(const std::string& s);

}  // namespace umbra::cli
