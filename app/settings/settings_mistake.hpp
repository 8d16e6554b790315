// What the settings reader reports for a key it cannot use.
#pragma once

#include <string>

namespace spheremap {

// One mistake in a settings file. `what` is "FILE:LINE: KEY: expected ..., got ..."; the
// key keeps the value it had (its default), and `fallback` says so ("using its default",
// "ignored", "that button is left out").
struct SettingsMistake {
    std::string what;
    std::string fallback;
    int fileLine = 0;  // mistakes are listed in the file's order
    std::string line() const { return what + "; " + fallback; }
};

}  // namespace spheremap
