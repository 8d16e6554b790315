#include "displays.hpp"

#include <stdexcept>

namespace spheremap {

std::vector<std::string> availableDisplays()
{
    std::vector<std::string> names{"surfaceless"};
#ifdef SPHEREMAP_HAVE_OSMESA
    names.push_back("osmesa");
#endif
    return names;
}

std::unique_ptr<Display> openDisplay(const std::string& backend, glm::ivec2 size)
{
    if (size.x <= 0 || size.y <= 0)
        throw std::runtime_error("display size " + std::to_string(size.x) + "x" +
                                 std::to_string(size.y) + " is empty (give a width and height > 0)");
    if (backend == "surfaceless" || backend == "auto") return openSurfacelessDisplay(size);
    if (backend == "osmesa") {
#ifdef SPHEREMAP_HAVE_OSMESA
        return openOsmesaDisplay(size);
#else
        throw std::runtime_error("display 'osmesa' is not in this build (install libosmesa6-dev and "
                                 "rebuild, or use --display surfaceless)");
#endif
    }
    std::string known;
    for (const auto& name : availableDisplays()) known += " " + name;
    throw std::runtime_error("unknown display '" + backend + "' (choose auto or one of:" + known + ")");
}

}  // namespace spheremap
