// Fuzz target for --script: the input's lines are the entries (each may hold several,
// comma separated). Only InputError may come out.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "errors.hpp"
#include "script.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    std::vector<std::string> entries(1);
    for (std::size_t i = 0; i < size; ++i) {
        if (data[i] == '\n') entries.emplace_back();
        else entries.back() += char(data[i]);
    }
    try {
        for (double fps : {60.0, 1e-300, 1e300}) spheremap::parseScript(entries, fps);
    } catch (const spheremap::InputError&) {
    }
    return 0;
}
