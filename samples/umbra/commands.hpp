// The subcommands of the umbra program. Each returns the process exit code:
// 0 success, 1 usage error, 2 unusable input.
#pragma once

#include <string>
#include <vector>

namespace umbra::cli {

using Args = std::vector<std::string>;

int cmd_validate(const Args& args);
int cmd_run(const Args& args);
int cmd_config(const Args& args);
int cmd_drive(const Args& args);
int cmd_reproduce(const Args& args);
int cmd_compare(const Args& args);
int cmd_report(const Args& args);
int cmd_evaluate(const Args& args);

// Prints "error: <what>" to stderr.
void print_error(const std::string& what);

}  // namespace umbra::cli
