// CLI11's parse errors in the project's words: one line that names what was typed and
// what would be right ("--frames many: expected a number from 1 to 10000000"), not the
// library's own ("Value many not in range 1 to 10000000", "The following arguments were
// not expected: red --colour").
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace spheremap {

// `args` are the command line's words after the program's name, for the first extra word
// as typed (CLI11 lists extras in reverse); `command` the subcommand parsed ("" for none).
std::string usageErrorText(const CLI::ParseError& error, const std::vector<std::string>& args, const std::string& command);

}  // namespace spheremap
