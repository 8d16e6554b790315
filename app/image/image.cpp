// Image API for the app: decoding and writing go to the OpenImageIO module, loaded on
// first use (image_codec.hpp says why). loadImage, which decodes at arm's length and
// through the texture cache, is the decode module's (decoder.hpp).
#include "image.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <functional>
#include <mutex>

#include <dlfcn.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "image_codec.hpp"
#include "install_paths.hpp"
#include "whole_file.hpp"

namespace spheremap {

namespace {

namespace fs = std::filesystem;

// The OpenImageIO module, process-wide like the library it wraps: opened once, on
// first use, and kept. A failure is remembered too, so it is tried and reported once.
struct CodecModule {
    const ImageCodec* codec = nullptr;
    std::string failure;  // why it could not be loaded; empty until tried
    int threads = 2;
    std::recursive_mutex mutex;  // load() and require(), from the loop and a writer's thread
    bool configured = false;  // its thread pool told `threads` (which starts the pool)

    static CodecModule& get()
    {
        static CodecModule module;
        return module;
    }

    const ImageCodec& require()
    {
        const std::lock_guard lock(mutex);  // a screenshot is written on a thread of its own
        const ImageCodec& loaded = load();
        if (!configured) loaded.setThreads(threads);
        configured = true;
        return loaded;
    }

    const ImageCodec& load()
    {
        const std::lock_guard lock(mutex);
        if (codec) return *codec;
        if (!failure.empty()) throw ImageModuleMissing(failure, false);
        std::string tried;
        for (const fs::path& candidate : imageModuleCandidates()) {
            if (const ImageCodec* found = open(candidate, tried)) {
                codec = found;
                return *codec;
            }
        }
        if (tried.empty()) tried = "no place to look (cannot resolve /proc/self/exe)";
        failure = std::string("cannot load the image module ") + imageModuleName() + " (" + tried + "); " +
                  imageModuleRemedy();
        throw ImageModuleMissing(failure, true);
    }

    // Opens one candidate, or appends "path: why not" to `tried`.
    static const ImageCodec* open(const fs::path& candidate, std::string& tried)
    {
        if (!tried.empty()) tried += "; ";
        std::error_code error;
        if (!fs::is_regular_file(candidate, error)) {
            tried += candidate.string() + ": no such file";
            return nullptr;
        }
        void* handle = dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            const char* why = dlerror();  // read once: a second call returns null
            tried += why ? std::string(why) : candidate.string() + ": cannot be loaded";
            return nullptr;
        }
        auto entry = reinterpret_cast<const ImageCodec* (*)()>(dlsym(handle, "spheremap_image_codec"));
        const ImageCodec* codec = entry ? entry() : nullptr;
        if (!codec) {
            tried += candidate.string() + ": not a spheremap image module (no spheremap_image_codec)";
            dlclose(handle);
        }
        return codec;
    }
};

}  // namespace

void checkReadable(const fs::path& path)
{
    const std::string name = path.string();
    const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);  // NONBLOCK: a FIFO must not hang us
    if (fd < 0) {
        const int error = errno;
        if (error == ENOENT) throw InputError(name + ": no such file (check the path)");
        if (error == EACCES)
            throw InputError("cannot read " + name + ": permission denied; let the kiosk's user read it "
                             "(chmod a+r, or add the user to the file's group)");
        throw InputError("cannot read " + name + ": " + std::strerror(error));
    }
    struct stat info {};
    const bool regular = fstat(fd, &info) == 0 && S_ISREG(info.st_mode);
    close(fd);
    if (!regular) throw InputError(name + ": not a file (check the path)");
}

namespace {

// The output's folder exists and the file can be created: else say why (errno).
// The bytes as `path`, whole or not at all (whole_file.hpp); makes the folder.
void writeFileBytes(const fs::path& path, const std::vector<unsigned char>& bytes, const WholeFileOptions& options)
{
    if (path.has_parent_path()) {
        std::error_code ignored;
        fs::create_directories(path.parent_path(), ignored);
    }
    if (const std::string why = writeWholeFile(path, {{bytes.data(), bytes.size()}}, options); !why.empty())
        throw InputError(path.string() + ": cannot write image: " + why +
                         (why == std::strerror(EEXIST) ? " (something of that name is there: choose another name)"
                                                       : " (check the folder exists, is writable and has space)"));
}

}  // namespace

Image decodeImageFile(const fs::path& path)
{
    checkReadable(path);
    Image image;
    std::string failure;
    if (!CodecModule::get().require().load(path.string(), image, failure)) throw InputError(failure);
    return image;
}

FloatImage loadFloatImage(const fs::path& path)
{
    checkReadable(path);
    FloatImage image;
    std::string failure;
    if (!CodecModule::get().require().loadFloat(path.string(), image, failure)) throw InputError(failure);
    return image;
}

void checkImageModuleNotMissing()
{
    CodecModule& module = CodecModule::get();
    const std::lock_guard lock(module.mutex);
    if (!module.failure.empty()) throw ImageModuleMissing(module.failure, false);
}

void rememberImageModuleMissing(const std::string& line)
{
    CodecModule& module = CodecModule::get();
    const std::lock_guard lock(module.mutex);
    module.failure = line;
}

// An area average (each output texel is the mean of the source texels it covers),
// done here rather than in the module so resizing never needs it.
Image resizeImage(const Image& image, int width, int height)
{
    if (image.empty() || width <= 0 || height <= 0) throw InputError("cannot resize an empty image");
    Image out(width, height);
    const double sx = double(image.width) / width, sy = double(image.height) / height;
    for (int y = 0; y < height; ++y) {
        const double y0 = y * sy, y1 = y0 + sy;
        for (int x = 0; x < width; ++x) {
            const double x0 = x * sx, x1 = x0 + sx;
            double sum[4] = {}, total = 0;
            for (int j = int(y0); j < std::min(int(std::ceil(y1)), image.height); ++j) {
                const double wy = std::min(y1, j + 1.0) - std::max(y0, double(j));
                for (int i = int(x0); i < std::min(int(std::ceil(x1)), image.width); ++i) {
                    const double w = wy * (std::min(x1, i + 1.0) - std::max(x0, double(i)));
                    const std::uint8_t* p = image.pixel(i, j);
                    for (int c = 0; c < 4; ++c) sum[c] += w * p[c];
                    total += w;
                }
            }
            for (int c = 0; c < 4; ++c) out.pixel(x, y)[c] = std::uint8_t(std::lround(sum[c] / total));
        }
    }
    return out;
}

namespace {

// Binary PPM (P6, RGB, top-down): made here, so a picture can be saved without the module.
std::vector<unsigned char> encodePpm(const Image& image)
{
    const std::string header = "P6\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n255\n";
    std::vector<unsigned char> bytes(header.begin(), header.end());
    bytes.reserve(bytes.size() + std::size_t(image.width) * image.height * 3);
    for (int y = image.height - 1; y >= 0; --y)
        for (int x = 0; x < image.width; ++x) bytes.insert(bytes.end(), image.pixel(x, y), image.pixel(x, y) + 3);
    return bytes;
}

}  // namespace

void writeImage(const fs::path& path, const Image& image, const WholeFileOptions& options)
{
    if (image.empty()) throw InputError(path.string() + ": nothing to write (the image is empty)");
    if (path.extension() == ".ppm") return writeFileBytes(path, encodePpm(image), options);
    const ImageCodec* codec = nullptr;
    try {
        codec = &CodecModule::get().require();
    } catch (const ImageModuleMissing& e) {
        throw ImageModuleMissing(path.string() + ": cannot write a PNG: " + e.what() + " (or write a .ppm)",
                                 e.firstReport);
    }
    std::vector<unsigned char> bytes;
    std::string failure;
    if (!codec->encode(path.string(), image, bytes, failure)) throw InputError(failure);
    writeFileBytes(path, bytes, options);
}

void writeFloatImage(const fs::path& path, const FloatImage& image)
{
    if (image.empty()) throw InputError(path.string() + ": nothing to write (the image is empty)");
    const ImageCodec& codec = CodecModule::get().require();
    std::vector<unsigned char> bytes;
    std::string failure;
    if (!codec.encodeFloat(path.string(), image, bytes, failure)) throw InputError(failure);
    writeFileBytes(path, bytes, {});
}

void configureImageLibrary(int threads)
{
    CodecModule& module = CodecModule::get();
    module.threads = threads;
    if (module.configured) module.codec->setThreads(threads);
}

void loadImageModule() { CodecModule::get().load(); }

}  // namespace spheremap
