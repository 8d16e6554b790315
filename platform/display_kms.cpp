// The kiosk display: fullscreen on DRM/KMS through GBM and EGL, no X or Wayland.
// Frames are page flips on vsync, driven by the DRM fd in the main loop; framebuffers
// are cached per GBM buffer; the previous CRTC and the console come back on exit; a
// pulled cable is waited out (udev hotplug events, or a re-probe timer without udev).
#include <algorithm>
#include <chrono>
#include <cstring>
#include <iostream>
#include <map>
#include <stdexcept>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <fcntl.h>
#include <gbm.h>
#include <libudev.h>
#include <unistd.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include "console.hpp"
#include "displays.hpp"
#include "egl_error.hpp"
#include "kms_card_wait.hpp"
#include "kms_device.hpp"
#include "kms_hotplug.hpp"
#include "kms_modeset.hpp"
#include "kms_pacing.hpp"
#include "service_notify.hpp"
#include "waiting_timer.hpp"

namespace spheremap {

namespace {

void say(const std::string& line) { std::cout << "spheremap: " << line << std::endl; }

class KmsDisplay final : public Display {
public:
    KmsDisplay(const KmsSettings& settings, const Warn& note);
    ~KmsDisplay() override;

    std::string name() const override { return "kms"; }
    glm::ivec2 size() const override { return surfaceSize_; }
    GetProcAddress procAddress() const override
    {
        return [](const char* n) { return reinterpret_cast<void*>(eglGetProcAddress(n)); };
    }
    bool offscreen() const override { return false; }
    void present() override;
    bool readyForFrame() const override { return connected_ && !pending_ && surface_; }
    std::vector<int> pollFds() const override
    {
        std::vector<int> fds{fd_};
        if (monitor_) fds.push_back(udev_monitor_get_fd(monitor_));
        return fds;
    }
    void handleReadable(int fd) override;
    // Only while waiting for a display: its timer re-probes (without udev) and feeds the
    // watchdog. While showing, completed flips alone feed it (onFlip).
    Deadline nextDeadline() const override { return waiting_ ? waiting_->next() : std::nullopt; }
    void handleDeadline() override
    {
        if (waiting_ && waiting_->tick(std::chrono::steady_clock::now())) reprobe();
    }
    std::string stats() const override { return pacing_.describe(); }

private:
    static void onFlip(int fd, unsigned sequence, unsigned seconds, unsigned microseconds, void* data);
    std::uint32_t framebufferFor(gbm_bo* bo);
    void useMode(const drmModeModeInfo& mode);
    void reprobe();
    void releaseBuffers();

    Console console_;  // first member: the console comes back last, after the CRTC
    KmsSettings settings_;
    Warn note_;
    std::string path_;
    int fd_ = -1;
    std::uint32_t connectorId_ = 0, crtcId_ = 0;
    std::string connectorName_;
    drmModeCrtcPtr savedCrtc_ = nullptr;
    std::unique_ptr<Modesetter> modesetter_;
    gbm_device* gbm_ = nullptr;
    gbm_surface* gbmSurface_ = nullptr;
    EGLDisplay egl_ = EGL_NO_DISPLAY;
    EGLConfig config_ = nullptr;
    EGLContext context_ = EGL_NO_CONTEXT;
    EGLSurface surface_ = EGL_NO_SURFACE;
    drmModeModeInfo mode_{};
    glm::ivec2 surfaceSize_{1, 1};
    bool connected_ = false;
    bool needsModeset_ = true;
    gbm_bo* shown_ = nullptr;    // on screen now
    gbm_bo* pending_ = nullptr;  // flip queued
    bool firstShown_ = false;
    udev* udev_ = nullptr;
    udev_monitor* monitor_ = nullptr;
    FramePacing pacing_;
    ServiceNotifier notifier_;
    std::optional<WaitingTimer> waiting_;  // runs while there is nothing to show on
};

KmsDisplay::KmsDisplay(const KmsSettings& settings, const Warn& note) : settings_(settings), note_(note)
{
    std::vector<std::string> problems;
    std::vector<CardResources> cards = readAllCards(problems);
    std::vector<KmsCard> plain;
    for (const auto& c : cards) plain.push_back(c.card);
    // A card or connector named in the settings that is not there is reported, and the
    // first one that works is used: a kiosk with a typo still shows its picture.
    KmsChoice choice;
    try {
        choice = chooseOutput(plain, {settings.card, settings.connector, settings.mode});
    } catch (const InputError& e) {
        note(std::string(e.what()) + "; using the first connected output");
        choice = chooseOutput(plain, {{}, {}, settings.mode});
    }
    if (choice.card < 0) {
        std::string found;
        for (const auto& c : plain) found += (found.empty() ? "" : ", ") + c.path + " (" + c.driver + ", no connectors)";
        for (const auto& p : problems) found += (found.empty() ? "" : ", ") + p;
        throw NoKmsDisplay("no DRM card with connectors (found: " + (found.empty() ? "no /dev/dri/card*" : found) + ")");
    }
    const CardResources& card = cards[std::size_t(choice.card)];
    const KmsConnector& connector = card.card.connectors[std::size_t(choice.connector)];
    path_ = card.card.path;
    connectorId_ = connector.id;
    connectorName_ = connector.name;
    if (!choice.notes.empty()) note_(choice.notes);

    fd_ = open(path_.c_str(), O_RDWR | O_CLOEXEC);
    if (fd_ < 0) throw std::runtime_error(path_ + ": " + std::strerror(errno));
    crtcId_ = findCrtc(fd_, connectorId_);
    if (!crtcId_) throw std::runtime_error(path_ + ": no CRTC can drive " + connectorName_);
    savedCrtc_ = drmModeGetCrtc(fd_, crtcId_);

    std::string whyNot;
    modesetter_ = makeAtomicModesetter(fd_, crtcId_, connectorId_, whyNot);
    if (!modesetter_) modesetter_ = makeLegacyModesetter(fd_, crtcId_, connectorId_);

    gbm_ = gbm_create_device(fd_);
    if (!gbm_) throw std::runtime_error(path_ + ": gbm_create_device failed");
    auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    egl_ = getPlatformDisplay ? getPlatformDisplay(EGL_PLATFORM_GBM_KHR, gbm_, nullptr) : EGL_NO_DISPLAY;
    if (egl_ == EGL_NO_DISPLAY || !eglInitialize(egl_, nullptr, nullptr)) throw std::runtime_error(eglErrorText("eglInitialize on GBM"));
    eglBindAPI(EGL_OPENGL_ES_API);

    // A config whose native format is the scanout format; with multisampling if offered.
    int samples = 0;
    for (const int wanted : {settings.samples, 0}) {
        const EGLint attributes[] = {EGL_SURFACE_TYPE, EGL_WINDOW_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_ES2_BIT,
                                     EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_DEPTH_SIZE, 16,
                                     EGL_SAMPLE_BUFFERS, wanted > 0 ? 1 : 0, EGL_SAMPLES, wanted, EGL_NONE};
        EGLConfig configs[64];
        EGLint count = 0;
        eglChooseConfig(egl_, attributes, configs, 64, &count);
        for (EGLint i = 0; i < count && !config_; ++i) {
            EGLint visual = 0;
            eglGetConfigAttrib(egl_, configs[i], EGL_NATIVE_VISUAL_ID, &visual);
            if (visual == GBM_FORMAT_XRGB8888) config_ = configs[i], samples = wanted;
        }
        if (config_ || wanted == 0) break;
    }
    if (!config_) throw std::runtime_error("no EGL config for GBM XRGB8888 with GLES 2");
    const EGLint contextAttributes[] = {EGL_CONTEXT_CLIENT_VERSION, 2, EGL_NONE};
    context_ = eglCreateContext(egl_, config_, EGL_NO_CONTEXT, contextAttributes);
    if (context_ == EGL_NO_CONTEXT) throw std::runtime_error(eglErrorText("eglCreateContext (GLES 2)"));
    // Current with no surface until there is a mode: textures can load meanwhile.
    eglMakeCurrent(egl_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_);

    udev_ = udev_new();
    if (udev_ && (monitor_ = udev_monitor_new_from_netlink(udev_, "udev"))) {
        udev_monitor_filter_add_match_subsystem_devtype(monitor_, "drm", nullptr);
        if (udev_monitor_enable_receiving(monitor_) != 0) {
            udev_monitor_unref(monitor_);
            monitor_ = nullptr;
        }
    }
    say("kms: card " + path_ + " (" + card.card.driver + "), connector " + connectorName_ + ", " + modesetter_->name() +
        " modesetting" + (whyNot.empty() ? "" : " (" + whyNot + ")") + ", " +
        (samples ? std::to_string(samples) + "x multisampling" : "no multisampling") + ", " + console_.describe() +
        ", hotplug " + (monitor_ ? "by udev" : "by re-probing every second"));
    waiting_.emplace(notifier_, !monitor_);
    if (choice.waiting) {
        waiting_->start(std::chrono::steady_clock::now());
        say("kms: " + connectorName_ + " has nothing plugged in; waiting for a display");
        notifier_.ready("waiting for a display on " + connectorName_);
    } else {
        connected_ = true;
        useMode(card.modes[std::size_t(choice.connector)][std::size_t(choice.mode)]);
    }
}

KmsDisplay::~KmsDisplay()
{
    if (firstShown_) say("frames: " + pacing_.describe());
    if (savedCrtc_) {  // give the screen back as we found it (fbcon's framebuffer, usually)
        if (savedCrtc_->mode_valid)
            drmModeSetCrtc(fd_, savedCrtc_->crtc_id, savedCrtc_->buffer_id, savedCrtc_->x, savedCrtc_->y, &connectorId_, 1,
                           &savedCrtc_->mode);
        drmModeFreeCrtc(savedCrtc_);
    }
    if (monitor_) udev_monitor_unref(monitor_);
    if (udev_) udev_unref(udev_);
    if (egl_ != EGL_NO_DISPLAY) {
        eglMakeCurrent(egl_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        releaseBuffers();
        if (context_ != EGL_NO_CONTEXT) eglDestroyContext(egl_, context_);
        eglTerminate(egl_);
    }
    if (gbm_) gbm_device_destroy(gbm_);
    if (fd_ >= 0) close(fd_);
}

// Destroys the surface and with it every buffer (their framebuffers go with them).
void KmsDisplay::releaseBuffers()
{
    if (surface_ != EGL_NO_SURFACE) eglDestroySurface(egl_, surface_);
    surface_ = EGL_NO_SURFACE;
    if (gbmSurface_) {
        if (pending_) gbm_surface_release_buffer(gbmSurface_, pending_);
        if (shown_) gbm_surface_release_buffer(gbmSurface_, shown_);
        gbm_surface_destroy(gbmSurface_);
    }
    gbmSurface_ = nullptr;
    shown_ = pending_ = nullptr;
}

void KmsDisplay::useMode(const drmModeModeInfo& mode)
{
    eglMakeCurrent(egl_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_);
    releaseBuffers();
    mode_ = mode;
    gbmSurface_ = gbm_surface_create(gbm_, mode.hdisplay, mode.vdisplay, GBM_FORMAT_XRGB8888,
                                     GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING);
    if (!gbmSurface_) throw std::runtime_error(path_ + ": gbm_surface_create failed");
    surface_ = eglCreateWindowSurface(egl_, config_, reinterpret_cast<EGLNativeWindowType>(gbmSurface_), nullptr);
    if (surface_ == EGL_NO_SURFACE) throw std::runtime_error(eglErrorText("eglCreateWindowSurface on GBM"));
    if (!eglMakeCurrent(egl_, surface_, surface_, context_)) throw std::runtime_error(eglErrorText("eglMakeCurrent"));
    surfaceSize_ = {mode.hdisplay, mode.vdisplay};
    pacing_.setRefresh(mode.vrefresh);
    needsModeset_ = true;
    say(std::string("kms: mode ") + std::to_string(mode.hdisplay) + "x" + std::to_string(mode.vdisplay) + "@" +
        std::to_string(mode.vrefresh) + " on " + connectorName_);
}

std::uint32_t KmsDisplay::framebufferFor(gbm_bo* bo)
{
    // One framebuffer per GBM buffer, made once and kept with it: no AddFB per frame.
    if (void* cached = gbm_bo_get_user_data(bo)) return std::uint32_t(reinterpret_cast<std::uintptr_t>(cached));
    const std::uint32_t handles[4] = {gbm_bo_get_handle(bo).u32}, pitches[4] = {gbm_bo_get_stride(bo)}, offsets[4] = {};
    std::uint32_t fb = 0;
    if (drmModeAddFB2(fd_, gbm_bo_get_width(bo), gbm_bo_get_height(bo), GBM_FORMAT_XRGB8888, handles, pitches, offsets, &fb, 0) != 0)
        throw std::runtime_error(path_ + ": drmModeAddFB2 failed: " + std::strerror(errno));
    gbm_bo_set_user_data(bo, reinterpret_cast<void*>(std::uintptr_t(fb)), [](gbm_bo* b, void* data) {
        drmModeRmFB(gbm_device_get_fd(gbm_bo_get_device(b)), std::uint32_t(reinterpret_cast<std::uintptr_t>(data)));
    });
    return fb;
}

void KmsDisplay::present()
{
    if (!eglSwapBuffers(egl_, surface_)) throw std::runtime_error(eglErrorText("eglSwapBuffers"));
    gbm_bo* bo = gbm_surface_lock_front_buffer(gbmSurface_);
    if (!bo) throw std::runtime_error("gbm_surface_lock_front_buffer failed");
    const std::uint32_t fb = framebufferFor(bo);
    std::string error;
    if (needsModeset_) {
        bool ok = modesetter_->modeset(fb, mode_, error);
        if (!ok && std::string(modesetter_->name()) == "atomic") {
            note_("atomic modesetting failed (" + error + "); using legacy modesetting");
            modesetter_ = makeLegacyModesetter(fd_, crtcId_, connectorId_);
            ok = modesetter_->modeset(fb, mode_, error);
        }
        if (!ok) throw std::runtime_error(path_ + ": modeset on " + connectorName_ + " failed: " + error);
        if (shown_) gbm_surface_release_buffer(gbmSurface_, shown_);
        shown_ = bo;
        needsModeset_ = false;
        pacing_.shown(std::chrono::steady_clock::now());
        notifier_.alive();  // a frame reached the screen: progress
        if (!firstShown_) {
            say("first frame shown");
            notifier_.ready("showing on " + connectorName_);
        }
        firstShown_ = true;
        return;
    }
    if (!modesetter_->flip(fb, this, error)) {
        gbm_surface_release_buffer(gbmSurface_, bo);
        note_(connectorName_ + ": page flip refused (" + error + "); setting the mode again");
        needsModeset_ = true;
        return;
    }
    pending_ = bo;
}

void KmsDisplay::onFlip(int, unsigned, unsigned seconds, unsigned microseconds, void* data)
{
    auto* self = static_cast<KmsDisplay*>(data);
    if (!self->pending_) return;  // the surface was replaced meanwhile
    if (self->shown_) gbm_surface_release_buffer(self->gbmSurface_, self->shown_);
    self->shown_ = self->pending_;
    self->pending_ = nullptr;
    self->pacing_.flipped(double(seconds) + double(microseconds) * 1e-6);
    self->notifier_.alive();  // frames are flipping: we are not hung
}

void KmsDisplay::handleReadable(int fd)
{
    if (fd == fd_) {
        drmEventContext events{};
        events.version = 2;
        events.page_flip_handler = onFlip;
        drmHandleEvent(fd_, &events);
        return;
    }
    if (monitor_ && fd == udev_monitor_get_fd(monitor_))
        if (udev_device* device = udev_monitor_receive_device(monitor_)) {
            const char* hotplug = udev_device_get_property_value(device, "HOTPLUG");
            if (hotplug && std::strcmp(hotplug, "1") == 0) reprobe();
            udev_device_unref(device);
        }
}

void KmsDisplay::reprobe()
{
    const CardResources card = readCard(fd_, path_);
    for (std::size_t i = 0; i < card.card.connectors.size(); ++i) {
        const KmsConnector& connector = card.card.connectors[i];
        if (connector.id != connectorId_) continue;
        const bool now = connector.status != ConnectorStatus::Disconnected && !connector.modes.empty();
        if (now == connected_) return;  // log each transition once
        connected_ = now;
        if (!now) {
            waiting_->start(std::chrono::steady_clock::now());
            say("kms: " + connectorName_ + " disconnected; waiting for a display");
            return;
        }
        std::string note;
        const int mode = chooseMode(connector, settings_.mode, note);
        if (!note.empty()) note_(note);
        say("kms: " + connectorName_ + " connected");
        waiting_->stop();
        useMode(card.modes[i][std::size_t(mode)]);  // sets the mode again, rotation is in rendering
        return;
    }
}

}  // namespace

std::unique_ptr<Display> openKmsDisplay(const KmsSettings& settings, const Warn& note, bool waitForCard)
{
    if (waitForCard) {
        DrmHotplug hotplug;
        ServiceNotifier notifier;
        const CardProbe probe = [](std::vector<std::string>& problems) {
            std::vector<KmsCard> cards;
            for (auto& card : readAllCards(problems)) cards.push_back(std::move(card.card));
            return cards;
        };
        spheremap::waitForCard(probe, {hotplug.fd(), [&] { hotplug.receive(); }}, notifier, say);
    }
    return std::make_unique<KmsDisplay>(settings, note);
}

}  // namespace spheremap
