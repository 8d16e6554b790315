// Optional headless display: Mesa's OSMesa (gone from Mesa 25.1, so only built where
// found). It makes desktop GL compatibility contexts, which run our GLSL ES 1.00 shaders
// as they are; the app still renders into its own framebuffer object, so images match
// the surfaceless display's bit for bit (docs/platform-notes.md, Headless Mesa). libOSMesa is opened only when
// this display is chosen: linked, it would load LLVM into every start (~60 ms, ~50 MB).
#include <stdexcept>
#include <string>
#include <vector>

#include <GL/osmesa.h>
#include <dlfcn.h>

#include "displays.hpp"

namespace spheremap {

namespace {

// The four entry points we use, from the library opened at run time.
struct Osmesa {
    void* library = dlopen("libOSMesa.so.8", RTLD_NOW | RTLD_LOCAL);
    decltype(&OSMesaCreateContextAttribs) createContext = symbol<decltype(createContext)>("OSMesaCreateContextAttribs");
    decltype(&OSMesaMakeCurrent) makeCurrent = symbol<decltype(makeCurrent)>("OSMesaMakeCurrent");
    decltype(&OSMesaDestroyContext) destroyContext = symbol<decltype(destroyContext)>("OSMesaDestroyContext");
    decltype(&OSMesaGetProcAddress) getProcAddress = symbol<decltype(getProcAddress)>("OSMesaGetProcAddress");

    template <typename F>
    F symbol(const char* name) const
    {
        return library ? reinterpret_cast<F>(dlsym(library, name)) : nullptr;
    }
    bool ok() const { return createContext && makeCurrent && destroyContext && getProcAddress; }
};

class OsmesaDisplay final : public Display {
public:
    explicit OsmesaDisplay(glm::ivec2 size) : size_(size), buffer_(std::size_t(size.x) * size.y * 4)
    {
        if (!osmesa_.ok())
            throw std::runtime_error("display 'osmesa': cannot open libOSMesa.so.8 (apt-get install libosmesa6; "
                                     "Mesa 25.1 and later have no OSMesa: use --display surfaceless)");
        const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 16,
                                  OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
        context_ = osmesa_.createContext(attributes, nullptr);
        if (!context_) throw std::runtime_error("OSMesaCreateContextAttribs failed (is libOSMesa working?)");
        // OSMesa needs a buffer to be current; we never draw into it.
        if (!osmesa_.makeCurrent(context_, buffer_.data(), 0x1401 /* GL_UNSIGNED_BYTE */, size.x, size.y))
            throw std::runtime_error("OSMesaMakeCurrent failed");
        getProcAddress_ = osmesa_.getProcAddress;
        finish_ = reinterpret_cast<void (*)()>(getProcAddress_("glFinish"));
        if (!finish_) throw std::runtime_error("OSMesa has no glFinish");
    }
    // The library stays open: GL function pointers taken from it may outlive us.
    ~OsmesaDisplay() override { osmesa_.destroyContext(context_); }

    std::string name() const override { return "osmesa"; }
    glm::ivec2 size() const override { return size_; }
    GetProcAddress procAddress() const override
    {
        // A captureless lambda cannot reach the member, and the table wants a plain
        // function pointer; OSMesaGetProcAddress has the same shape bar the return type.
        return reinterpret_cast<GetProcAddress>(getProcAddress_);
    }
    bool offscreen() const override { return true; }
    void present() override { finish_(); }  // back-pressure, as on the surfaceless display

private:
    void (*finish_)() = nullptr;
    Osmesa osmesa_;
    glm::ivec2 size_;
    std::vector<unsigned char> buffer_;
    OSMesaContext context_ = nullptr;
    decltype(&OSMesaGetProcAddress) getProcAddress_ = nullptr;
};

}  // namespace

std::unique_ptr<Display> openOsmesaDisplay(glm::ivec2 size) { return std::make_unique<OsmesaDisplay>(size); }

}  // namespace spheremap
