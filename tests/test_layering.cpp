// The layers of app/ (docs/architecture.md): the build refuses an include across a layer
// that is not declared, and no chain of includes runs back to where it started.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace {

namespace fs = std::filesystem;
const fs::path kApp = fs::path(SPHEREMAP_TESTS) / "../app";

struct Compiled {
    bool ok = false;
    std::string errors;
};

// Compiles a file holding one include with the image module's include directories.
Compiled compileWithImageModule(const std::string& header)
{
    char folder[] = "/tmp/spheremap-layering-XXXXXX";
    if (!mkdtemp(folder)) return {false, "mkdtemp failed"};
    const fs::path probe = fs::path(folder) / "probe.cpp", log = fs::path(folder) / "errors.txt";
    std::ofstream(probe) << "#include \"" << header << "\"\n";
    std::string command = std::string(SPHEREMAP_CXX) + " -std=c++20 -fsyntax-only";
    std::stringstream dirs(SPHEREMAP_IMAGE_MODULE_INCLUDES);  // ':'-separated
    for (std::string dir; std::getline(dirs, dir, ':');)
        if (!dir.empty()) command += " -I'" + dir + "'";
    command += " '" + probe.string() + "' 2>'" + log.string() + "'";
    Compiled result;
    result.ok = std::system(command.c_str()) == 0;
    std::ifstream in(log);
    result.errors.assign(std::istreambuf_iterator<char>(in), {});
    fs::remove_all(folder);
    return result;
}

TEST(Layering, AModuleSeesItsOwnHeadersAndNotThoseAboveIt)
{
    const Compiled own = compileWithImageModule("image.hpp");
    EXPECT_TRUE(own.ok) << own.errors;
    // The stage is three layers above the images: nothing declares that the image module may see it.
    const Compiled above = compileWithImageModule("stage.hpp");
    EXPECT_FALSE(above.ok) << "a file of the image module could include stage.hpp";
    EXPECT_NE(above.errors.find("stage.hpp: No such file"), std::string::npos) << above.errors;
}

// app/'s include graph, one node per file stem (a header and its source are one).
std::map<std::string, std::set<std::string>> includeGraph()
{
    std::map<std::string, std::set<std::string>> graph;
    for (const auto& entry : fs::recursive_directory_iterator(kApp)) {
        const fs::path& path = entry.path();
        if (path.extension() == ".hpp" || path.extension() == ".cpp") graph[path.stem().string()];
    }
    const std::regex include(R"re(^#include "([^"]+)\.hpp")re");
    for (const auto& entry : fs::recursive_directory_iterator(kApp)) {
        const fs::path& path = entry.path();
        if (path.extension() != ".hpp" && path.extension() != ".cpp") continue;
        std::ifstream in(path);
        for (std::string line; std::getline(in, line);) {
            std::smatch m;
            if (std::regex_search(line, m, include) && graph.count(m[1]) && m[1] != path.stem().string())
                graph[path.stem().string()].insert(m[1]);
        }
    }
    return graph;
}

// A chain of includes from `start` back to it, or none.
std::vector<std::string> loopThrough(const std::map<std::string, std::set<std::string>>& graph, const std::string& start)
{
    std::vector<std::pair<std::string, std::vector<std::string>>> stack{{start, {start}}};
    std::set<std::string> seen;
    while (!stack.empty()) {
        auto [node, chain] = stack.back();
        stack.pop_back();
        for (const std::string& next : graph.at(node)) {
            if (next == start) {
                chain.push_back(start);
                return chain;
            }
            if (seen.insert(next).second) {
                std::vector<std::string> longer = chain;
                longer.push_back(next);
                stack.emplace_back(next, longer);
            }
        }
    }
    return {};
}

TEST(Layering, NoIncludeRunsBackUp)
{
    const auto graph = includeGraph();
    ASSERT_GT(graph.size(), 50u) << "found too few files under " << kApp;
    for (const auto& [stem, includes] : graph) {
        const std::vector<std::string> loop = loopThrough(graph, stem);
        std::string said;
        for (const std::string& step : loop) said += (said.empty() ? "" : " -> ") + step;
        EXPECT_TRUE(loop.empty()) << "includes run in a loop: " << said;
    }
}

// The check above can see a loop: two files of a made-up graph that include each other.
TEST(Layering, TheLoopCheckSeesALoop)
{
    const std::map<std::string, std::set<std::string>> graph{{"a", {"b"}}, {"b", {"c"}}, {"c", {"a"}}, {"d", {"a"}}};
    EXPECT_EQ(loopThrough(graph, "a"), (std::vector<std::string>{"a", "b", "c", "a"}));
    EXPECT_TRUE(loopThrough(graph, "d").empty());
}

}  // namespace
