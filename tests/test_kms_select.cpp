// Choosing the card, connector and mode (platform/kms_select) against recorded resource
// lists in tests/data/kms: the Pi 4's render-only card0, a composite output that only ever
// says "unknown", a Pi 5 whose panel is on a third card, QEMU's bochs-drm and a board with
// nothing plugged in. Also parseModeRequest, chooseMode and describe. Every message checked
// is one line.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "errors.hpp"
#include "kms_recordings.hpp"
#include "kms_select.hpp"

namespace spheremap {
namespace {

// ---------------------------------------------------------------------------------------
// Helpers.

::testing::AssertionResult HasSubstr(const std::string& text, const std::string& part)
{
    if (text.find(part) != std::string::npos) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}
::testing::AssertionResult OneLine(const std::string& text)
{
    if (text.empty()) return ::testing::AssertionFailure() << "the message is empty";
    if (text.find_first_of("\r\n") == std::string::npos) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "'" << text << "' is more than one line";
}

KmsRequest request(std::string card = "", std::string connector = "", std::string mode = "")
{
    return KmsRequest{std::move(card), std::move(connector), std::move(mode)};
}

// The InputError chooseOutput throws (fails the test when it throws none).
std::string errorFor(const std::vector<KmsCard>& cards, const KmsRequest& req)
{
    try {
        const KmsChoice choice = chooseOutput(cards, req);
        ADD_FAILURE() << "no InputError for card '" << req.card << "' connector '" << req.connector
                      << "'; chose card " << choice.card << " connector " << choice.connector;
    } catch (const InputError& e) {
        return e.what();
    }
    return {};
}

const KmsConnector& connectorOf(const std::vector<KmsCard>& cards, const KmsChoice& choice)
{
    return cards.at(std::size_t(choice.card)).connectors.at(std::size_t(choice.connector));
}

std::string chosenMode(const std::vector<KmsCard>& cards, const KmsChoice& choice)
{
    if (choice.mode < 0) return "(none)";
    return describe(connectorOf(cards, choice).modes.at(std::size_t(choice.mode)));
}

KmsConnector connectorWith(std::vector<KmsMode> modes)
{
    KmsConnector connector;
    connector.id = 40;
    connector.name = "HDMI-A-1";
    connector.status = ConnectorStatus::Connected;
    connector.modes = std::move(modes);
    return connector;
}

// ---------------------------------------------------------------------------------------
// The recordings themselves: they load, and they look like what the kernel reports.

TEST(KmsData, RecordingsLoadAndLookLikeTheKernels)
{
    for (const char* name : {"pi4-two-hdmi", "pi-composite-only", "pi5-rp1", "qemu-bochs", "nothing-plugged"}) {
        SCOPED_TRACE(name);
        const auto cards = loadCards(name);
        ASSERT_FALSE(cards.empty());
        std::set<std::string> paths, names;
        for (const auto& card : cards) {
            EXPECT_EQ(card.path.rfind("/dev/dri/card", 0), 0u) << card.path;
            EXPECT_TRUE(paths.insert(card.path).second) << "duplicate " << card.path;
            EXPECT_FALSE(card.driver.empty());
            std::set<std::uint32_t> ids;
            for (const auto& connector : card.connectors) {
                SCOPED_TRACE(connector.name);
                EXPECT_TRUE(ids.insert(connector.id).second) << "object ids are unique within a card";
                EXPECT_TRUE(names.insert(connector.name).second) << "connector names are unique across cards";
                // The probe helper drops the mode list of a disconnected connector.
                if (connector.status == ConnectorStatus::Disconnected) {
                    EXPECT_TRUE(connector.modes.empty());
                }
                const auto preferred = std::count_if(connector.modes.begin(), connector.modes.end(),
                                                     [](const KmsMode& m) { return m.preferred; });
                EXPECT_LE(preferred, 1);
                // drm_mode_sort puts the preferred mode first.
                if (preferred == 1) {
                    EXPECT_TRUE(connector.modes.front().preferred);
                }
                for (const auto& m : connector.modes) {
                    EXPECT_GT(m.width, 0);
                    EXPECT_GT(m.height, 0);
                    EXPECT_GT(m.refreshHz, 0);
                }
            }
        }
    }
}

TEST(KmsData, LoaderRejectsWhatItDoesNotKnow)
{
    EXPECT_THROW(loadCards("no-such-recording"), DataError);
    EXPECT_THROW(parseStatus("Connected", "x"), DataError);  // the kernel's words, lower case
}

// ---------------------------------------------------------------------------------------
// Raspberry Pi 4: card0 is v3d (no connectors), card1 is vc4.

class Pi4 : public ::testing::Test {
protected:
    const std::vector<KmsCard> cards = loadCards("pi4-two-hdmi");
};

TEST_F(Pi4, AutoPicksTheDisplayCardItsConnectedHdmiAndThePreferredMode)
{
    const KmsChoice choice = chooseOutput(cards, request());
    ASSERT_EQ(choice.card, 1) << "card0 is the render-only v3d";
    EXPECT_EQ(cards[1].driver, "vc4");
    ASSERT_GE(choice.connector, 0);
    EXPECT_EQ(connectorOf(cards, choice).name, "HDMI-A-1");
    EXPECT_FALSE(choice.waiting);
    ASSERT_EQ(choice.mode, 0);
    EXPECT_TRUE(connectorOf(cards, choice).modes[0].preferred);
    EXPECT_EQ(chosenMode(cards, choice), "1920x1080@60");
    EXPECT_EQ(choice.notes, "");
}

TEST_F(Pi4, TheDisconnectedHdmiWaits)
{
    const KmsChoice choice = chooseOutput(cards, request("", "HDMI-A-2"));
    ASSERT_EQ(choice.card, 1);
    EXPECT_EQ(connectorOf(cards, choice).name, "HDMI-A-2");
    EXPECT_TRUE(choice.waiting);
    EXPECT_EQ(choice.mode, -1);
    EXPECT_EQ(choice.notes, "");
    // A mode asked for a connector that shows nothing yet is not an error.
    const KmsChoice withMode = chooseOutput(cards, request("vc4", "HDMI-A-2", "1280x720"));
    EXPECT_TRUE(withMode.waiting);
    EXPECT_EQ(withMode.mode, -1);
}

TEST_F(Pi4, ConnectedHdmiByName)
{
    const KmsChoice choice = chooseOutput(cards, request("", "HDMI-A-1"));
    ASSERT_EQ(choice.card, 1);
    EXPECT_EQ(connectorOf(cards, choice).name, "HDMI-A-1");
    EXPECT_FALSE(choice.waiting);
    EXPECT_EQ(chosenMode(cards, choice), "1920x1080@60");
}

TEST_F(Pi4, TheRenderOnlyCardIsRefusedByEveryName)
{
    for (const char* name : {"card0", "v3d", "0", "/dev/dri/card0"}) {
        SCOPED_TRACE(name);
        const std::string message = errorFor(cards, request(name));
        EXPECT_TRUE(OneLine(message));
        EXPECT_TRUE(HasSubstr(message, std::string("'") + name + "'"));
        EXPECT_TRUE(HasSubstr(message, "/dev/dri/card0 (v3d)"));
        EXPECT_TRUE(HasSubstr(message, "/dev/dri/card1 (vc4)"));
    }
}

TEST_F(Pi4, ACardThatIsNotThereIsRefused)
{
    for (const char* name : {"card2", "2", "/dev/dri/card2", "i915", "card", "dri/card1", "VC4"}) {
        SCOPED_TRACE(name);
        const std::string message = errorFor(cards, request(name));
        EXPECT_TRUE(OneLine(message));
        EXPECT_TRUE(HasSubstr(message, std::string("'") + name + "'"));
        EXPECT_TRUE(HasSubstr(message, "/dev/dri/card0 (v3d), /dev/dri/card1 (vc4)"));
    }
}

TEST_F(Pi4, TheDisplayCardByEveryName)
{
    for (const char* name : {"vc4", "1", "card1", "/dev/dri/card1"}) {
        SCOPED_TRACE(name);
        const KmsChoice choice = chooseOutput(cards, request(name));
        ASSERT_EQ(choice.card, 1);
        EXPECT_EQ(connectorOf(cards, choice).name, "HDMI-A-1");
        EXPECT_FALSE(choice.waiting);
        EXPECT_EQ(chosenMode(cards, choice), "1920x1080@60");
    }
}

TEST_F(Pi4, ModesThatAreOffered)
{
    struct Case {
        const char* request;
        int index;
        const char* mode;
    };
    for (const Case& c : {Case{"1280x720", 4, "1280x720@60"},  // the first 1280x720, not the 50 Hz one
                          Case{"1280x720@50", 5, "1280x720@50"},
                          Case{"1920x1080@50", 3, "1920x1080@50"},
                          Case{"1920x1080", 0, "1920x1080@60"},  // the preferred one, listed first
                          Case{"1920x1080@60", 0, "1920x1080@60"},
                          Case{"1920x1080@59", 0, "1920x1080@60"},  // 59.94 Hz, as some tools print it
                          Case{"3840x2160@30", 1, "3840x2160@30"},
                          Case{"720x576", 6, "720x576@50"},
                          Case{"640x480@60", 8, "640x480@60"}}) {
        SCOPED_TRACE(c.request);
        const KmsChoice choice = chooseOutput(cards, request("", "", c.request));
        ASSERT_EQ(choice.card, 1);
        EXPECT_EQ(choice.mode, c.index);
        EXPECT_EQ(chosenMode(cards, choice), c.mode);
        EXPECT_EQ(choice.notes, "") << "no fallback was taken";
    }
}

TEST_F(Pi4, AModeNotOfferedFallsBackToThePreferredWithANote)
{
    for (const char* wanted : {"800x600", "3840x2160@60", "1920x1080@24", "1280x720@30"}) {
        SCOPED_TRACE(wanted);
        const KmsChoice choice = chooseOutput(cards, request("", "", wanted));
        ASSERT_EQ(choice.card, 1);
        EXPECT_FALSE(choice.waiting);
        EXPECT_EQ(choice.mode, 0);
        EXPECT_EQ(chosenMode(cards, choice), "1920x1080@60");
        EXPECT_TRUE(OneLine(choice.notes));
        EXPECT_TRUE(HasSubstr(choice.notes, std::string("'") + wanted + "'"));
        EXPECT_TRUE(HasSubstr(choice.notes, "HDMI-A-1"));
        EXPECT_TRUE(HasSubstr(choice.notes, "not offered"));
        EXPECT_TRUE(HasSubstr(choice.notes,
                              "1920x1080@60, 3840x2160@30, 1920x1080@60, 1920x1080@50, 1280x720@60, "
                              "1280x720@50, 720x576@50, 720x480@60, 640x480@60"));
        EXPECT_TRUE(HasSubstr(choice.notes, "using 1920x1080@60"));
    }
}

TEST_F(Pi4, AModeThatIsNotAModeFallsBackWithANote)
{
    for (const char* wanted : {"banana", "1920x1080@60Hz", "1920*1080", "1080p", "x"}) {
        SCOPED_TRACE(wanted);
        const KmsChoice choice = chooseOutput(cards, request("", "", wanted));
        ASSERT_EQ(choice.card, 1);
        EXPECT_EQ(choice.mode, 0);
        EXPECT_TRUE(OneLine(choice.notes));
        EXPECT_TRUE(HasSubstr(choice.notes, std::string("'") + wanted + "'"));
        EXPECT_TRUE(HasSubstr(choice.notes, "WxH"));
        EXPECT_TRUE(HasSubstr(choice.notes, "HDMI-A-1"));
        EXPECT_TRUE(HasSubstr(choice.notes, "1280x720@60"));
        EXPECT_TRUE(HasSubstr(choice.notes, "using 1920x1080@60"));
    }
}

TEST_F(Pi4, AConnectorThatIsNotThereIsRefusedListingTheOthersWithTheirStatus)
{
    for (const char* name : {"HDMI-A-3", "Composite-1", "DSI-1", "hdmi-a-1", "HDMI-A-1 "}) {
        SCOPED_TRACE(name);
        const std::string message = errorFor(cards, request("", name));
        EXPECT_TRUE(OneLine(message));
        EXPECT_TRUE(HasSubstr(message, std::string("'") + name + "'"));
        EXPECT_TRUE(HasSubstr(message, "HDMI-A-1 connected"));
        EXPECT_TRUE(HasSubstr(message, "HDMI-A-2 disconnected"));
    }
}

TEST_F(Pi4, OnlyTheRenderOnlyCardLeft)
{
    std::vector<KmsCard> renderOnly = {cards[0]};
    const KmsChoice choice = chooseOutput(renderOnly, request());
    EXPECT_EQ(choice.card, -1);
    EXPECT_EQ(choice.connector, -1);
    EXPECT_EQ(choice.mode, -1);
    EXPECT_FALSE(choice.waiting);
    // Asking for it by name is still an error, one that says what was found.
    const std::string message = errorFor(renderOnly, request("v3d"));
    EXPECT_TRUE(OneLine(message));
    EXPECT_TRUE(HasSubstr(message, "/dev/dri/card0 (v3d)"));
}

TEST_F(Pi4, APlugInTheOtherPortIsFoundThere)
{
    // Same board, the TV moved to HDMI1: the first connected connector wins, not the first one.
    std::vector<KmsCard> moved = cards;
    std::swap(moved[1].connectors[0].status, moved[1].connectors[1].status);
    std::swap(moved[1].connectors[0].modes, moved[1].connectors[1].modes);
    const KmsChoice choice = chooseOutput(moved, request());
    ASSERT_EQ(choice.card, 1);
    EXPECT_EQ(connectorOf(moved, choice).name, "HDMI-A-2");
    EXPECT_FALSE(choice.waiting);
    EXPECT_EQ(chosenMode(moved, choice), "1920x1080@60");
}

// ---------------------------------------------------------------------------------------
// A Pi with only the composite output: "unknown" is as good as it gets.

TEST(KmsCompositeOnly, TheUnknownConnectorIsUsed)
{
    const auto cards = loadCards("pi-composite-only");
    const KmsChoice choice = chooseOutput(cards, request());
    ASSERT_EQ(choice.card, 1);
    EXPECT_EQ(connectorOf(cards, choice).name, "Composite-1");
    EXPECT_FALSE(choice.waiting) << "composite never says connected";
    EXPECT_EQ(choice.mode, 0);
    EXPECT_EQ(chosenMode(cards, choice), "720x480@60");
    EXPECT_EQ(choice.notes, "");

    const KmsChoice pal = chooseOutput(cards, request("vc4", "Composite-1", "720x576"));
    EXPECT_FALSE(pal.waiting);
    EXPECT_EQ(chosenMode(cards, pal), "720x576@50");
    EXPECT_EQ(pal.notes, "");
}

TEST(KmsCompositeOnly, WithoutModesItWaits)
{
    auto cards = loadCards("pi-composite-only");
    cards[1].connectors[0].modes.clear();
    const KmsChoice choice = chooseOutput(cards, request());
    ASSERT_EQ(choice.card, 1);
    EXPECT_EQ(connectorOf(cards, choice).name, "Composite-1");
    EXPECT_TRUE(choice.waiting);
    EXPECT_EQ(choice.mode, -1);
}

TEST(KmsCompositeOnly, ConnectedBeatsUnknownBeatsDisconnected)
{
    // A vc4 with both outputs (as on a Pi 3 with the composite parameter), in either order.
    const auto cards = loadCards("pi-composite-only");
    const KmsConnector plugged = connectorWith({{1280, 720, 60, true}, {720, 480, 60, false}});
    KmsConnector unplugged = connectorWith({});
    unplugged.status = ConnectorStatus::Disconnected;

    auto compositeFirst = cards;  // composite listed first, a connected HDMI after it
    compositeFirst[1].connectors.push_back(plugged);
    const KmsChoice connected = chooseOutput(compositeFirst, request());
    ASSERT_EQ(connected.card, 1);
    EXPECT_EQ(connectorOf(compositeFirst, connected).name, "HDMI-A-1");
    EXPECT_EQ(chosenMode(compositeFirst, connected), "1280x720@60");

    auto hdmiFirst = cards;  // an empty HDMI listed first, composite after it
    hdmiFirst[1].connectors.insert(hdmiFirst[1].connectors.begin(), unplugged);
    const KmsChoice unknown = chooseOutput(hdmiFirst, request());
    ASSERT_EQ(unknown.card, 1);
    EXPECT_EQ(connectorOf(hdmiFirst, unknown).name, "Composite-1");
    EXPECT_FALSE(unknown.waiting);
    EXPECT_EQ(chosenMode(hdmiFirst, unknown), "720x480@60");

    // An "unknown" connector with no modes is no better than a disconnected one: the first
    // connector the request allows is taken, waiting.
    hdmiFirst[1].connectors[1].modes.clear();
    const KmsChoice neither = chooseOutput(hdmiFirst, request());
    EXPECT_EQ(connectorOf(hdmiFirst, neither).name, "HDMI-A-1");
    EXPECT_TRUE(neither.waiting);
    EXPECT_EQ(neither.mode, -1);
}

// ---------------------------------------------------------------------------------------
// Nothing plugged in.

TEST(KmsNothingPlugged, WaitsOnTheOnlyConnector)
{
    const auto cards = loadCards("nothing-plugged");
    for (const KmsRequest& req : {request(), request("vc4"), request("", "HDMI-A-1"), request("", "", "1920x1080")}) {
        SCOPED_TRACE(req.card + "|" + req.connector + "|" + req.mode);
        const KmsChoice choice = chooseOutput(cards, req);
        ASSERT_EQ(choice.card, 0);
        EXPECT_EQ(connectorOf(cards, choice).name, "HDMI-A-1");
        EXPECT_TRUE(choice.waiting);
        EXPECT_EQ(choice.mode, -1);
        EXPECT_EQ(choice.notes, "");
    }
}

// ---------------------------------------------------------------------------------------
// Raspberry Pi 5: v3d, vc4 (HDMI, both empty), drm-rp1-dsi (the panel).

TEST(KmsPi5, ThePanelOnTheThirdCardBeatsTheEmptyHdmiPorts)
{
    const auto cards = loadCards("pi5-rp1");
    const KmsChoice choice = chooseOutput(cards, request());
    ASSERT_EQ(choice.card, 2);
    EXPECT_EQ(cards[2].driver, "drm-rp1-dsi");
    EXPECT_EQ(connectorOf(cards, choice).name, "DSI-1");
    EXPECT_FALSE(choice.waiting);
    EXPECT_EQ(chosenMode(cards, choice), "800x480@60");

    for (const char* name : {"drm-rp1-dsi", "card2", "2"}) {
        SCOPED_TRACE(name);
        EXPECT_EQ(chooseOutput(cards, request(name)).card, 2);
    }
}

TEST(KmsPi5, AskingForHdmiWaitsOnVc4)
{
    const auto cards = loadCards("pi5-rp1");
    const KmsChoice byCard = chooseOutput(cards, request("vc4"));
    ASSERT_EQ(byCard.card, 1);
    EXPECT_EQ(connectorOf(cards, byCard).name, "HDMI-A-1");
    EXPECT_TRUE(byCard.waiting);
    EXPECT_EQ(byCard.mode, -1);

    const KmsChoice byName = chooseOutput(cards, request("", "HDMI-A-2"));
    ASSERT_EQ(byName.card, 1);
    EXPECT_EQ(connectorOf(cards, byName).name, "HDMI-A-2");
    EXPECT_TRUE(byName.waiting);
}

TEST(KmsPi5, AConnectorOnAnotherCardThanTheOneAskedForIsRefused)
{
    const auto cards = loadCards("pi5-rp1");
    const std::string message = errorFor(cards, request("vc4", "DSI-1"));
    EXPECT_TRUE(OneLine(message));
    EXPECT_TRUE(HasSubstr(message, "'DSI-1'"));
    EXPECT_TRUE(HasSubstr(message, "HDMI-A-1 disconnected, HDMI-A-2 disconnected"));

    const std::string all = errorFor(cards, request("", "HDMI-A-3"));
    EXPECT_TRUE(OneLine(all));
    EXPECT_TRUE(HasSubstr(all, "HDMI-A-1 disconnected, HDMI-A-2 disconnected, DSI-1 connected"));
}

// ---------------------------------------------------------------------------------------
// QEMU bochs-drm.

TEST(KmsQemu, VirtualConnectorAndItsPreferredMode)
{
    const auto cards = loadCards("qemu-bochs");
    const KmsChoice choice = chooseOutput(cards, request());
    ASSERT_EQ(choice.card, 0);
    EXPECT_EQ(connectorOf(cards, choice).name, "Virtual-1");
    EXPECT_FALSE(choice.waiting);
    EXPECT_EQ(choice.mode, 0);
    EXPECT_EQ(chosenMode(cards, choice), "1024x768@60");

    EXPECT_EQ(chooseOutput(cards, request("bochs-drm")).card, 0);
    EXPECT_EQ(chooseOutput(cards, request("card0")).card, 0);

    const KmsChoice svga = chooseOutput(cards, request("", "Virtual-1", "800x600"));
    EXPECT_EQ(svga.mode, 12) << "the first 800x600 listed (60 Hz, before 56 Hz)";
    EXPECT_EQ(chosenMode(cards, svga), "800x600@60");
    const KmsChoice svga56 = chooseOutput(cards, request("", "", "800x600@56"));
    EXPECT_EQ(chosenMode(cards, svga56), "800x600@56");
    const KmsChoice big = chooseOutput(cards, request("", "", "1600x1200@60"));
    EXPECT_EQ(big.mode, 1);
    EXPECT_EQ(big.notes, "");

    const KmsChoice tooBig = chooseOutput(cards, request("", "", "1920x1080"));
    EXPECT_EQ(tooBig.mode, 0);
    EXPECT_TRUE(OneLine(tooBig.notes));
    EXPECT_TRUE(HasSubstr(tooBig.notes, "Virtual-1"));
    EXPECT_TRUE(HasSubstr(tooBig.notes, "using 1024x768@60"));
}

// ---------------------------------------------------------------------------------------
// No cards at all.

TEST(KmsNoCards, NothingToChooseIsNotAnError)
{
    const KmsChoice choice = chooseOutput({}, request());
    EXPECT_EQ(choice.card, -1);
    EXPECT_EQ(choice.connector, -1);
    EXPECT_EQ(choice.mode, -1);
    EXPECT_FALSE(choice.waiting);
    EXPECT_EQ(choice.notes, "");
    // A connector or mode asked for with no cards to look on: still nothing, still no throw.
    EXPECT_EQ(chooseOutput({}, request("", "", "1920x1080")).card, -1);
}

TEST(KmsNoCards, AskingForACardThatIsNotThere)
{
    const std::string message = errorFor({}, request("card1"));
    EXPECT_TRUE(OneLine(message));
    EXPECT_TRUE(HasSubstr(message, "'card1'"));
    EXPECT_TRUE(HasSubstr(message, "none"));
}

// ---------------------------------------------------------------------------------------
// parseModeRequest.

TEST(KmsParseMode, WellFormed)
{
    const auto size = parseModeRequest("1920x1080");
    ASSERT_TRUE(size.has_value());
    EXPECT_EQ(size->width, 1920);
    EXPECT_EQ(size->height, 1080);
    EXPECT_EQ(size->refreshHz, 0) << "no rate: any";

    const auto rated = parseModeRequest("1920x1080@60");
    ASSERT_TRUE(rated.has_value());
    EXPECT_EQ(rated->width, 1920);
    EXPECT_EQ(rated->height, 1080);
    EXPECT_EQ(rated->refreshHz, 60);

    const auto small = parseModeRequest("1x1@1");
    ASSERT_TRUE(small.has_value());
    EXPECT_EQ(small->width, 1);
    EXPECT_EQ(small->refreshHz, 1);
}

TEST(KmsParseMode, Malformed)
{
    for (const char* text :
         {"1920x", "x1080", "1920x1080@", "1920x1080@60Hz", "0x10", "-5x10", "", "10x0", "10x-5", "1920x1080@0",
          "1920x1080@-60", "1920X1080", " 1920x1080", "1920x1080 ", "+1920x1080", "1920x1080@60@60", "1920x1080x32",
          "1920", "x", "@", "99999999999x1080", "1920.0x1080", "1920x1080@59.94"}) {
        SCOPED_TRACE(std::string("'") + text + "'");
        EXPECT_FALSE(parseModeRequest(text).has_value());
    }
}

// ---------------------------------------------------------------------------------------
// chooseMode on its own.

TEST(KmsChooseMode, WithoutAPreferredFlagTheFirstMode)
{
    const KmsConnector connector = connectorWith({{1280, 1024, 60, false}, {1920, 1080, 60, false}, {640, 480, 60, false}});
    std::string note;
    EXPECT_EQ(chooseMode(connector, "", note), 0);
    EXPECT_EQ(note, "");
    EXPECT_EQ(chooseMode(connector, "800x600", note), 0);
    EXPECT_TRUE(OneLine(note));
    EXPECT_TRUE(HasSubstr(note, "using 1280x1024@60"));
}

TEST(KmsChooseMode, ThePreferredFlagWhereverItIs)
{
    const KmsConnector connector = connectorWith({{1280, 1024, 75, false}, {1280, 1024, 60, false}, {1920, 1080, 60, true}});
    std::string note;
    EXPECT_EQ(chooseMode(connector, "", note), 2);
    EXPECT_EQ(note, "");
    EXPECT_EQ(chooseMode(connector, "1280x1024", note), 0);
    EXPECT_EQ(chooseMode(connector, "1280x1024@60", note), 1);
    EXPECT_EQ(note, "");
    EXPECT_EQ(chooseMode(connector, "1280x1024@85", note), 2);
    EXPECT_TRUE(HasSubstr(note, "using 1920x1080@60"));

    // drm_set_preferred_mode flags every mode of the preferred size; the first one counts.
    const KmsConnector twice = connectorWith({{1280, 1024, 60, false}, {1024, 768, 60, true}, {1024, 768, 43, true}});
    std::string none;
    EXPECT_EQ(chooseMode(twice, "", none), 1);
    EXPECT_EQ(chooseMode(twice, "banana", none), 1);
}

TEST(KmsChooseMode, NoModesNoChoice)
{
    const KmsConnector connector = connectorWith({});
    std::string note;
    EXPECT_EQ(chooseMode(connector, "", note), -1);
    EXPECT_EQ(chooseMode(connector, "1920x1080", note), -1);
    EXPECT_EQ(note, "");
}

TEST(KmsChooseMode, RefreshWithinOneHertz)
{
    const KmsConnector connector = connectorWith({{1920, 1080, 60, true}, {1920, 1080, 50, false}, {1920, 1080, 24, false}});
    std::string note;
    EXPECT_EQ(chooseMode(connector, "1920x1080@61", note), 0);
    EXPECT_EQ(chooseMode(connector, "1920x1080@49", note), 1);
    EXPECT_EQ(chooseMode(connector, "1920x1080@25", note), 2);
    EXPECT_EQ(note, "");
    EXPECT_EQ(chooseMode(connector, "1920x1080@30", note), 0);
    EXPECT_TRUE(HasSubstr(note, "'1920x1080@30'"));
}

// ---------------------------------------------------------------------------------------
// describe.

TEST(KmsDescribe, Statuses)
{
    EXPECT_EQ(describe(ConnectorStatus::Connected), "connected");
    EXPECT_EQ(describe(ConnectorStatus::Disconnected), "disconnected");
    EXPECT_EQ(describe(ConnectorStatus::Unknown), "unknown");
}

TEST(KmsDescribe, Modes)
{
    EXPECT_EQ(describe(KmsMode{1920, 1080, 60, true}), "1920x1080@60");
    EXPECT_EQ(describe(KmsMode{720, 576, 50, false}), "720x576@50");
    EXPECT_EQ(describe(KmsMode{3840, 2160, 30, false}), "3840x2160@30");
    // What describe writes, parseModeRequest reads back.
    const auto back = parseModeRequest(describe(KmsMode{1280, 720, 50, false}));
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(back->width, 1280);
    EXPECT_EQ(back->height, 720);
    EXPECT_EQ(back->refreshHz, 50);
}

}  // namespace
}  // namespace spheremap
