// The EGL context helper (platform/egl_context) against a fake EGL: each acquisition
// step fails in turn, and whatever was acquired before it is released (counted here;
// the fakes allocate, so LeakSanitizer sees a miss too: ./dev.sh sanitize). The message
// names the step and EGL's error code.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include "egl_context.hpp"

using namespace spheremap;

namespace {

// The fake's state: plain function pointers cannot capture, so one instance per test.
struct FakeEgl {
    std::string failing;           // the step that fails ("" = none)
    std::set<void*> displays, contexts, surfaces;  // live handles, each a heap allocation
    EGLint visual = 0x34325258;    // the native visual its configs report (XRGB8888)
    std::map<void*, void*> current;  // display -> context
};
FakeEgl* fake = nullptr;

void* acquire(std::set<void*>& live)
{
    void* handle = new int(0);
    live.insert(handle);
    return handle;
}
void release(std::set<void*>& live, void* handle)
{
    if (live.erase(handle)) delete static_cast<int*>(handle);
}
bool fails(const char* step) { return fake->failing == step; }

EglCalls fakeCalls()
{
    EglCalls c;
    c.getPlatformDisplay = [](EGLenum, void*, const EGLint*) -> EGLDisplay {
        return fails("getPlatformDisplay") ? EGL_NO_DISPLAY : EGLDisplay(reinterpret_cast<void*>(0x1));
    };
    c.initialize = [](EGLDisplay, EGLint*, EGLint*) -> EGLBoolean {
        if (fails("initialize")) return EGL_FALSE;
        fake->displays.insert(nullptr);  // initialised: the marker stands for the display
        return EGL_TRUE;
    };
    c.terminate = [](EGLDisplay) -> EGLBoolean {
        fake->displays.erase(nullptr);
        return EGL_TRUE;
    };
    c.bindApi = [](EGLenum) -> EGLBoolean { return fails("bindApi") ? EGL_FALSE : EGL_TRUE; };
    c.chooseConfig = [](EGLDisplay, const EGLint*, EGLConfig* configs, EGLint size, EGLint* count) -> EGLBoolean {
        if (fails("chooseConfig")) return EGL_FALSE;
        *count = size > 0 ? 1 : 0;
        configs[0] = reinterpret_cast<EGLConfig>(0x2);
        return EGL_TRUE;
    };
    c.getConfigAttrib = [](EGLDisplay, EGLConfig, EGLint, EGLint* value) -> EGLBoolean {
        *value = fails("visual") ? 0 : fake->visual;
        return EGL_TRUE;
    };
    c.createContext = [](EGLDisplay, EGLConfig, EGLContext, const EGLint*) -> EGLContext {
        return fails("createContext") ? EGL_NO_CONTEXT : acquire(fake->contexts);
    };
    c.destroyContext = [](EGLDisplay, EGLContext context) -> EGLBoolean {
        release(fake->contexts, context);
        return EGL_TRUE;
    };
    c.makeCurrent = [](EGLDisplay display, EGLSurface, EGLSurface, EGLContext context) -> EGLBoolean {
        if (context != EGL_NO_CONTEXT && fails("makeCurrent")) return EGL_FALSE;
        fake->current[display] = context;
        return EGL_TRUE;
    };
    c.createWindowSurface = [](EGLDisplay, EGLConfig, EGLNativeWindowType, const EGLint*) -> EGLSurface {
        return fails("createWindowSurface") ? EGL_NO_SURFACE : acquire(fake->surfaces);
    };
    c.destroySurface = [](EGLDisplay, EGLSurface surface) -> EGLBoolean {
        release(fake->surfaces, surface);
        return EGL_TRUE;
    };
    c.swapBuffers = [](EGLDisplay, EGLSurface) -> EGLBoolean { return EGL_TRUE; };
    c.getError = []() -> EGLint { return 0x3001; };  // EGL_NOT_INITIALIZED
    return c;
}

class EglContextTest : public ::testing::Test {
protected:
    void SetUp() override { fake = &state; }
    void TearDown() override
    {
        for (void* handle : state.contexts) delete static_cast<int*>(handle);
        for (void* handle : state.surfaces) delete static_cast<int*>(handle);
        fake = nullptr;
    }
    void expectNothingHeld() const
    {
        EXPECT_TRUE(state.displays.empty()) << "the display was not terminated";
        EXPECT_TRUE(state.contexts.empty()) << "a context was not destroyed";
        EXPECT_TRUE(state.surfaces.empty()) << "a surface was not destroyed";
    }
    FakeEgl state;
    const EglConfigRequest window{true, 0x34325258, 4};
};

}  // namespace

TEST_F(EglContextTest, AllStepsWorkAndEverythingGoesAtTheEnd)
{
    {
        EglContext context(fakeCalls(), EGL_PLATFORM_GBM_KHR, nullptr, window, "GBM");
        EXPECT_EQ(state.displays.size(), 1u);
        EXPECT_EQ(state.contexts.size(), 1u);
        EXPECT_EQ(context.samples(), 4);
        EXPECT_EQ(state.current[context.display()], context.context());  // current, without a surface
        EglWindowSurface surface(context, EGLNativeWindowType(0));
        EXPECT_EQ(state.surfaces.size(), 1u);
    }
    expectNothingHeld();
}

TEST_F(EglContextTest, EachFailingStepReleasesWhatCameBeforeAndSaysWhichStep)
{
    const std::map<std::string, std::string> expected = {
        {"getPlatformDisplay", "eglGetPlatformDisplayEXT on GBM failed (EGL error 0x3001)"},
        {"initialize", "eglInitialize on GBM failed (EGL error 0x3001)"},
        {"bindApi", "eglBindAPI (OpenGL ES) failed (EGL error 0x3001)"},
        {"chooseConfig", "eglChooseConfig failed (EGL error 0x3001)"},
        {"visual", "no EGL config on GBM for XRGB8888 with GLES 2"},
        {"createContext", "eglCreateContext (GLES 2) failed (EGL error 0x3001)"},
        {"makeCurrent", "eglMakeCurrent without a surface failed (EGL error 0x3001)"},
    };
    for (const auto& [step, message] : expected) {
        SCOPED_TRACE(step);
        state.failing = step;
        try {
            EglContext context(fakeCalls(), EGL_PLATFORM_GBM_KHR, nullptr, window, "GBM");
            ADD_FAILURE() << "no exception";
        } catch (const std::runtime_error& e) {
            EXPECT_EQ(std::string(e.what()), message);
        }
        expectNothingHeld();
    }
}

TEST_F(EglContextTest, AFailingWindowSurfaceLeavesTheContextWhole)
{
    {
        EglContext context(fakeCalls(), EGL_PLATFORM_GBM_KHR, nullptr, window, "GBM");
        state.failing = "createWindowSurface";
        EXPECT_THROW(EglWindowSurface(context, EGLNativeWindowType(0)), std::runtime_error);
        EXPECT_EQ(state.contexts.size(), 1u);
        EXPECT_TRUE(state.surfaces.empty());
    }
    expectNothingHeld();
}

TEST_F(EglContextTest, NoPlatformDisplayEntryPointIsOneLineNotACrash)
{
    EglCalls calls = fakeCalls();
    calls.getPlatformDisplay = nullptr;
    try {
        EglContext context(calls, EGL_PLATFORM_SURFACELESS_MESA, nullptr, {}, "the surfaceless platform");
        ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("eglGetPlatformDisplayEXT"), std::string::npos) << e.what();
    }
    expectNothingHeld();
}

TEST_F(EglContextTest, WithoutAWindowNoConfigIsChosen)
{
    state.failing = "chooseConfig";  // must not be called
    EglContext context(fakeCalls(), EGL_PLATFORM_SURFACELESS_MESA, nullptr, {}, "the surfaceless platform");
    EXPECT_EQ(context.config(), EGL_NO_CONFIG_KHR);
    EXPECT_EQ(context.samples(), 0);
}
