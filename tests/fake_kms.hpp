// A fake DRM card, GBM, EGL and virtual console for the KMS display (platform/display_kms.cpp
// and the kms_*, egl_context and console parts it is made of). The test binary is linked
// with -Wl,--wrap=SYMBOL for each libdrm, GBM, EGL and libc entry point those files call
// (tests/CMakeLists.txt lists them), so the production code runs unchanged against this.
//
// Every acquisition call is a named step; while `injecting`, the calls of each step are
// counted and the chosen occurrence of one step fails (as the real call fails: a null
// handle, -1 with errno, EGL_FALSE with an EGL error). The fake also checks that it is
// used as the real thing must be (a buffer locked only after a swap, a framebuffer that
// exists, a surface not destroyed while current...) and records those misuses, the
// acquisitions and releases in order, and what the console was told.
//
// Handles are heap allocations held in `live` and freed by their release call: one the
// code never releases is listed there, and is a leak LeakSanitizer reports once the fake
// is gone (./dev.sh sanitize).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <linux/kd.h>

namespace spheremap::fake {

// The card: /dev/dri/card0 ("fakedrm"), connector HDMI-A-1 (40, connected, 1920x1080@60
// preferred and 1280x720@60) on encoder 41, CRTC 42 showing fbcon's framebuffer 7, an
// overlay plane 44 and the primary plane 43.
constexpr std::uint32_t kConnector = 40, kEncoder = 41, kCrtc = 42, kPrimaryPlane = 43, kOverlayPlane = 44;
constexpr std::uint32_t kConsoleFramebuffer = 7;

struct Kms {
    Kms();   // becomes the fake the wrapped calls use
    ~Kms();  // leaves whatever is still in `live` allocated: LeakSanitizer reports it

    // --- What the fake is ---
    bool atomic = true;          // the driver takes DRM_CLIENT_CAP_ATOMIC
    bool virtualConsole = true;  // stdin is a VT (else it is no terminal, and there is no /dev/tty)
    bool planeScales = false;    // the primary plane takes SRC_* != CRTC_* (else EINVAL, as bochs and virtio-gpu)
    // Another program is DRM master: a descriptor opened meanwhile is not master (modesets
    // fail with EACCES, drmSetMaster with EBUSY), and stays so after it lets go, as in the
    // kernel. It lets go once the card has been opened `heldForOpens` times (0: never).
    bool heldByAnother = false;
    int heldForOpens = 0;
    // A child spawned while a card descriptor was open (a worker's posix_spawn, before its
    // exec) holds a copy of it: closing ours leaves the card mastered by that copy, as if
    // another program held it, for good here.
    bool childKeepsClosedMaster = false;
    bool plugged = true;         // something is plugged into HDMI-A-1 (else it reads disconnected)

    // --- Failure injection ---
    bool injecting = true;  // off for the teardown: releases are never made to fail
    std::string failStep;   // the step to fail ("" = none) ...
    int failOccurrence = 1;  // ... on its n-th call
    bool injected = false;  // the failure happened
    std::map<std::string, int> calls;  // step -> calls while injecting
    std::vector<std::string> steps;    // the steps, in the order first called

    // --- What was done ---
    std::vector<std::string> events;      // acquisitions and releases, in order
    std::vector<std::string> violations;  // misuses of the API
    std::map<const void*, std::string> live;  // handles held by the code
    std::map<int, std::string> fds;           // fake file descriptors open (real ones, of /dev/null)
    std::set<int> masters;                    // the card descriptors that are DRM master
    int cardOpens = 0;
    std::map<std::uint32_t, std::uint32_t> framebuffers;  // fb -> bo handle
    std::vector<std::uint32_t> blobs;
    std::vector<std::uint32_t> dumbBuffers;  // GEM handles of the dumb buffers held
    struct PlaneSizes {
        std::uint32_t sourceWidth = 0, sourceHeight = 0, crtcWidth = 0, crtcHeight = 0;
    };
    PlaneSizes primaryShown;  // the primary plane's source and CRTC sizes, as last committed (not TEST_ONLY)
    int testCommits = 0;      // TEST_ONLY commits asked for
    std::uint32_t surfaceWidth = 0, surfaceHeight = 0;  // the last GBM surface's size
    int eglInitialized = 0;  // eglInitialize minus eglTerminate
    char eglDisplay = 0;     // its address is the one EGLDisplay
    void* currentContext = nullptr;
    void* currentSurface = nullptr;
    int eglError = 0x3000;  // EGL_SUCCESS
    std::uint32_t nextHandle = 1;  // GEM handles of the buffers

    // The screen: the framebuffer the CRTC scans out, and a flip waiting for vblank.
    std::uint32_t screen = kConsoleFramebuffer;
    bool modeset = false;  // our mode is set (a flip needs one)
    struct Flip {
        std::uint32_t fb;
        void* data;
    };
    std::optional<Flip> pendingFlip;
    std::vector<void*> unreadFlips;  // completed by a blocking modeset, event not yet read
    unsigned vblanks = 0;

    // The console: its modes and the ioctls that set them, in order.
    int ttyMode = KD_TEXT;
    int ttyKeyboard = K_UNICODE;
    std::vector<std::string> ttyCalls;

    // --- Used by the wrappers ---
    static Kms& active();  // aborts when no fake is installed (a wrapped call outside a test)
    static Kms* installed();
    // True when this call of `step` is the one to fail.
    bool fails(const std::string& step);
    void event(const std::string& what) { events.push_back(what); }
    void misuse(const std::string& what) { violations.push_back(what); }
    template <typename T>
    T* acquire(const std::string& kind)
    {
        T* object = new T{};
        live[object] = kind;
        return object;
    }
    template <typename T>
    bool release(T* object, const std::string& kind)
    {
        if (!object) return false;
        const auto found = live.find(object);
        if (found == live.end() || found->second != kind) {
            misuse(kind + " released that was not held");
            return false;
        }
        live.erase(found);
        delete object;
        return true;
    }
    int openFd(const std::string& what);  // a real descriptor, recorded as `what`
    bool isCard(int fd) const;
};

// Where an index of `events` is, or -1.
int indexOf(const std::vector<std::string>& events, const std::string& event, int from = 0);

}  // namespace spheremap::fake
