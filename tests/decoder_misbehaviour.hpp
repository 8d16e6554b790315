// Test-only: the decoder child's misbehaviours, acted out through the seam in
// app/decode/decoder_faults.hpp. Registered by spheremap-faulty (faulty_spheremap_main.cpp)
// and by the test programs that decode in their own process; the product has none of it.
#pragma once

#include <optional>
#include <string>

namespace spheremap::testing {

// What a test asks the child to do instead of decoding (to test the parent). Escape tries
// to create the file it was given and to open a socket, and reports how that went; Busy
// works for 2.5 s (as a starved decoder takes long) and then decodes; SlowStart uses 2.5 s
// of CPU before its CPU limit starts (as the image module's loading does on a slow or
// emulated machine) and 0.5 s after, then decodes; NoFork is refused by the decoder server
// as where it cannot start children (app/decode/decoder_server.hpp), and decodes.
enum class DecoderFault { None, Crash, Spin, Sleep, Flood, Escape, Busy, SlowStart, NoFork };

// Its word, as $SPHEREMAP_DECODER_TEST and the child's arguments take it ("slow-start").
const char* decoderFaultWord(DecoderFault fault);

// Registers the faults in this process (again: no change). The show's side asks each child
// for the fault $SPHEREMAP_DECODER_TEST names (none when unset or unknown).
void useTestDecoderFaults();

// $SPHEREMAP_DECODER_TEST set to `fault` for this scope, and put back as it was after.
class ScopedDecoderFault {
public:
    explicit ScopedDecoderFault(DecoderFault fault);
    ~ScopedDecoderFault();
    ScopedDecoderFault(const ScopedDecoderFault&) = delete;
    ScopedDecoderFault& operator=(const ScopedDecoderFault&) = delete;

private:
    std::optional<std::string> before_;
};

}  // namespace spheremap::testing
