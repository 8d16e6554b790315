// Inside the OpenImageIO module (image_oiio.cpp): reading split where the header has been
// checked, so the fuzz target fuzz_image_header can take bytes in memory through the same
// header check and pixel budget that every decode goes through.
#pragma once

#include <memory>
#include <string>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "errors.hpp"
#include "pixels.hpp"

namespace spheremap::oiio {

// Opens `name` (read through `proxy` when one is given, e.g. bytes in memory) and checks the
// header against the budget before any pixel is read: sides, pixel count for how the format
// reads, channels, depth. Throws InputError naming `name`.
std::unique_ptr<OIIO::ImageInput> openChecked(const std::string& name, OIIO::Filesystem::IOProxy* proxy = nullptr);

// Decodes what openChecked accepted: reduced to kMaxDecodedSide while it is read where the
// format allows, RGBA8 bottom-up. Throws InputError naming `name`.
Image decodeChecked(const std::string& name, OIIO::ImageInput& input);

}  // namespace spheremap::oiio
