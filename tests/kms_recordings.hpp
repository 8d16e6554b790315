// Recorded DRM resource lists (tests/data/kms/NAME.toml) as KmsCard descriptions, for
// the tests of choosing an output and of waiting for a card.
#pragma once

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "kms_select.hpp"

namespace spheremap {

// ---------------------------------------------------------------------------------------
// Loader for tests/data/kms/NAME.toml. Strict, so that a typo in a recording fails loudly
// instead of quietly becoming a default:
//
//   [[cards]]                path, driver
//   [[cards.connectors]]     id, name, status ("connected" | "disconnected" | "unknown"),
//                            modes = [ { width, height, refresh, preferred? }, ... ]

struct DataError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

inline void onlyKeys(const toml::table& table, const std::set<std::string>& allowed, const std::string& where)
{
    for (const auto& [key, value] : table) {
        (void)value;
        if (!allowed.count(std::string(key.str()))) throw DataError(where + ": unexpected key '" + std::string(key.str()) + "'");
    }
}

template <typename T>
inline T required(const toml::table& table, const std::string& key, const std::string& where)
{
    const auto value = table[key].value<T>();
    if (!value) throw DataError(where + ": '" + key + "' missing or of the wrong type");
    return *value;
}

inline const toml::array* optionalArray(const toml::table& table, const std::string& key, const std::string& where)
{
    const toml::node* node = table.get(key);
    if (!node) return nullptr;
    if (!node->is_array()) throw DataError(where + ": '" + key + "' is not an array");
    return node->as_array();
}

inline const toml::table& tableAt(const toml::node& node, const std::string& where)
{
    if (!node.is_table()) throw DataError(where + ": not a table");
    return *node.as_table();
}

inline ConnectorStatus parseStatus(const std::string& text, const std::string& where)
{
    if (text == "connected") return ConnectorStatus::Connected;
    if (text == "disconnected") return ConnectorStatus::Disconnected;
    if (text == "unknown") return ConnectorStatus::Unknown;
    throw DataError(where + ": status '" + text + "' is not connected, disconnected or unknown");
}

inline std::vector<KmsCard> loadCards(const std::string& name)
{
    const std::string file = std::string(SPHEREMAP_TESTS) + "/data/kms/" + name + ".toml";
    toml::table root;
    try {
        root = toml::parse_file(file);
    } catch (const toml::parse_error& e) {
        throw DataError(file + ": " + std::string(e.description()));
    }
    onlyKeys(root, {"cards"}, file);
    std::vector<KmsCard> cards;
    const toml::array* cardArray = optionalArray(root, "cards", file);
    if (!cardArray) return cards;
    for (std::size_t c = 0; c < cardArray->size(); ++c) {
        const std::string cw = file + ": cards[" + std::to_string(c) + "]";
        const toml::table& ct = tableAt(*cardArray->get(c), cw);
        onlyKeys(ct, {"path", "driver", "connectors"}, cw);
        KmsCard card;
        card.path = required<std::string>(ct, "path", cw);
        card.driver = required<std::string>(ct, "driver", cw);
        if (const toml::array* connectorArray = optionalArray(ct, "connectors", cw)) {
            for (std::size_t k = 0; k < connectorArray->size(); ++k) {
                const std::string kw = cw + ".connectors[" + std::to_string(k) + "]";
                const toml::table& kt = tableAt(*connectorArray->get(k), kw);
                onlyKeys(kt, {"id", "name", "status", "modes"}, kw);
                KmsConnector connector;
                const auto id = required<std::int64_t>(kt, "id", kw);
                if (id <= 0) throw DataError(kw + ": id must be positive");
                connector.id = std::uint32_t(id);
                connector.name = required<std::string>(kt, "name", kw);
                connector.status = parseStatus(required<std::string>(kt, "status", kw), kw);
                const toml::array* modeArray = optionalArray(kt, "modes", kw);
                if (!modeArray) throw DataError(kw + ": 'modes' missing (write modes = [] for none)");
                for (std::size_t m = 0; m < modeArray->size(); ++m) {
                    const std::string mw = kw + ".modes[" + std::to_string(m) + "]";
                    const toml::table& mt = tableAt(*modeArray->get(m), mw);
                    onlyKeys(mt, {"width", "height", "refresh", "preferred"}, mw);
                    KmsMode mode;
                    mode.width = int(required<std::int64_t>(mt, "width", mw));
                    mode.height = int(required<std::int64_t>(mt, "height", mw));
                    mode.refreshHz = int(required<std::int64_t>(mt, "refresh", mw));
                    if (mt.contains("preferred")) mode.preferred = required<bool>(mt, "preferred", mw);
                    connector.modes.push_back(mode);
                }
                card.connectors.push_back(std::move(connector));
            }
        }
        cards.push_back(std::move(card));
    }
    return cards;
}

}  // namespace spheremap
