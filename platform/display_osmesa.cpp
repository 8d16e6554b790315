// Optional headless display: Mesa's OSMesa (gone from Mesa 25.1, so only built where
// found). It makes desktop GL compatibility contexts, which run our GLSL ES 1.00 shaders
// as they are; the app still renders into its own framebuffer object, so images match
// the surfaceless display's bit for bit (FACTS.md §3).
#include <stdexcept>
#include <vector>

#include <GL/osmesa.h>

#include "displays.hpp"

namespace spheremap {

namespace {

class OsmesaDisplay final : public Display {
public:
    explicit OsmesaDisplay(glm::ivec2 size) : size_(size), buffer_(std::size_t(size.x) * size.y * 4)
    {
        const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 16,
                                  OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
        context_ = OSMesaCreateContextAttribs(attributes, nullptr);
        if (!context_) throw std::runtime_error("OSMesaCreateContextAttribs failed (is libOSMesa working?)");
        // OSMesa needs a buffer to be current; we never draw into it.
        if (!OSMesaMakeCurrent(context_, buffer_.data(), 0x1401 /* GL_UNSIGNED_BYTE */, size.x, size.y))
            throw std::runtime_error("OSMesaMakeCurrent failed");
    }
    ~OsmesaDisplay() override { OSMesaDestroyContext(context_); }

    std::string name() const override { return "osmesa"; }
    glm::ivec2 size() const override { return size_; }
    GetProcAddress procAddress() const override
    {
        return [](const char* name) { return reinterpret_cast<void*>(OSMesaGetProcAddress(name)); };
    }
    bool offscreen() const override { return true; }

private:
    glm::ivec2 size_;
    std::vector<unsigned char> buffer_;
    OSMesaContext context_ = nullptr;
};

}  // namespace

std::unique_ptr<Display> openOsmesaDisplay(glm::ivec2 size) { return std::make_unique<OsmesaDisplay>(size); }

}  // namespace spheremap
