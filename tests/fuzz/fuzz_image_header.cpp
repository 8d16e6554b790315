// Fuzz target for the image header check: the bytes are an image file of any format,
// opened from memory through the same OpenImageIO path and pixel budget every decode takes
// (image_oiio.hpp), the format found from the bytes as for a file with an unknown name.
// What the check accepts is decoded too when it is small (a bigger decode would only
// measure the library's speed). Only InputError may come out; a crash, a sanitizer report,
// a run over the time or memory limit is a finding.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include <OpenImageIO/filesystem.h>

#include "errors.hpp"
#include "image_codec.hpp"
#include "image_oiio.hpp"

namespace {

// OpenImageIO 2.4's IOMemReader takes a seek to before its start and then copies from before
// its buffer (a crafted OpenEXR offset table does it: regressions/fuzz_image_header/). The
// product opens files by name, where the kernel refuses such a seek; this reader refuses it
// the same way, so the target fuzzes the product's path and not the harness's.
class BoundedMemReader final : public OIIO::Filesystem::IOMemReader {
public:
    using IOMemReader::IOMemReader;
    bool seek(int64_t offset) override { return offset >= 0 && IOMemReader::seek(offset); }
    size_t read(void* buf, size_t size) override { return tell() < 0 ? 0 : IOMemReader::read(buf, size); }
    size_t pread(void* buf, size_t size, int64_t offset) override
    {
        if (offset < 0 || std::uint64_t(offset) > this->size()) return 0;
        return IOMemReader::pread(buf, size, offset);
    }
};

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***)
{
    OIIO::attribute("threads", 1);  // one thread: the same run for the same input
    OIIO::attribute("exr_threads", 1);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace spheremap;
    constexpr std::int64_t kMaxDecodedPixels = std::int64_t(1) << 20;
    BoundedMemReader memory(const_cast<std::uint8_t*>(data), size);  // only read
    const char* name = "/nonexistent/fuzz-image";  // no extension: every format gets to look
    try {
        auto input = oiio::openChecked(name, &memory);
        const OIIO::ImageSpec& spec = input->spec();
        if (std::int64_t(spec.width) * spec.height > kMaxDecodedPixels) return 0;
        const Image image = oiio::decodeChecked(name, *input);
        const int longer = std::max(image.width, image.height);
        if (image.empty() || longer > kMaxDecodedSide ||
            image.rgba.size() != std::size_t(image.width) * std::size_t(image.height) * 4)
            std::abort();  // the check let through what the decode cannot hold
    } catch (const InputError&) {
    }
    return 0;
}
