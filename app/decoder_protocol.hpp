// The decoder child's reply, as the child writes it and the parent reads it
// (app/decoder.cpp, app/decoder_child.cpp).
#pragma once

#include <cstdint>

namespace spheremap::decoder_protocol {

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

}  // namespace spheremap::decoder_protocol
