#include "displays.hpp"

#include <sstream>
#include <stdexcept>

#include "kms_device.hpp"

namespace spheremap {

namespace {

std::vector<std::string> offscreenBackends()
{
    std::vector<std::string> names{"surfaceless"};
#ifdef SPHEREMAP_HAVE_OSMESA
    names.push_back("osmesa");
#endif
    return names;
}

std::string jsonString(const std::string& text)
{
    std::string out = "\"";
    for (const char c : text) {
        if (c == '"' || c == '\\') out += '\\';
        if (static_cast<unsigned char>(c) >= 0x20) out += c;
    }
    return out + "\"";
}

}  // namespace

std::unique_ptr<Display> openOffscreenDisplay(const std::string& backend, glm::ivec2 size)
{
    if (size.x <= 0 || size.y <= 0)
        throw std::runtime_error("display size " + std::to_string(size.x) + "x" + std::to_string(size.y) +
                                 " is empty (give a width and height > 0)");
    if (backend == "surfaceless") return openSurfacelessDisplay(size);
    if (backend == "osmesa") {
#ifdef SPHEREMAP_HAVE_OSMESA
        return openOsmesaDisplay(size);
#else
        throw std::runtime_error("display 'osmesa' is not in this build (install libosmesa6-dev and rebuild, "
                                 "or use --display surfaceless)");
#endif
    }
    throw std::runtime_error("display '" + backend + "' is not a headless one (choose surfaceless or osmesa)");
}

std::unique_ptr<Display> openDisplay(const Settings& settings, const Warn& note)
{
    const glm::ivec2 size{settings.width, settings.height};
    if (settings.display == "kms") return openKmsDisplay(settings.kms, note, true);
    if (settings.display != "auto") {
        for (const auto& name : offscreenBackends())
            if (name == settings.display) return openOffscreenDisplay(name, size);
        std::string known = "auto, kms";
        for (const auto& name : offscreenBackends()) known += ", " + name;
        throw std::runtime_error("unknown display '" + settings.display + "' (choose " + known + ")");
    }
    // auto: the kiosk display when there is one to show on, else headless.
    try {
        return openKmsDisplay(settings.kms, note, false);
    } catch (const NoKmsDisplay& e) {
        note(std::string("no kiosk display: ") + e.what() + "; rendering headless (choose with --display kms|surfaceless)");
    }
    return openOffscreenDisplay("surfaceless", size);
}

void checkKmsSettings(const Settings& settings, const Warn& problem, const Warn& note)
{
    const KmsSettings& kms = settings.kms;
    const CardsRead read = readAllCards();
    const std::vector<KmsCard> cards = read.plain();
    for (const auto& line : read.problems) note("kms: " + line + "; that card is not checked");
    const bool asked = !kms.card.empty() || !kms.connector.empty() || !kms.mode.empty();
    try {
        const KmsChoice choice = chooseOutput(cards, {kms.card, kms.connector, kms.mode});
        if (choice.card < 0) {
            // A machine with no display (a build machine, a board before its panel) says
            // nothing unless [kms] names one.
            if (asked) note("kms: no DRM card with connectors on this machine; kms.card, kms.connector and kms.mode are not checked");
            return;
        }
        const KmsConnector& connector = cards[std::size_t(choice.card)].connectors[std::size_t(choice.connector)];
        const std::string where = connector.name + " on " + cards[std::size_t(choice.card)].path;
        if (choice.waiting) return note("kms: nothing is plugged into " + where + " yet; the show waits for it");
        // A mode not offered: the show falls back from it to the preferred one.
        if (!choice.notes.empty()) return problem("kms.mode: " + choice.notes);
        // A rate within 1 Hz is taken (59.94 Hz is written 59 or 60), but said.
        const KmsMode& shown = connector.modes[std::size_t(choice.mode)];
        const auto wanted = parseModeRequest(kms.mode);
        if (wanted && wanted->refreshHz != 0 && wanted->refreshHz != shown.refreshHz)
            note("kms.mode '" + kms.mode + "': " + connector.name + " offers " + describe(shown) +
                 ", which the show uses (a rate within 1 Hz is taken as the same)");
    } catch (const InputError& e) {
        problem(e.what());  // "kms.connector 'HDMI-A-9': no such connector (found: ...)"
    }
}

std::string probeDisplays(bool json)
{
    const CardsRead read = readAllCards();
    const std::vector<CardResources>& cards = read.cards;
    const std::vector<std::string>& problems = read.problems;
    const std::vector<KmsCard> plain = read.plain();
    std::string choice;
    try {
        const KmsChoice chosen = chooseOutput(plain, {});
        if (chosen.card < 0) {
            choice = "headless (surfaceless): no DRM card with connectors";
        } else {
            const auto& card = plain[std::size_t(chosen.card)];
            const auto& connector = card.connectors[std::size_t(chosen.connector)];
            choice = "kms on " + card.path + " " + connector.name +
                     (chosen.waiting ? " (nothing plugged in yet: it would wait)"
                                     : " " + describe(connector.modes[std::size_t(chosen.mode)]) + " (" +
                                           describe(connector.status) + ", preferred mode)");
        }
    } catch (const std::exception& e) {
        choice = e.what();
    }
    std::ostringstream out;
    if (json) out << "{\"cards\":[";
    for (std::size_t i = 0; i < cards.size(); ++i) {
        const KmsCard& card = cards[i].card;
        const std::vector<std::string> rotations = planeRotations(cards[i].fd.get());
        if (json) {
            out << (i ? "," : "") << "{\"path\":" << jsonString(card.path) << ",\"driver\":" << jsonString(card.driver)
                << ",\"connectors\":[";
            for (std::size_t k = 0; k < card.connectors.size(); ++k) {
                const KmsConnector& c = card.connectors[k];
                out << (k ? "," : "") << "{\"name\":" << jsonString(c.name) << ",\"status\":" << jsonString(describe(c.status))
                    << ",\"modes\":[";
                for (std::size_t m = 0; m < c.modes.size(); ++m)
                    out << (m ? "," : "") << "{\"width\":" << c.modes[m].width << ",\"height\":" << c.modes[m].height
                        << ",\"refresh\":" << c.modes[m].refreshHz << ",\"preferred\":" << (c.modes[m].preferred ? "true" : "false") << "}";
                out << "]}";
            }
            out << "],\"planes\":[";
            for (std::size_t p = 0; p < rotations.size(); ++p) out << (p ? "," : "") << jsonString(rotations[p]);
            out << "]}";
        } else {
            out << card.path << " (" << card.driver << ")" << (card.connectors.empty() ? ": no connectors (render-only)" : "") << "\n";
            for (const KmsConnector& c : card.connectors) {
                out << "  " << c.name << ": " << describe(c.status) << "\n";
                for (const KmsMode& m : c.modes) out << "    " << describe(m) << (m.preferred ? " (preferred)" : "") << "\n";
            }
            for (const auto& line : rotations) out << "  " << line << "\n";
        }
    }
    if (json) {
        out << "],\"problems\":[";
        for (std::size_t p = 0; p < problems.size(); ++p) out << (p ? "," : "") << jsonString(problems[p]);
        out << "],\"headless\":[";
        const auto backends = offscreenBackends();
        for (std::size_t b = 0; b < backends.size(); ++b) out << (b ? "," : "") << jsonString(backends[b]);
        out << "],\"auto\":" << jsonString(choice) << "}\n";
    } else {
        if (cards.empty()) out << "No DRM cards (/dev/dri/card*): there is no display to show on here.\n";
        for (const auto& p : problems) out << "problem: " << p << "\n";
        out << "headless displays in this build:";
        for (const auto& b : offscreenBackends()) out << " " << b;
        out << "\n--display auto would use: " << choice << "\n";
    }
    return out.str();
}

}  // namespace spheremap
