// The glint subcommands. Each returns the process exit code: 0 success, 1 the input is invalid
// (the document has problems, the fit failed), 2 the command line or a file is unusable.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "glint/core/document.h"

namespace glint::cli {

int runFit(const std::vector<std::string>& args);
int runEval(const std::vector<std::string>& args);
int runCheck(const std::vector<std::string>& args);
int runExample(const std::vector<std::string>& args);
int runRender(const std::vector<std::string>& args);
int runApply(const std::vector<std::string>& args);
int runServe(const std::vector<std::string>& args);

/// Reads a document or recipe file (protocol/document_file.h). On failure prints every problem
/// and sets `code` to the exit status (2 unreadable, 1 invalid).
std::optional<Document> loadDocumentFile(const std::string& path, int& code);

}  // namespace glint::cli
