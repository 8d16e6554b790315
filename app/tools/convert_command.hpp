// `spheremap convert` (world/convert.hpp does the converting) and its bench case.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "world_files.hpp"

namespace CLI {
class App;
}

namespace spheremap {

// The command: converts each input (or the six faces) and prints one summary line per map.
struct ConvertRequest {
    std::vector<std::string> inputs;
    std::string output;
    std::string layout = "auto";
    std::string exposure = "auto";
    std::optional<std::string> ball;  // "X,Y,R" in photo pixels
    ConvertOptions options;
};
void addConvertOptions(CLI::App& command, ConvertRequest& request);
int runConvert(const ConvertRequest& request);
// The generated HDR test panorama (equirectangular): a sky, a sun 10^4 times as bright,
// coloured blocks on the horizon and a fine checkered ground; the bench's and the README's.
FloatImage testPanorama(int width, int height);
// Writes testPanorama(width, height): HDR/EXR as is; PNG a preview, a quarter of the side,
// through the tone curve.
void writeTestPanorama(const std::filesystem::path& path, int width, int height);
// The bench case: a generated 4096x2048 HDR panorama to 1024^2 sharp + rough PNGs; prints
// "first-frame" and "median-ms" (the whole conversion, from reading to written files).
int benchConvertCase();

}  // namespace spheremap
