// Test support: the spheremap binary run as a person or a unit runs it, through the shell,
// with its exit status, stdout and stderr apart.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

namespace spheremap::testing {

inline std::string readFile(const std::filesystem::path& path)
{
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

inline std::vector<std::string> linesOf(const std::string& text)
{
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

struct BinaryRun {
    int status = -1;  // the exit status; -1 when a signal ended it
    std::string out, err;
    std::vector<std::string> outLines() const { return linesOf(out); }
    std::vector<std::string> errLines() const { return linesOf(err); }
};

// `environment` (NAME=value words, or empty) then `program` and `args` (shell words),
// with stdout and stderr in `folder`/stdout.txt and stderr.txt. The files are emptied,
// not made anew, so stderr.txt keeps its inode from run to run and a test can name it in
// JOURNAL_STREAM. The test's own JOURNAL_STREAM and NOTIFY_SOCKET are not passed on
// (ctest under systemd would have them).
inline BinaryRun runProgram(const std::filesystem::path& program, const std::string& args,
                            const std::filesystem::path& folder, const std::string& environment = "")
{
    const auto out = folder / "stdout.txt", err = folder / "stderr.txt";
    const std::string command = "env -u JOURNAL_STREAM -u NOTIFY_SOCKET " + environment + " " + program.string() + " " +
                                args + " >" + out.string() + " 2>" + err.string();
    const int status = std::system(command.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, readFile(out), readFile(err)};
}

// The spheremap binary of this build.
inline BinaryRun runBinary(const std::string& args, const std::filesystem::path& folder, const std::string& environment = "")
{
    return runProgram(SPHEREMAP_BINARY, args, folder, environment);
}

}  // namespace spheremap::testing
