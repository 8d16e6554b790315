// check's look at the cards (platform/displays.cpp, checkKmsSettings) against the fake card
// of tests/fake_kms.hpp: HDMI-A-1, connected, 1920x1080@60 (preferred) and 1280x720@60.
// A card, connector or mode the settings name that is not there is an error naming what
// is (a mode: the one used instead); a rate within 1 Hz a warning; defaults say nothing.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "displays.hpp"
#include "fake_kms.hpp"

using namespace spheremap;

namespace {

struct Said {
    std::vector<std::string> problems, notes;
};

Said check(fake::Kms& kms, const KmsSettings& asked)
{
    Said said;
    Settings settings;
    settings.kms = asked;
    checkKmsSettings(settings, [&](const std::string& line) { said.problems.push_back(line); },
                     [&](const std::string& line) { said.notes.push_back(line); });
    kms.injecting = false;
    EXPECT_TRUE(kms.live.empty()) << "check left " << kms.live.size() << " handles held";
    EXPECT_TRUE(kms.fds.empty()) << "check left " << kms.fds.size() << " descriptors open";
    return said;
}

}  // namespace

TEST(KmsCheck, TheBuiltInChoiceSaysNothing)
{
    fake::Kms kms;
    const Said said = check(kms, {});
    EXPECT_TRUE(said.problems.empty()) << said.problems[0];
    EXPECT_TRUE(said.notes.empty()) << said.notes[0];
}

TEST(KmsCheck, AConnectorThatIsNotThereIsAnErrorNamingThoseThatAre)
{
    fake::Kms kms;
    KmsSettings asked;
    asked.connector = "HDMI-A-9";
    const Said said = check(kms, asked);
    ASSERT_EQ(said.problems.size(), 1u);
    EXPECT_NE(said.problems[0].find("kms.connector 'HDMI-A-9'"), std::string::npos) << said.problems[0];
    EXPECT_NE(said.problems[0].find("HDMI-A-1"), std::string::npos) << said.problems[0];
}

TEST(KmsCheck, ACardThatIsNotThereIsAnError)
{
    fake::Kms kms;
    KmsSettings asked;
    asked.card = "card7";
    const Said said = check(kms, asked);
    ASSERT_EQ(said.problems.size(), 1u);
    EXPECT_NE(said.problems[0].find("kms.card 'card7'"), std::string::npos) << said.problems[0];
    EXPECT_NE(said.problems[0].find("/dev/dri/card0"), std::string::npos) << said.problems[0];
}

TEST(KmsCheck, AModeNotOfferedIsAnErrorNamingTheOneUsedInstead)
{
    fake::Kms kms;
    KmsSettings asked;
    asked.mode = "1920x1080@75";
    const Said said = check(kms, asked);
    EXPECT_TRUE(said.notes.empty()) << said.notes[0];
    ASSERT_EQ(said.problems.size(), 1u);
    EXPECT_NE(said.problems[0].find("'1920x1080@75' is not offered by HDMI-A-1"), std::string::npos) << said.problems[0];
    EXPECT_NE(said.problems[0].find("using 1920x1080@60"), std::string::npos) << said.problems[0];
    asked.mode = "1280x720";
    const Said offered = check(kms, asked);
    EXPECT_TRUE(offered.problems.empty()) << offered.problems[0];
    EXPECT_TRUE(offered.notes.empty()) << offered.notes[0];
}

// The show takes a rate within 1 Hz (59.94 Hz is written 59 or 60), so check does not
// fail such a file; it says which mode that is.
TEST(KmsCheck, ARateWithinOneHertzIsAWarningNamingTheModeShown)
{
    fake::Kms kms;
    KmsSettings asked;
    asked.mode = "1920x1080@61";
    const Said said = check(kms, asked);
    EXPECT_TRUE(said.problems.empty()) << said.problems[0];
    ASSERT_EQ(said.notes.size(), 1u);
    EXPECT_NE(said.notes[0].find("kms.mode '1920x1080@61': HDMI-A-1 offers 1920x1080@60"), std::string::npos) << said.notes[0];
    asked.mode = "1920x1080@60";
    EXPECT_TRUE(check(kms, asked).notes.empty());
}

TEST(KmsCheck, NothingPluggedInIsAWarning)
{
    fake::Kms kms;
    kms.plugged = false;
    const Said said = check(kms, {});
    EXPECT_TRUE(said.problems.empty()) << said.problems[0];
    ASSERT_EQ(said.notes.size(), 1u);
    EXPECT_NE(said.notes[0].find("nothing is plugged into HDMI-A-1 on /dev/dri/card0 yet"), std::string::npos) << said.notes[0];
}

TEST(KmsCheck, ACardThatCannotBeOpenedIsAWarning)
{
    fake::Kms kms;
    kms.failStep = "open /dev/dri/card0";
    KmsSettings asked;
    asked.connector = "HDMI-A-1";
    const Said said = check(kms, asked);
    EXPECT_TRUE(kms.injected) << "the card was never opened";
    EXPECT_TRUE(said.problems.empty()) << said.problems[0];
    ASSERT_EQ(said.notes.size(), 2u);
    EXPECT_NE(said.notes[0].find("/dev/dri/card0"), std::string::npos) << said.notes[0];
    EXPECT_NE(said.notes[0].find("video"), std::string::npos) << said.notes[0];
    EXPECT_NE(said.notes[1].find("not checked"), std::string::npos) << said.notes[1];
}
