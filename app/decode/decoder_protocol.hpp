// What the parent (decoder.cpp) and the decoder child (decoder_child.cpp) agree on: the
// child's limits, what a test may ask it to do instead, and the reply as it is written.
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

// What a test asks the child to do instead of decoding (hidden: for tests of the parent).
// Escape tries to create the file it was given and to open a socket, and reports how that went;
// Busy works for 2.5 s (as a starved decoder takes long) and then decodes; SlowStart uses
// 2.5 s of CPU before its CPU limit starts (as the image module's loading does on a slow or
// emulated machine) and 0.5 s after, then decodes; NoFork is refused by the decoder server
// as where it cannot start children (app/decode/decoder_server.hpp), and decodes.
enum class Misbehaviour { None, Crash, Spin, Sleep, Flood, Escape, Busy, SlowStart, NoFork };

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
