// Fuzz target for the settings file reader: the input is the TOML text. Only InputError
// may come out.
#include <cstddef>
#include <cstdint>
#include <string>

#include "errors.hpp"
#include "settings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    spheremap::Settings settings;
    try {
        spheremap::loadSettingsText(std::string(reinterpret_cast<const char*>(data), size),
                                    "/nonexistent/spheremap.toml", settings);
    } catch (const spheremap::InputError&) {
    }
    return 0;
}
