#include "kms_select.hpp"

#include <charconv>
#include <cstdlib>

#include "errors.hpp"

namespace spheremap {

bool cardMatches(const KmsCard& card, const std::string& wanted)
{
    if (wanted.empty()) return true;
    const std::string base = card.path.substr(card.path.rfind('/') + 1);  // "card1"
    return card.path == wanted || base == wanted || base == "card" + wanted || card.driver == wanted;
}

namespace {

std::string cardList(const std::vector<KmsCard>& cards)
{
    std::string list;
    for (const auto& card : cards) list += (list.empty() ? "" : ", ") + card.path + " (" + card.driver + ")";
    return list.empty() ? "none" : list;
}

std::string connectorList(const std::vector<KmsCard>& cards, const std::vector<int>& candidates)
{
    std::string list;
    for (const int c : candidates)
        for (const auto& connector : cards[std::size_t(c)].connectors)
            list += (list.empty() ? "" : ", ") + connector.name + " " + describe(connector.status);
    return list.empty() ? "none" : list;
}

}  // namespace

std::string describe(ConnectorStatus status)
{
    switch (status) {
    case ConnectorStatus::Connected: return "connected";
    case ConnectorStatus::Disconnected: return "disconnected";
    case ConnectorStatus::Unknown: return "unknown";
    }
    return "?";
}

std::string describe(const KmsMode& mode)
{
    return std::to_string(mode.width) + "x" + std::to_string(mode.height) + "@" + std::to_string(mode.refreshHz);
}

std::optional<ModeRequest> parseModeRequest(const std::string& text)
{
    ModeRequest mode;
    const char* p = text.data();
    const char* end = text.data() + text.size();
    auto number = [&](int& out) {
        const auto result = std::from_chars(p, end, out);
        if (result.ec != std::errc() || out <= 0) return false;
        p = result.ptr;
        return true;
    };
    if (!number(mode.width) || p == end || *p++ != 'x' || !number(mode.height)) return std::nullopt;
    if (p != end && (*p++ != '@' || !number(mode.refreshHz))) return std::nullopt;
    if (p != end) return std::nullopt;
    return mode;
}

int chooseMode(const KmsConnector& connector, const std::string& request, std::string& note)
{
    if (connector.modes.empty()) return -1;
    int preferred = 0;  // without a preferred flag, the first (the kernel lists the best first)
    for (std::size_t i = 0; i < connector.modes.size(); ++i)
        if (connector.modes[i].preferred) {
            preferred = int(i);
            break;
        }
    if (request.empty()) return preferred;
    const auto wanted = parseModeRequest(request);
    if (wanted) {
        for (std::size_t i = 0; i < connector.modes.size(); ++i) {
            const KmsMode& m = connector.modes[i];
            const bool rateOk = wanted->refreshHz == 0 || std::abs(m.refreshHz - wanted->refreshHz) <= 1;
            if (m.width == wanted->width && m.height == wanted->height && rateOk) return int(i);
        }
    }
    std::string offered;
    for (const auto& m : connector.modes) offered += (offered.empty() ? "" : ", ") + describe(m);
    note = "mode '" + request + "' " + (wanted ? "is not offered by " : "is not WxH or WxH@Hz, for ") + connector.name +
           " (it offers " + offered + "); using " + describe(connector.modes[std::size_t(preferred)]);
    return preferred;
}

KmsChoice chooseOutput(const std::vector<KmsCard>& cards, const KmsRequest& request)
{
    std::vector<int> candidates;  // cards the request allows that can show something
    for (std::size_t i = 0; i < cards.size(); ++i)
        if (cardMatches(cards[i], request.card) && !cards[i].connectors.empty()) candidates.push_back(int(i));
    if (candidates.empty()) {
        if (!request.card.empty())
            throw InputError("kms.card '" + request.card + "': no such card with connectors (found: " + cardList(cards) + ")");
        return {};
    }
    KmsChoice choice;
    auto pick = [&](auto&& accept) {
        for (const int c : candidates) {
            const auto& connectors = cards[std::size_t(c)].connectors;
            for (std::size_t k = 0; k < connectors.size(); ++k)
                if (accept(connectors[k])) {
                    choice.card = c;
                    choice.connector = int(k);
                    return true;
                }
        }
        return false;
    };
    const auto named = [&](const KmsConnector& k) { return request.connector.empty() || k.name == request.connector; };
    const bool found =
        pick([&](const KmsConnector& k) { return named(k) && k.status == ConnectorStatus::Connected; }) ||
        // Composite and some bridges never say "connected": take "unknown" next.
        pick([&](const KmsConnector& k) { return named(k) && k.status == ConnectorStatus::Unknown && !k.modes.empty(); }) ||
        pick(named);
    if (!found)
        throw InputError("kms.connector '" + request.connector + "': no such connector (found: " +
                         connectorList(cards, candidates) + ")");
    const KmsConnector& connector = cards[std::size_t(choice.card)].connectors[std::size_t(choice.connector)];
    choice.waiting = connector.status == ConnectorStatus::Disconnected || connector.modes.empty();
    if (!choice.waiting) choice.mode = chooseMode(connector, request.mode, choice.notes);
    return choice;
}

}  // namespace spheremap
