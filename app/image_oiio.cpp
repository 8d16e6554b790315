// The OpenImageIO module: every image read or written goes through here (see
// image_codec.hpp for why it is a module of its own).
#include "image_codec.hpp"

#include <algorithm>
#include <cmath>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <sys/mman.h>
#include <unistd.h>

namespace spheremap {

namespace OIIO = OIIO_NAMESPACE;

namespace {

// OpenImageIO 2.4's PNG reader leaves libpng's default error handler in place, which
// prints "libpng error: ..." to stderr on a bad file; our own one-line message says it
// better. While an image is read, stderr goes to a scratch memfd that is then dropped.
class QuietStderr {
public:
    QuietStderr() : saved_(dup(STDERR_FILENO)), scratch_(memfd_create("spheremap-stderr", MFD_CLOEXEC))
    {
        if (saved_ >= 0 && scratch_ >= 0) dup2(scratch_, STDERR_FILENO);
    }
    ~QuietStderr()
    {
        if (saved_ >= 0 && scratch_ >= 0) dup2(saved_, STDERR_FILENO);
        if (saved_ >= 0) close(saved_);
        if (scratch_ >= 0) close(scratch_);
    }
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;

private:
    int saved_;
    int scratch_;
};

std::string firstLine(std::string text)
{
    const auto end = text.find('\n');
    if (end != std::string::npos) text.resize(end);
    return text.empty() ? "unknown error" : text;
}

// ImageBuf (top-down, any channel count) -> Image (RGBA8, bottom-up).
Image toImage(const OIIO::ImageBuf& source)
{
    const OIIO::ImageSpec& spec = source.spec();
    OIIO::ImageBuf rgba;
    if (spec.nchannels >= 3) {
        const int order[] = {0, 1, 2, spec.nchannels >= 4 ? 3 : -1};
        const float fill[] = {0, 0, 0, 1};
        rgba = OIIO::ImageBufAlgo::channels(source, 4, order, fill);
    } else {  // gray or gray + alpha
        const int order[] = {0, 0, 0, spec.nchannels == 2 ? 1 : -1};
        const float fill[] = {0, 0, 0, 1};
        rgba = OIIO::ImageBufAlgo::channels(source, 4, order, fill);
    }
    if (spec.format.is_floating_point()) {
        // HDR and EXR are linear light: clamp, then encode to sRGB like the 8-bit maps.
        rgba = OIIO::ImageBufAlgo::clamp(rgba, 0.0f, 1.0f);
        OIIO::ImageBufAlgo::colorconvert(rgba, rgba, "linear", "sRGB");
    }
    Image image(spec.width, spec.height);
    const auto rowBytes = OIIO::stride_t(image.width) * 4;
    // Negative y stride: write the last row first, so rows come out bottom-up.
    rgba.get_pixels(OIIO::ROI(0, image.width, 0, image.height, 0, 1, 0, 4), OIIO::TypeDesc::UINT8,
                    image.pixel(0, image.height - 1), OIIO::AutoStride, -rowBytes);
    return image;
}

Image load(const std::string& name)
{
    const QuietStderr quiet;
    auto input = OIIO::ImageInput::open(name);
    if (!input)
        throw InputError(name + ": cannot read image: " + firstLine(OIIO::geterror()) +
                         " (use a PNG, JPEG, EXR, HDR or TIFF file)");
    const OIIO::ImageSpec spec = input->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
        throw InputError(name + ": image has no pixels (" + std::to_string(spec.width) + "x" +
                         std::to_string(spec.height) + ")");
    const bool isFloat = spec.format.is_floating_point();
    OIIO::ImageBuf buffer(OIIO::ImageSpec(spec.width, spec.height, spec.nchannels,
                                          isFloat ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8));
    if (!input->read_image(0, 0, 0, spec.nchannels, buffer.spec().format, buffer.localpixels()))
        throw InputError(name + ": image data is damaged or truncated: " +
                         firstLine(input->geterror()) + " (re-export the file)");
    return toImage(buffer);
}

void write(const std::string& name, const Image& image)
{
    auto output = OIIO::ImageOutput::create(name);
    const OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
    if (!output || !output->open(name, spec))
        throw InputError(name + ": cannot write image: " + firstLine(OIIO::geterror()) +
                         " (check the folder exists and is writable)");
    const auto rowBytes = OIIO::stride_t(image.width) * 4;
    const bool ok = output->write_image(OIIO::TypeDesc::UINT8, image.pixel(0, image.height - 1),
                                        OIIO::AutoStride, -rowBytes);
    if (!ok || !output->close())
        throw InputError(name + ": cannot write image: " + firstLine(output->geterror()));
}

// The codec's functions report errors as strings: nothing throws across the module edge.
template <typename F>
bool guarded(std::string& error, F&& f)
{
    try {
        f();
        return true;
    } catch (const std::exception& e) {
        error = e.what();
        return false;
    }
}

const ImageCodec kCodec{
    [](const std::string& path, Image& out, std::string& error) { return guarded(error, [&] { out = load(path); }); },
    [](const std::string& path, const Image& image, std::string& error) {
        return guarded(error, [&] { write(path, image); });
    },
    [](int threads) {
        OIIO::attribute("threads", threads);
        OIIO::attribute("exr_threads", threads);
    },
};

}  // namespace

}  // namespace spheremap

extern "C" __attribute__((visibility("default"))) const spheremap::ImageCodec* spheremap_image_codec()
{
    return &spheremap::kCodec;
}
