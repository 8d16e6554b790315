// How problems are reported: bad input throws InputError; things that fall back to a
// built-in say so through a Warn.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

namespace spheremap {

// Bad user input (file, mesh, config, flag, device). what() is one line that names the
// thing and says what to do; callers log it and fall back to something built in.
struct InputError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// One line for the log: "what happened; what we do instead".
using Warn = std::function<void(const std::string& line)>;

}  // namespace spheremap
