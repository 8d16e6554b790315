// The OpenImageIO module: every image read or written goes through here (see
// image_codec.hpp for why it is a module of its own).
#include "image_oiio.hpp"

#include "image_codec.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <type_traits>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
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

// What a decode may cost, judged from the header before any pixel is read. Readers that
// go row by row (JPEG, scanline TIFF and EXR, HDR) hold one row at a time, so they may
// take bigger files; the others (PNG in OpenImageIO 2.4, tiled files) buffer the whole
// image first.
constexpr std::int64_t kMaxSide = 32768;
constexpr std::int64_t kMaxRowByRowPixels = std::int64_t(16384) * 16384;
constexpr std::int64_t kMaxBufferedPixels = std::int64_t(8192) * 8192;
// A map needs RGBA at most; a file with many more channels (render passes) costs them all.
constexpr int kMaxChannels = 16;

bool readsRowByRow(const OIIO::ImageInput& input, const OIIO::ImageSpec& spec)
{
    const std::string format = input.format_name();
    return spec.tile_width == 0 && (format == "jpeg" || format == "tiff" || format == "openexr" || format == "hdr");
}

// OpenEXR 3.1 (Debian 12's) acts on a header before anything checks it, and the fuzzer
// found two ways in which a few hundred bytes cost the decoder gigabytes: it makes room for
// an attribute at the size the file declares before reading it (250 bytes declaring a
// 1.7 GB string), and it allocates its tile buffers at the tile size the file declares
// (490 bytes: 4x25 million pixel tiles for an 8x8 image, 3 GB at open). So an attribute
// that runs past the end of the file is refused first, and so are tiles bigger than the
// image (beyond a generous 4096) or than this kiosk decodes. `head`: the file's first
// bytes; `fileSize`: all of it.
void refuseDamagedExrHeader(const std::string& name, const std::vector<unsigned char>& head, std::uint64_t fileSize)
{
    if (head.size() < 8 || head[0] != 0x76 || head[1] != 0x2f || head[2] != 0x31 || head[3] != 0x01) return;
    const std::string damaged = name + ": damaged OpenEXR file: ";
    const auto int32At = [&](std::size_t pos) {
        return std::int32_t(std::uint32_t(head[pos]) | std::uint32_t(head[pos + 1]) << 8 |
                            std::uint32_t(head[pos + 2]) << 16 | std::uint32_t(head[pos + 3]) << 24);
    };
    // The attributes by their declared sizes: none may run past the end of the file.
    const bool multipart = head[5] & 0x10;  // the version field's bit 12: headers one after another
    for (std::size_t at = 8; at < head.size();) {
        const auto word = [&] {  // a NUL-terminated name, or "" at the end of the bytes read
            const std::size_t start = at;
            while (at < head.size() && head[at] != 0) ++at;
            if (at >= head.size()) return std::string();
            return std::string(head.begin() + std::ptrdiff_t(start), head.begin() + std::ptrdiff_t(at++));
        };
        const std::string attribute = word();
        if (attribute.empty()) {  // a header's end (or the bytes read ran out)
            if (!multipart || at >= head.size() || head[at] == 0) break;
            continue;
        }
        const std::string type = word();
        if (type.empty() || at + 4 > head.size()) break;
        const std::int32_t size = int32At(at);
        at += 4;
        if (size < 0 || at + std::uint64_t(size) > fileSize)
            throw InputError(damaged + "its header's '" + attribute + "' says " + std::to_string(size) +
                             " bytes, and the file has " + std::to_string(fileSize) + " (export it again)");
        at += std::size_t(size);
    }
    // The data windows and tile sizes, found by search rather than by that walk: OpenEXR
    // reads some values (a channel list) by their own structure, not by the size they
    // declare, so a walk by sizes can lose step where OpenEXR does not (a channel list one
    // byte longer than it said hid 4x25 million pixel tiles from it). The largest window
    // stands for every part's.
    const auto found = [&](const std::string& tag, std::size_t valueBytes, const auto& use) {
        for (auto at = std::search(head.begin(), head.end(), tag.begin(), tag.end()); at != head.end();
             at = std::search(at + 1, head.end(), tag.begin(), tag.end())) {
            const std::size_t value = std::size_t(at - head.begin()) + tag.size();
            if (value + valueBytes <= head.size()) use(value);
        }
    };
    using namespace std::string_literals;
    std::int64_t width = 0, height = 0;
    found("dataWindow\0box2i\0\x10\0\0\0"s, 16, [&](std::size_t at) {
        width = std::max(width, std::int64_t(int32At(at + 8)) - int32At(at) + 1);
        height = std::max(height, std::int64_t(int32At(at + 12)) - int32At(at + 4) + 1);
    });
    found("tiles\0tiledesc\0\x09\0\0\0"s, 8, [&](std::size_t at) {
        const std::int64_t tileWidth = std::uint32_t(int32At(at)), tileHeight = std::uint32_t(int32At(at + 4));
        const std::string tiles = std::to_string(tileWidth) + "x" + std::to_string(tileHeight);
        if (tileWidth > std::max<std::int64_t>(width, 4096) || tileHeight > std::max<std::int64_t>(height, 4096))
            throw InputError(damaged + "its tiles are " + tiles + " pixels, for an image of " + std::to_string(width) + "x" +
                             std::to_string(height) + " (export it again)");
        if (tileWidth * tileHeight > kMaxBufferedPixels)
            throw InputError(name + ": its tiles are " + tiles + " pixels, more than this kiosk decodes (save it with "
                             "smaller tiles, or as scanlines)");
    });
}

// The first bytes of the file (through `proxy` when there is one) and its size.
void refuseDamagedHeaders(const std::string& name, OIIO::Filesystem::IOProxy* proxy)
{
    constexpr std::size_t kHead = 64 * 1024;  // headers are a few hundred bytes
    std::vector<unsigned char> head(kHead);
    std::uint64_t size = 0;
    if (proxy) {
        size = proxy->size();
        head.resize(proxy->pread(head.data(), head.size(), 0));
    } else {
        FILE* file = std::fopen(name.c_str(), "rb");
        if (!file) return;  // OpenImageIO says why
        head.resize(std::fread(head.data(), 1, head.size(), file));
        std::fseek(file, 0, SEEK_END);
        size = std::uint64_t(std::max(0L, std::ftell(file)));
        std::fclose(file);
    }
    refuseDamagedExrHeader(name, head, size);
}

void checkBudget(const std::string& name, const OIIO::ImageInput& input, const OIIO::ImageSpec& spec)
{
    const std::string size = std::to_string(spec.width) + "x" + std::to_string(spec.height);
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
        throw InputError(name + ": image has no pixels (" + size + ")");
    const bool rowByRow = readsRowByRow(input, spec);
    const std::int64_t budget = rowByRow ? kMaxRowByRowPixels : kMaxBufferedPixels;
    if (spec.width > kMaxSide || spec.height > kMaxSide || std::int64_t(spec.width) * spec.height > budget)
        throw InputError(name + ": image is " + size + ", more than this kiosk decodes (" +
                         std::to_string(budget / 1000000) + " megapixels as " + input.format_name() +
                         "); scale it to " + std::to_string(kMaxDecodedSide) + " pixels or less on its longer side");
    if (spec.deep) throw InputError(name + ": deep images are not supported (flatten it and save as PNG or JPEG)");
    // A volume would be read into a buffer for one slice.
    if (spec.depth != 1 || spec.z != 0)
        throw InputError(name + ": image is a volume of " + std::to_string(spec.depth) +
                         " slices, not a picture (save one slice as PNG or JPEG)");
    if (spec.nchannels > kMaxChannels)
        throw InputError(name + ": image has " + std::to_string(spec.nchannels) + " channels, more than " +
                         std::to_string(kMaxChannels) + " (save it as RGB or RGBA)");
}

// Reads one row at a time and averages factor x factor blocks as it goes, so memory is
// one source row plus the (already reduced) result. T: uint8_t or float samples.
template <typename T, typename Sum>
OIIO::ImageBuf readReduced(const std::string& name, OIIO::ImageInput& input, const OIIO::ImageSpec& spec, int factor)
{
    const int width = (spec.width + factor - 1) / factor, height = (spec.height + factor - 1) / factor;
    const int channels = spec.nchannels;
    const OIIO::TypeDesc type = OIIO::TypeDescFromC<T>::value();
    OIIO::ImageBuf out(OIIO::ImageSpec(width, height, channels, type));
    std::vector<T> row(std::size_t(spec.width) * channels), reduced(std::size_t(width) * channels);
    std::vector<Sum> sum(std::size_t(width) * channels, Sum(0));
    for (int y = 0; y < spec.height; ++y) {
        if (!input.read_scanline(spec.y + y, spec.z, type, row.data()))
            throw InputError(name + ": image data is damaged or truncated: " + firstLine(input.geterror()) +
                             " (re-export the file)");
        const T* in = row.data();
        for (int ox = 0, x = 0; ox < width; ++ox) {
            Sum* total = &sum[std::size_t(ox) * channels];
            for (int k = 0; k < factor && x < spec.width; ++k, ++x)
                for (int c = 0; c < channels; ++c) total[c] += *in++;
        }
        if ((y + 1) % factor != 0 && y + 1 != spec.height) continue;
        const int rows = y % factor + 1;
        for (int ox = 0; ox < width; ++ox) {
            const Sum count = Sum(rows * std::min(factor, spec.width - ox * factor));
            for (int c = 0; c < channels; ++c) {
                const std::size_t at = std::size_t(ox) * channels + c;
                reduced[at] = std::is_floating_point_v<T> ? T(sum[at] / count) : T((sum[at] + count / 2) / count);
            }
        }
        out.set_pixels(OIIO::ROI(0, width, y / factor, y / factor + 1, 0, 1, 0, channels), type, reduced.data());
        std::fill(sum.begin(), sum.end(), Sum(0));
    }
    return out;
}

Image load(const std::string& name)
{
    const QuietStderr quiet;
    auto input = oiio::openChecked(name);
    return oiio::decodeChecked(name, *input);
}

// The same checks and reduction as load(), kept in float and unclamped: HDR stays linear
// light for app/convert*.cpp, which does its own exposure and tone curve.
FloatImage loadFloat(const std::string& name)
{
    const QuietStderr quiet;
    auto input = oiio::openChecked(name);
    const OIIO::ImageSpec spec = input->spec();
    const int factor = (std::max(spec.width, spec.height) + kMaxDecodedSide - 1) / kMaxDecodedSide;
    const bool rowByRow = readsRowByRow(*input, spec);
    if (factor == 1 && spec.nchannels == 3) {  // RGB at its size (most HDR and EXR): read straight in, flipped
        FloatImage image;
        image.width = spec.width, image.height = spec.height, image.hdr = spec.format.is_floating_point();
        image.rgb.resize(std::size_t(image.width) * image.height * 3);
        const auto rowStride = OIIO::stride_t(image.width) * 3 * OIIO::stride_t(sizeof(float));
        if (!input->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, &image.rgb[std::size_t(image.height - 1) * image.width * 3],
                               OIIO::AutoStride, -rowStride) ||
            input->has_error())
            throw InputError(name + ": image data is damaged or truncated: " + firstLine(input->geterror()) +
                             " (re-export the file)");
        return image;
    }
    OIIO::ImageBuf buffer;
    if (factor > 1 && rowByRow) {
        buffer = readReduced<float, double>(name, *input, spec, factor);
    } else {
        buffer.reset(OIIO::ImageSpec(spec.width, spec.height, spec.nchannels, OIIO::TypeDesc::FLOAT));
        if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, buffer.localpixels()))
            throw InputError(name + ": image data is damaged or truncated: " + firstLine(input->geterror()) +
                             " (re-export the file)");
    }
    if (input->has_error())
        throw InputError(name + ": image data is damaged or truncated: " + firstLine(input->geterror()) +
                         " (re-export the file)");
    if (factor > 1 && !rowByRow)
        buffer = OIIO::ImageBufAlgo::resize(buffer, "box", 0.0f,
                                            OIIO::ROI(0, (spec.width + factor - 1) / factor, 0,
                                                      (spec.height + factor - 1) / factor, 0, 1, 0, spec.nchannels));
    FloatImage image;
    image.width = buffer.spec().width;
    image.height = buffer.spec().height;
    image.hdr = spec.format.is_floating_point();
    image.rgb.resize(std::size_t(image.width) * image.height * 3);
    const auto rowStride = OIIO::stride_t(image.width) * 3 * OIIO::stride_t(sizeof(float));
    float* lastRow = &image.rgb[std::size_t(image.height - 1) * image.width * 3];
    const OIIO::ROI roi(0, image.width, 0, image.height, 0, 1, 0, 3);
    if (buffer.spec().nchannels == 3) {  // RGB already (HDR, most EXR): one copy, flipped
        buffer.get_pixels(roi, OIIO::TypeDesc::FLOAT, lastRow, OIIO::AutoStride, -rowStride);
    } else {
        const int order[] = {0, spec.nchannels >= 3 ? 1 : 0, spec.nchannels >= 3 ? 2 : 0};
        const float fill[] = {0, 0, 0};
        OIIO::ImageBufAlgo::channels(buffer, 3, order, fill).get_pixels(roi, OIIO::TypeDesc::FLOAT, lastRow, OIIO::AutoStride,
                                                                         -rowStride);
    }
    return image;
}

// The file's bytes, in the format `name`'s extension says: made in memory, so the caller
// writes them with every error checked (app/core/whole_file.hpp), which OpenImageIO's own file
// writers do not all do (a full disk left a truncated PNG and no error).
template <typename Pixels>
std::vector<unsigned char> encodeAs(const std::string& name, const OIIO::ImageSpec& spec, const Pixels* lastRow,
                                    OIIO::stride_t rowBytes)
{
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput memory(bytes);
    auto output = OIIO::ImageOutput::create(name);
    if (!output || !output->set_ioproxy(&memory) || !output->open(name, spec))
        throw InputError(name + ": cannot write image: " + firstLine(output ? output->geterror() : OIIO::geterror()) +
                         " (choose a .png, .jpg, .exr or .tif name)");
    // Negative y stride: the last row first, so the rows come out top-down as files store them.
    const bool ok = output->write_image(spec.format, lastRow, OIIO::AutoStride, -rowBytes);
    if (!ok || !output->close()) throw InputError(name + ": cannot write image: " + firstLine(output->geterror()));
    return bytes;
}

std::vector<unsigned char> encode(const std::string& name, const Image& image)
{
    return encodeAs(name, OIIO::ImageSpec(image.width, image.height, 4, OIIO::TypeDesc::UINT8),
                    image.pixel(0, image.height - 1), OIIO::stride_t(image.width) * 4);
}

std::vector<unsigned char> encodeFloat(const std::string& name, const FloatImage& image)
{
    return encodeAs(name, OIIO::ImageSpec(image.width, image.height, 3, OIIO::TypeDesc::FLOAT),
                    &image.rgb[std::size_t(image.height - 1) * image.width * 3],
                    OIIO::stride_t(image.width) * 3 * OIIO::stride_t(sizeof(float)));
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
    [](const std::string& name, const Image& image, std::vector<unsigned char>& bytes, std::string& error) {
        return guarded(error, [&] { bytes = encode(name, image); });
    },
    [](int threads) {
        OIIO::attribute("threads", threads);
        OIIO::attribute("exr_threads", threads);
    },
    [](const std::string& path, FloatImage& out, std::string& error) {
        return guarded(error, [&] { out = loadFloat(path); });
    },
    [](const std::string& name, const FloatImage& image, std::vector<unsigned char>& bytes, std::string& error) {
        return guarded(error, [&] { bytes = encodeFloat(name, image); });
    },
};

}  // namespace

namespace oiio {

std::unique_ptr<OIIO::ImageInput> openChecked(const std::string& name, OIIO::Filesystem::IOProxy* proxy)
{
    refuseDamagedHeaders(name, proxy);
    auto input = OIIO::ImageInput::open(name, nullptr, proxy);
    if (!input)
        throw InputError(name + ": cannot read image: " + firstLine(OIIO::geterror()) +
                         " (use a PNG, JPEG, EXR, HDR or TIFF file)");
    checkBudget(name, *input, input->spec());
    return input;
}

Image decodeChecked(const std::string& name, OIIO::ImageInput& input)
{
    const OIIO::ImageSpec spec = input.spec();
    // Larger than a GPU here shows: reduced while reading, by a whole factor.
    const int longer = std::max(spec.width, spec.height);
    const int factor = (longer + kMaxDecodedSide - 1) / kMaxDecodedSide;
    OIIO::ImageBuf buffer;
    if (factor > 1 && readsRowByRow(input, spec)) {
        buffer = spec.format.is_floating_point() ? readReduced<float, double>(name, input, spec, factor)
                                                 : readReduced<std::uint8_t, std::uint32_t>(name, input, spec, factor);
    } else {
        const bool isFloat = spec.format.is_floating_point();
        buffer.reset(OIIO::ImageSpec(spec.width, spec.height, spec.nchannels, isFloat ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8));
        if (!input.read_image(0, 0, 0, spec.nchannels, buffer.spec().format, buffer.localpixels()))
            throw InputError(name + ": image data is damaged or truncated: " + firstLine(input.geterror()) +
                             " (re-export the file)");
    }
    // A reader that pads a truncated file says so only as an error left behind.
    if (input.has_error())
        throw InputError(name + ": image data is damaged or truncated: " + firstLine(input.geterror()) +
                         " (re-export the file)");
    if (factor > 1 && !readsRowByRow(input, spec)) {  // read whole (within the budget), then reduced
        const OIIO::ROI reduced(0, (spec.width + factor - 1) / factor, 0, (spec.height + factor - 1) / factor, 0, 1, 0,
                                spec.nchannels);
        buffer = OIIO::ImageBufAlgo::resize(buffer, "box", 0.0f, reduced);
    }
    if (spec.format.is_floating_point()) {  // NaN and inf would be encoded as black, with no word
        const auto stats = OIIO::ImageBufAlgo::computePixelStats(buffer);
        const auto pixels = OIIO::imagesize_t(buffer.spec().width) * OIIO::imagesize_t(buffer.spec().height);
        bool nothing = true;
        for (int c = 0; c < std::min(3, buffer.nchannels()) && nothing; ++c)
            nothing = stats.nancount[std::size_t(c)] + stats.infcount[std::size_t(c)] == pixels;
        if (nothing) throw InputError(name + ": every pixel is NaN or infinite; there is no picture in it (re-export it)");
    }
    return toImage(buffer);
}

}  // namespace oiio

}  // namespace spheremap

extern "C" __attribute__((visibility("default"))) const spheremap::ImageCodec* spheremap_image_codec()
{
    return &spheremap::kCodec;
}
