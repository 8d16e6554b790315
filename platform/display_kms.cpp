// The kiosk display: fullscreen on DRM/KMS through GBM and EGL, no X or Wayland. A
// composition: the output (card, connector, CRTC, modesetting), a GBM device with an EGL
// context on it, a window (scanout buffers) per mode, hotplug events. Frames are page
// flips on vsync, driven by the DRM fd in the main loop; the previous CRTC and the
// console come back on exit; a pulled cable is waited out (udev hotplug events, or a
// re-probe timer without udev). Every handle is owned, so a throw half-way leaks nothing.
#include <algorithm>
#include <chrono>
#include <optional>
#include <stdexcept>

#include <xf86drm.h>

#include "console.hpp"
#include "displays.hpp"
#include "egl_context.hpp"
#include "kms_card_wait.hpp"
#include "kms_holders.hpp"
#include "kms_hotplug.hpp"
#include "kms_output.hpp"
#include "kms_pacing.hpp"
#include "kms_power.hpp"
#include "kms_window.hpp"
#include "log.hpp"
#include "render_scale.hpp"
#include "service_notify.hpp"
#include "waiting_timer.hpp"

namespace spheremap {

namespace {

void say(const std::string& line) { logInfo(line); }

// The card's descriptor, if it is ours: the process that opens a card while nobody is its
// master becomes master. One that did not cannot become master later without
// CAP_SYS_ADMIN, so a held card is thrown out at once (openKmsDisplay opens it anew).
int ourCard(const KmsOutput& output)
{
    if (!drmIsMaster(output.fd())) throw CardHeld(output.path(), describeHolders(output.path()));
    return output.fd();
}

GbmDevice openGbm(int fd, const std::string& path)
{
    GbmDevice gbm(gbm_create_device(fd));
    if (!gbm) throw std::runtime_error(path + ": gbm_create_device failed");
    return gbm;
}

class KmsDisplay final : public Display {
public:
    KmsDisplay(const KmsSettings& settings, const Warn& note, CardsRead cards);
    ~KmsDisplay() override
    {
        if (firstShown_) say("frames: " + pacing_.describe());
    }

    std::string name() const override { return "kms"; }
    glm::ivec2 size() const override { return surfaceSize_; }
    GetProcAddress procAddress() const override
    {
        return [](const char* n) { return reinterpret_cast<void*>(eglGetProcAddress(n)); };
    }
    bool offscreen() const override { return false; }
    void present() override;
    bool readyForFrame() const override { return connected_ && window_ && !window_->pending(); }
    // Flips and hotplug events as they come. While waiting for a display, its timer
    // re-probes (without udev) and feeds the watchdog. While showing, completed flips feed
    // it (onFlip), and so does the idle timer, but only with no flip outstanding: a still
    // picture or a dark screen draws nothing and is not hung; a flip that never completes
    // still starves the watchdog.
    void attach(Reactor& reactor) override
    {
        reactor.watchReadable([this] { return output_.fd(); }, [this](int) { handleFlips(); });
        reactor.watchReadable([this] { return hotplug_.active() ? hotplug_.fd() : -1; }, [this](int) { handleHotplug(); });
        reactor.timer([this]() -> Reactor::Deadline { return waiting_.running() ? waiting_.next() : idle_.next(); },
                      [this] { handleTimer(); });
    }
    std::string stats() const override { return pacing_.describe(); }
    void onShown(std::function<void(double)> shown) override { shown_ = std::move(shown); }
    bool renderScaleApplied() const override { return planeScales_; }
    double refreshHz() const override { return double(mode_.vrefresh); }
    void setPowered(bool on) override;
    bool powered() const override { return powered_; }
    bool needsFrame() const override { return powered_ && connected_ && window_ && needsModeset_; }
    Status status() const override
    {
        return {output_.connectorName(),
                std::to_string(mode_.hdisplay) + "x" + std::to_string(mode_.vdisplay) + "@" + std::to_string(mode_.vrefresh),
                connected_, pacing_.late()};
    }

private:
    static void onFlip(int fd, unsigned sequence, unsigned seconds, unsigned microseconds, void* data);
    void useMode(const drmModeModeInfo& mode);
    glm::ivec2 bufferSize(const drmModeModeInfo& mode);
    void handleFlips();
    void handleHotplug();
    void handleTimer();
    void reprobe();
    void blank();

    Console console_;  // first member: the console comes back last, after the CRTC
    KmsSettings settings_;
    Warn note_;
    KmsOutput output_;
    GbmDevice gbm_;
    EglContext egl_;
    std::optional<GbmWindow> window_;  // for the current mode
    SavedCrtc savedCrtc_;              // after the window: the screen goes back before its buffers
    DrmHotplug hotplug_;
    ServiceNotifier notifier_;
    WaitingTimer waiting_;  // runs while there is nothing to show on
    WaitingTimer idle_;     // feeds the watchdog while showing with no flip outstanding
    FramePacing pacing_;
    std::function<void(double)> shown_;  // the loop's, told each frame that reaches the screen
    drmModeModeInfo mode_{};
    glm::ivec2 surfaceSize_{1, 1};
    bool connected_ = false;
    bool needsModeset_ = true;
    bool firstShown_ = false;
    bool planeScales_ = false;  // the buffers are the render scale's size; the plane scales them
    bool powered_ = true;   // what the loop asked for (setPowered)
    bool blanked_ = false;  // the output is off (DPMS)
};

KmsDisplay::KmsDisplay(const KmsSettings& settings, const Warn& note, CardsRead cards)
    : settings_(settings), note_(note), output_(settings, note, std::move(cards)), gbm_(openGbm(ourCard(output_), output_.path())),
      egl_(EglCalls::real(), EGL_PLATFORM_GBM_KHR, gbm_.get(), {true, GBM_FORMAT_XRGB8888, settings.samples}, "GBM"),
      savedCrtc_(output_.fd(), output_.crtcId(), output_.connectorId()), waiting_(notifier_, !hotplug_.active()), idle_(notifier_, false)
{
    idle_.start(std::chrono::steady_clock::now());
    const std::string& connector = output_.connectorName();
    const std::string& whyNot = output_.whyNotAtomic();
    say("kms: card " + output_.path() + " (" + output_.driver() + "), connector " + connector + ", " +
        output_.modesetter().name() + " modesetting" + (whyNot.empty() ? "" : " (" + whyNot + ")") + ", " +
        (egl_.samples() ? std::to_string(egl_.samples()) + "x multisampling" : "no multisampling") + ", " +
        console_.describe() + ", " + hotplug_.describe());
    if (!output_.initialMode()) {
        waiting_.start(std::chrono::steady_clock::now());
        logWarning("kms: " + connector + " has nothing plugged in; waiting for a display");
    } else {
        connected_ = true;
        useMode(*output_.initialMode());
    }
}

// The render scale: where the primary plane scales, the buffers are the scaled size and
// cost nothing more to show; elsewhere they are the mode's size and the app upscales
// with a GL pass (auto always does: it changes the size as it goes).
glm::ivec2 KmsDisplay::bufferSize(const drmModeModeInfo& mode)
{
    const glm::ivec2 full{mode.hdisplay, mode.vdisplay};
    const RenderScale& scale = settings_.renderScale;
    planeScales_ = false;
    output_.modesetter().setSourceSize(0, 0);
    const glm::ivec2 wanted = scale.automatic ? full : renderSizeFor(full, scale, scale.factor);
    if (scale.automatic) say("kms: render scale auto: a GL pass upscales what the frame times allow");
    if (wanted == full) return full;
    const std::string sizes = std::to_string(wanted.x) + "x" + std::to_string(wanted.y) + " to " +
                              std::to_string(full.x) + "x" + std::to_string(full.y);
    std::string why;
    if (!output_.modesetter().canScale(std::uint32_t(wanted.x), std::uint32_t(wanted.y), mode, why)) {
        say("kms: render scale " + sizes + " by a GL pass: " + why);
        return full;
    }
    say("kms: render scale " + sizes + " by the display plane (atomic SRC != CRTC, checked with TEST_ONLY)");
    output_.modesetter().setSourceSize(std::uint32_t(wanted.x), std::uint32_t(wanted.y));
    planeScales_ = true;
    return wanted;
}

void KmsDisplay::useMode(const drmModeModeInfo& mode)
{
    window_.reset();  // the old buffers and their framebuffers first
    mode_ = mode;
    const glm::ivec2 buffers = bufferSize(mode);
    window_.emplace(gbm_.get(), egl_, std::uint32_t(buffers.x), std::uint32_t(buffers.y));
    surfaceSize_ = buffers;
    pacing_.setRefresh(int(mode.vrefresh));
    needsModeset_ = true;
    say(std::string("kms: mode ") + std::to_string(mode.hdisplay) + "x" + std::to_string(mode.vdisplay) + "@" +
        std::to_string(mode.vrefresh) + " on " + output_.connectorName());
}

void KmsDisplay::present()
{
    gbm_bo* bo = window_->swap();
    std::uint32_t fb = 0;
    try {
        fb = GbmWindow::framebufferFor(output_.fd(), bo);
    } catch (...) {
        window_->refused(bo);  // locked by swap(): back to the surface
        throw;
    }
    const std::string& connector = output_.connectorName();
    std::string error;
    if (needsModeset_) {
        bool ok = output_.modesetter().modeset(fb, mode_, error);
        if (!ok && std::string(output_.modesetter().name()) == "atomic") {
            note_("atomic modesetting failed (" + error + "); using legacy modesetting");
            output_.fallBackToLegacy();
            if (planeScales_) {  // legacy shows buffers of the mode's size only
                window_->refused(bo);
                useMode(mode_);
                return;
            }
            ok = output_.modesetter().modeset(fb, mode_, error);
        }
        if (!ok) {
            window_->refused(bo);
            throw std::runtime_error(output_.path() + ": modeset on " + connector + " failed: " + error);
        }
        window_->shown(bo);
        needsModeset_ = false;
        const auto now = std::chrono::steady_clock::now();
        pacing_.shown(now);
        if (shown_) shown_(std::chrono::duration<double>(now.time_since_epoch()).count());  // CLOCK_MONOTONIC
        notifier_.alive();  // a frame reached the screen: progress
        if (!firstShown_) say("first frame shown");
        firstShown_ = true;
        return;
    }
    if (!output_.modesetter().flip(fb, this, error)) {
        window_->refused(bo);
        note_(connector + ": page flip refused (" + error + "); setting the mode again");
        needsModeset_ = true;
        return;
    }
    window_->queued(bo);
}

// Off: DPMS off now, or once the flip outstanding completes (a commit would be refused
// meanwhile). On: the next frame is a full modeset, which lights the output again.
void KmsDisplay::setPowered(bool on)
{
    if (on == powered_) return;
    powered_ = on;
    if (on) {
        std::string error;
        if (blanked_ && std::string(output_.modesetter().name()) == "legacy" &&
            !setOutputActive(output_.fd(), output_.crtcId(), output_.connectorId(), false, true, error))
            note_(output_.connectorName() + ": display on: " + error);
        blanked_ = false;
        needsModeset_ = true;
        return;
    }
    blank();
}

void KmsDisplay::blank()
{
    if (powered_ || blanked_ || (window_ && window_->pending())) return;
    std::string error;
    const bool atomic = std::string(output_.modesetter().name()) == "atomic";
    if (!setOutputActive(output_.fd(), output_.crtcId(), output_.connectorId(), atomic, false, error))
        note_(output_.connectorName() + ": display off: " + error + "; the panel stays lit, nothing is drawn");
    blanked_ = true;
}

void KmsDisplay::onFlip(int, unsigned, unsigned seconds, unsigned microseconds, void* data)
{
    auto* self = static_cast<KmsDisplay*>(data);
    if (!self->window_ || !self->window_->pending()) return;  // the window was replaced meanwhile
    self->window_->flipped();
    const double flipped = double(seconds) + double(microseconds) * 1e-6;  // CLOCK_MONOTONIC
    self->pacing_.flipped(flipped);
    if (self->shown_) self->shown_(flipped);
    self->notifier_.alive();  // frames are flipping: we are not hung
}

void KmsDisplay::handleFlips()
{
    drmEventContext events{};
    events.version = 2;
    events.page_flip_handler = onFlip;
    drmHandleEvent(output_.fd(), &events);
    blank();  // an off that waited for this flip
}

void KmsDisplay::handleHotplug()
{
    if (hotplug_.receive() == DrmHotplug::Event::Hotplug) reprobe();
}

void KmsDisplay::handleTimer()
{
    const auto now = std::chrono::steady_clock::now();
    if (waiting_.running()) {
        if (waiting_.tick(now)) reprobe();
    } else if (window_ && window_->pending()) {
        idle_.start(now);
    } else {
        idle_.tick(now);
    }
}

void KmsDisplay::reprobe()
{
    const Warn quiet = [](const std::string&) {};
    const auto mode = output_.probe(settings_.mode, connected_ ? quiet : note_);
    if (mode.has_value() == connected_) return;  // log each transition once
    connected_ = mode.has_value();
    const std::string& connector = output_.connectorName();
    if (!connected_) {
        waiting_.start(std::chrono::steady_clock::now());
        logWarning("kms: " + connector + " disconnected; waiting for a display");
        return;
    }
    logNotice("kms: " + connector + " connected");
    waiting_.stop();
    useMode(*mode);  // sets the mode again; rotation is in rendering
}

}  // namespace

std::unique_ptr<Display> openKmsDisplay(const KmsSettings& settings, const Warn& note, bool waitForCard)
{
    if (!waitForCard) return std::make_unique<KmsDisplay>(settings, note, readAllCards());
    DrmHotplug hotplug;
    ServiceNotifier notifier;
    std::optional<CardsRead> found;  // what the wait found, still open: the first try shows on it
    const CardProbe probe = [&](std::vector<std::string>& problems) {
        found = readAllCards();
        problems = found->problems;
        std::vector<KmsCard> cards = found->plain();
        if (!hasDisplayCard(cards, settings.card)) found.reset();  // not held open while waiting
        return cards;
    };
    spheremap::waitForCard(probe, {hotplug.fd(), [&] { hotplug.receive(); }}, notifier, say, settings.card);
    std::unique_ptr<Display> display;
    retryWhileHeld(
        [&] {
            CardsRead cards = found ? std::move(*found) : readAllCards();
            found.reset();
            display = std::make_unique<KmsDisplay>(settings, note, std::move(cards));
        },
        notifier);
    return display;
}

}  // namespace spheremap
