// What the parent (decoder.cpp) and the decoder child (decoder_child.cpp) agree on: the
// child's limits and the reply as it is written.
#pragma once

#include <cstdint>

#include "cache_entry.hpp"

namespace spheremap {

struct DecoderLimits {
    // What the decoding may map beyond the child's libraries (counted once they are in).
    std::uint64_t addressSpaceBytes = std::uint64_t(5) << 29;  // 2.5 GiB: an 8k float panorama and its reduction
    int cpuSeconds = 20;  // for the decoding, counted once the child's libraries are loaded
    // A child that uses no CPU for wallSeconds is hung and stopped; one still working (starved
    // on a busy machine) is given up to wallWindows such windows in all.
    int wallSeconds = 30;
    int wallWindows = 6;
    std::uint64_t maxOutputBytes = kMaxDecodedBytes;
};

namespace decoder_protocol {

// The reply: this header, then `payloadBytes` of pixels, vertices + indices, or a message.
enum class Status : std::uint32_t { Ok = 0, Refused = 1, ModuleMissing = 2 };
struct ReplyHeader {
    char magic[4] = {'S', 'M', 'D', '1'};
    Status status = Status::Ok;
    std::uint64_t first = 0;   // image width, or vertex count
    std::uint64_t second = 0;  // image height, or index count
    std::uint64_t flags = 0;   // mesh: 1 if closed
    std::uint64_t payloadBytes = 0;
};
constexpr std::uint64_t kMaxMessage = 4096;

}  // namespace decoder_protocol
}  // namespace spheremap
