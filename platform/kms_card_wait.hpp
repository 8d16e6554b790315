// Waiting for a DRM card under the service: the Pi's vc4 often probes after the unit has
// started, and a kiosk must then wait, not exit. It waits before the display opens (the
// GL context lives on the card), woken by udev's drm add/change events or, without udev,
// by a re-probe every second. The wait says so in one line, tells systemd READY=1 with a
// STATUS naming what it waits for, and feeds the watchdog from its own timer: waiting by
// design is not a hang. SIGTERM ends it the default way (nothing is held yet).
#pragma once

#include <chrono>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "kms_select.hpp"
#include "service_notify.hpp"

namespace spheremap {

// What the kernel offers now; cards that cannot be opened go to `problems`.
using CardProbe = std::function<std::vector<KmsCard>(std::vector<std::string>& problems)>;

struct CardEvents {
    int fd = -1;                    // readable when a card may have come; -1: none, re-probe on a timer
    std::function<void()> receive;  // takes one event off fd
    std::chrono::milliseconds reprobe{1000};  // the timer without events
};

// True when `cards` has one with a connector that `wanted` names (kms_select.hpp's
// cardMatches; empty: any): something the kiosk can show on.
bool hasDisplayCard(const std::vector<KmsCard>& cards, const std::string& wanted = "");

// Returns at once if probe() finds such a card, else once it does; the line it says names
// the card asked for (`wanted`, from --card or [kms] card) and what was found. Returns how
// many times it probed.
int waitForCard(const CardProbe& probe, const CardEvents& events, ServiceNotifier& notifier,
                const std::function<void(const std::string&)>& say, const std::string& wanted = "");

// Another program is the card's DRM master (a display manager, another kiosk). what() is
// the line a show that does not wait says: who, and what to do.
struct CardHeld : std::runtime_error {
    CardHeld(const std::string& card, const std::string& holders);
    std::string card;
    std::string holders;  // cardHolders(), or what is known instead
};

// How long to wait between tries while a card is held: `first`, then twice as long each
// time, up to `longest`.
struct HeldRetry {
    std::chrono::milliseconds first{2000};
    std::chrono::milliseconds longest{30000};
};

// The service's wait for a held card, in place rather than exiting for systemd to start
// the show again every RestartSec= for as long as the other program holds on. A process
// that opens the card while nobody is master becomes master; one that opened it while
// another was cannot become master later without CAP_SYS_ADMIN, so each try is a new
// open(), which opens the card anew and throws CardHeld while it is held. The wait says
// who holds it once (again when that changes), tells systemd READY=1 with a STATUS, and
// feeds the watchdog; once open() succeeds it says how long it waited. Returns the tries.
int retryWhileHeld(const std::function<void()>& open, ServiceNotifier& notifier, HeldRetry retry = {});

}  // namespace spheremap
