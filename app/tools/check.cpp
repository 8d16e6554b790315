#include "check.hpp"

#include <string>
#include <vector>

#include "decoder.hpp"
#include "stage.hpp"
#include "settings.hpp"

namespace spheremap {

int runCheck(const std::filesystem::path& config, bool configGiven, const OpenInputs& openInputs, std::ostream& out)
{
    std::error_code ignored;
    if (!configGiven && !std::filesystem::exists(config, ignored)) {
        out << config.string() << ": no settings file here (the spheremap package installs it); check --config FILE "
            << "checks another\n";
        return 1;
    }
    std::vector<std::string> problems;
    Settings settings;
    try {
        for (const auto& mistake : loadSettingsFile(config, settings)) problems.push_back(mistake.what);
    } catch (const InputError& e) {
        out << e.what() << "\n" << config.string() << ": cannot be used; nothing else checked\n";
        return 1;
    }

    const auto assets = findAssets(settings.assets);
    if (assets.empty() && settings.environments.empty())
        problems.push_back("no default maps found (set scene.assets, or install the spheremap package's assets)");
    else
        // Read as the show reads them (a panorama decoded and converted): what it would say
        // is each problem, with what it would show instead.
        for (const EnvironmentSource& source : environmentSources(settings, assets))
            loadEnvironment(source, [&](const std::string& line) { problems.push_back("environment '" + source.name + "': " + line); });
    if (!settings.mask.empty() || !assets.empty())
        loadMask(settings.mask.empty() ? assets / "mask.png" : settings.mask,
                 [&](const std::string& line) { problems.push_back("scene.mask: " + line); });
    if (!isProceduralMesh(settings.mesh)) {
        try {
            loadNamedMeshAtArmsLength(settings.mesh);
        } catch (const InputError& e) {
            problems.push_back(std::string("scene.mesh: ") + e.what());
        }
    }

    // The inputs as the kiosk opens them, less the terminal (it would take this one).
    Settings inputs = settings;
    std::erase_if(inputs.input.buttons, [](const ButtonConfig& b) { return b.input.rfind("tty:", 0) == 0; });
    if (openInputs) {
        const auto sources = openInputs(inputs, [&](const std::string& line) { problems.push_back("inputs: " + line); });
    }

    for (const auto& problem : problems) out << problem << "\n";
    out << config.string() << ": "
        << (problems.empty() ? std::string("no problems")
                             : std::to_string(problems.size()) + (problems.size() == 1 ? " problem" : " problems"))
        << "\n";
    return problems.empty() ? 0 : 1;
}

}  // namespace spheremap
