// The glint subcommands. Each returns the process exit code: 0 success, 1 the input is invalid
// (the document has problems, the fit failed), 2 the command line or a file is unusable.
#pragma once

#include <string>
#include <vector>

namespace glint::cli {

int runFit(const std::vector<std::string>& args);
int runEval(const std::vector<std::string>& args);
int runCheck(const std::vector<std::string>& args);
int runExample(const std::vector<std::string>& args);

}  // namespace glint::cli
