// Image API for the app: decoding and writing go to the OpenImageIO module, loaded on
// first use (image_codec.hpp says why); decoded maps are kept in a texture cache so a
// restart shows its first frame without loading that module at all.
#include "image.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <functional>

#include <dlfcn.h>
#include <unistd.h>

#include "image_codec.hpp"

namespace spheremap {

glm::vec4 Image::sample(glm::vec2 st) const
{
    // GL_LINEAR with CLAMP_TO_EDGE: texel centres at (i + 0.5) / width.
    const float x = std::clamp(st.x * width - 0.5f, 0.0f, float(width - 1));
    const float y = std::clamp(st.y * height - 0.5f, 0.0f, float(height - 1));
    const int x0 = int(x), y0 = int(y);
    const int x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
    const float fx = x - x0, fy = y - y0;
    auto at = [&](int px, int py) {
        const std::uint8_t* p = pixel(px, py);
        return glm::vec4(p[0], p[1], p[2], p[3]) / 255.0f;
    };
    return glm::mix(glm::mix(at(x0, y0), at(x1, y0), fx), glm::mix(at(x0, y1), at(x1, y1), fx), fy);
}

namespace {

namespace fs = std::filesystem;

fs::path executableFolder()
{
    std::error_code error;
    const auto self = fs::read_symlink("/proc/self/exe", error);
    return error ? fs::path{} : self.parent_path();
}

// The OpenImageIO module, process-wide like the library it wraps: opened once, on
// first use, and kept.
struct CodecModule {
    const ImageCodec* codec = nullptr;
    std::string error;
    int threads = 2;

    static CodecModule& get()
    {
        static CodecModule module;
        return module;
    }

    const ImageCodec& require()
    {
        if (codec) return *codec;
        const fs::path candidates[] = {
            executableFolder() / SPHEREMAP_CODEC_NAME,
            executableFolder() / "../lib/spheremap" / SPHEREMAP_CODEC_NAME,
            fs::path(SPHEREMAP_CODEC_INSTALLED) / SPHEREMAP_CODEC_NAME,
            fs::path(SPHEREMAP_CODEC_BUILT) / SPHEREMAP_CODEC_NAME,
        };
        for (const auto& candidate : candidates) {
            void* handle = dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
            if (!handle) continue;
            auto entry = reinterpret_cast<const ImageCodec* (*)()>(dlsym(handle, "spheremap_image_codec"));
            if (entry && (codec = entry())) {
                codec->setThreads(threads);
                return *codec;
            }
        }
        throw std::runtime_error(std::string("cannot load the image module " SPHEREMAP_CODEC_NAME
                                             " (reinstall spheremap): ") + (dlerror() ? dlerror() : "not found"));
    }
};

// Texture cache: decoded RGBA, keyed by the file's absolute path, size and mtime.
fs::path cacheFolder()
{
    for (const char* variable : {"SPHEREMAP_CACHE", "CACHE_DIRECTORY"})  // the latter: systemd's CacheDirectory=
        if (const char* value = std::getenv(variable); value && *value)
            return std::string(value) == "off" ? fs::path{} : fs::path(value);
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) return fs::path(xdg) / "spheremap";
    if (const char* home = std::getenv("HOME"); home && *home) return fs::path(home) / ".cache/spheremap";
    return {};
}

constexpr char kCacheMagic[8] = {'S', 'M', 'R', 'G', 'B', 'A', '0', '1'};

std::string cacheKey(const fs::path& path)
{
    std::error_code error;
    const auto absolute = fs::absolute(path, error).lexically_normal().string();
    const auto size = fs::file_size(path, error);
    const auto stamp = fs::last_write_time(path, error).time_since_epoch().count();
    return absolute + "|" + std::to_string(size) + "|" + std::to_string(stamp);
}

fs::path cachePath(const fs::path& folder, const std::string& key)
{
    char name[32];
    std::snprintf(name, sizeof name, "%016zx.rgba", std::hash<std::string>{}(key));
    return folder / name;
}

// Reads a cache entry; any mismatch (another file with the same hash, a torn write) is a miss.
bool readCache(const fs::path& file, const std::string& key, Image& image)
{
    std::ifstream in(file, std::ios::binary);
    char magic[8];
    std::uint32_t keyLength = 0, width = 0, height = 0;
    if (!in.read(magic, 8) || !std::equal(magic, magic + 8, kCacheMagic)) return false;
    in.read(reinterpret_cast<char*>(&keyLength), 4);
    std::string storedKey(keyLength < 4096 ? keyLength : 0, '\0');
    in.read(storedKey.data(), std::streamsize(storedKey.size()));
    in.read(reinterpret_cast<char*>(&width), 4).read(reinterpret_cast<char*>(&height), 4);
    if (!in || storedKey != key || width == 0 || height == 0 || width > 65536 || height > 65536) return false;
    Image loaded{int(width), int(height)};
    if (!in.read(reinterpret_cast<char*>(loaded.rgba.data()), std::streamsize(loaded.rgba.size()))) return false;
    image = std::move(loaded);
    return true;
}

// Best effort: a cache that cannot be written only costs speed.
void writeCache(const fs::path& folder, const fs::path& file, const std::string& key, const Image& image)
{
    std::error_code error;
    fs::create_directories(folder, error);
    const fs::path temporary = file.string() + "." + std::to_string(getpid());
    {
        std::ofstream out(temporary, std::ios::binary);
        const auto keyLength = std::uint32_t(key.size());
        const auto width = std::uint32_t(image.width), height = std::uint32_t(image.height);
        out.write(kCacheMagic, 8).write(reinterpret_cast<const char*>(&keyLength), 4).write(key.data(), keyLength);
        out.write(reinterpret_cast<const char*>(&width), 4).write(reinterpret_cast<const char*>(&height), 4);
        out.write(reinterpret_cast<const char*>(image.rgba.data()), std::streamsize(image.rgba.size()));
        if (!out) {
            fs::remove(temporary, error);
            return;
        }
    }
    fs::rename(temporary, file, error);  // atomic: readers see all or nothing
}

}  // namespace

Image loadImage(const fs::path& path)
{
    const std::string name = path.string();
    std::error_code error;
    if (!fs::is_regular_file(path, error))
        throw InputError(name + (fs::exists(path, error) ? ": not a file" : ": no such file") +
                         " (check the path in the settings)");
    const fs::path folder = cacheFolder();
    const std::string key = cacheKey(path);
    Image image;
    if (!folder.empty() && readCache(cachePath(folder, key), key, image)) return image;
    std::string failure;
    if (!CodecModule::get().require().load(name, image, failure)) throw InputError(failure);
    if (!folder.empty()) writeCache(folder, cachePath(folder, key), key, image);
    return image;
}

Image resizeImage(const Image& image, int width, int height)
{
    Image out;
    std::string failure;
    if (!CodecModule::get().require().resize(image, width, height, out, failure)) throw InputError(failure);
    return out;
}

void writePng(const fs::path& path, const Image& image)
{
    if (image.empty()) throw InputError(path.string() + ": nothing to write (the image is empty)");
    if (path.has_parent_path()) {
        std::error_code ignored;
        fs::create_directories(path.parent_path(), ignored);
    }
    std::string failure;
    if (!CodecModule::get().require().write(path.string(), image, failure)) throw InputError(failure);
}

void configureImageLibrary(int threads)
{
    CodecModule& module = CodecModule::get();
    module.threads = threads;
    if (module.codec) module.codec->setThreads(threads);
}

}  // namespace spheremap
