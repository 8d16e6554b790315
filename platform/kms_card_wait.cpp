#include "kms_card_wait.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <poll.h>

#include "kms_select.hpp"
#include "log.hpp"
#include "waiting_timer.hpp"

namespace spheremap {

namespace {

using Clock = std::chrono::steady_clock;

std::string seconds(std::chrono::milliseconds d)
{
    return std::to_string((d.count() + 500) / 1000) + " s";
}

// Sleeps for `d`, feeding the watchdog on the way: it wakes when the next ping is due,
// counted from the last ping, not from this sleep's start (sleeps shorter than the interval,
// one after another, must still ping).
void sleepFeedingWatchdog(ServiceNotifier& notifier, std::chrono::milliseconds d)
{
    const Clock::time_point until = Clock::now() + d;
    for (Clock::time_point now = Clock::now(); now < until; now = Clock::now()) {
        notifier.alive();
        const Clock::time_point wake = std::min(until, notifier.nextPing().value_or(until));
        poll(nullptr, 0, int(std::chrono::ceil<std::chrono::milliseconds>(std::max(wake - now, Clock::duration(0))).count()));
    }
    notifier.alive();
}

}  // namespace

CardHeld::CardHeld(const std::string& card, const std::string& holders)
    : std::runtime_error("kms: " + card + " is in use by another program: " + holders +
                         "; stop it, or make this machine a kiosk: sudo spheremap-kiosk enable"),
      card(card), holders(holders)
{
}

int retryWhileHeld(const std::function<void()>& open, ServiceNotifier& notifier, HeldRetry retry)
{
    const Clock::time_point since = Clock::now();
    std::chrono::milliseconds delay = retry.first;
    std::string card, said;  // the card and its holders as last said
    for (int tries = 1;; ++tries) {
        try {
            open();
            const auto waited = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - since);
            if (tries > 1) logNotice("kms: " + card + " is free after " + seconds(waited) + "; showing");
            return tries;
        } catch (const CardHeld& held) {
            if (tries == 1) notifier.readyWhileWaiting("waiting for " + held.card + ", in use by another program");
            if (tries == 1 || held.holders != said)
                logWarning("kms: " + held.card + " is in use by another program: " + held.holders +
                           "; waiting for it to let go, trying again in " + seconds(delay) + ", then less often, up to every " +
                           seconds(retry.longest) + " (to make this machine a kiosk: sudo spheremap-kiosk enable)");
            card = held.card, said = held.holders;
            sleepFeedingWatchdog(notifier, delay);
            delay = std::min(delay * 2, retry.longest);
        }
    }
}

bool hasDisplayCard(const std::vector<KmsCard>& cards, const std::string& wanted)
{
    return std::any_of(cards.begin(), cards.end(),
                       [&](const KmsCard& card) { return !card.connectors.empty() && cardMatches(card, wanted); });
}

int waitForCard(const CardProbe& probe, const CardEvents& events, ServiceNotifier& notifier,
                const std::function<void(const std::string&)>& say, const std::string& wanted)
{
    std::vector<std::string> problems;
    int probes = 1;
    std::vector<KmsCard> cards = probe(problems);
    if (hasDisplayCard(cards, wanted)) return probes;

    std::string found;
    for (const auto& card : cards)
        found += (found.empty() ? "" : ", ") + card.path + " (" + card.driver + (card.connectors.empty() ? ", no connectors)" : ")");
    for (const auto& problem : problems) found += (found.empty() ? "" : ", ") + problem;
    const std::string what = wanted.empty() ? "no DRM card with a connector yet" : "no card '" + wanted + "' with a connector yet";
    say("kms: " + what + (found.empty() ? "" : " (found: " + found + ")") + "; waiting for " +
        (wanted.empty() ? "one" : "it (spheremap probe lists the cards; --card or [kms] card names one)"));
    notifier.readyWhileWaiting(wanted.empty() ? "waiting for a DRM card with a connector" : "waiting for DRM card '" + wanted + "'");

    using Clock = std::chrono::steady_clock;
    WaitingTimer timer(notifier, false);  // feeds the watchdog
    timer.start(Clock::now());
    Clock::time_point nextProbe = Clock::now() + events.reprobe;
    for (;;) {
        Clock::time_point wake = events.fd < 0 ? nextProbe : Clock::time_point::max();
        if (timer.next()) wake = std::min(wake, *timer.next());
        int timeout = -1;
        if (wake != Clock::time_point::max())
            timeout = int(std::max<long>(0, std::chrono::ceil<std::chrono::milliseconds>(wake - Clock::now()).count()));
        pollfd fd{events.fd, POLLIN, 0};
        const int ready = poll(&fd, events.fd < 0 ? 0 : 1, timeout);
        if (ready < 0 && errno != EINTR) throw std::runtime_error(std::string("poll failed: ") + std::strerror(errno));
        const auto now = Clock::now();
        if (timer.next() && now >= *timer.next()) timer.tick(now);
        bool look = false;
        if (ready > 0 && (fd.revents & POLLIN)) {
            events.receive();
            look = true;
        }
        if (events.fd < 0 && now >= nextProbe) {
            nextProbe = now + events.reprobe;
            look = true;
        }
        if (!look) continue;
        problems.clear();
        ++probes;
        if (hasDisplayCard(probe(problems), wanted)) return probes;
    }
}

}  // namespace spheremap
