#include "kms_output.hpp"

#include <stdexcept>

#include "displays.hpp"

namespace spheremap {

KmsOutput::KmsOutput(const KmsSettings& settings, const Warn& note, CardsRead read)
{
    std::vector<CardResources>& cards = read.cards;
    const std::vector<std::string>& problems = read.problems;
    const std::vector<KmsCard> plain = read.plain();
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
    CardResources& card = cards[std::size_t(choice.card)];
    const KmsConnector& connector = card.card.connectors[std::size_t(choice.connector)];
    path_ = card.card.path;
    driver_ = card.card.driver;
    connectorId_ = connector.id;
    connectorName_ = connector.name;
    if (!choice.notes.empty()) note(choice.notes);
    if (!choice.waiting) initialMode_ = card.modes[std::size_t(choice.connector)][std::size_t(choice.mode)];

    fd_ = std::move(card.fd);
    crtcId_ = findCrtc(fd(), connectorId_);
    if (!crtcId_) throw std::runtime_error(path_ + ": no CRTC can drive " + connectorName_);
    modesetter_ = makeAtomicModesetter(fd(), crtcId_, connectorId_, whyNotAtomic_);
    if (!modesetter_) modesetter_ = makeLegacyModesetter(fd(), crtcId_, connectorId_);
}

std::optional<drmModeModeInfo> KmsOutput::probe(const std::string& modeRequest, const Warn& note) const
{
    const CardResources card = readCard(fd(), path_);
    for (std::size_t i = 0; i < card.card.connectors.size(); ++i) {
        const KmsConnector& connector = card.card.connectors[i];
        if (connector.id != connectorId_) continue;
        if (connector.status == ConnectorStatus::Disconnected || connector.modes.empty()) return std::nullopt;
        std::string why;
        const int mode = chooseMode(connector, modeRequest, why);
        if (!why.empty()) note(why);
        return card.modes[i][std::size_t(mode)];
    }
    return std::nullopt;
}

}  // namespace spheremap
