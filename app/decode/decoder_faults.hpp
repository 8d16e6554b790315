// The seam through which a test build makes the decoder child misbehave, to show what the
// show does then. The product registers nothing here, so it asks for no fault, acts none
// out and refuses no child: the faults themselves live under tests/, registered by a
// test-only build of the program (docs/tests.md says which).
#pragma once

#include <string>

#include "decoder_protocol.hpp"

namespace spheremap {

// The word a child is given when no fault is asked for (its place in the arguments stays,
// so a child's command line has one shape in every build).
inline constexpr const char* kNoDecoderFault = "none";

class DecoderFaults {
public:
    virtual ~DecoderFaults() = default;
    // The show's side: the fault the next child is asked for (kNoDecoderFault: none).
    virtual std::string requested() const = 0;
    // The child's side, with the fault it was asked for: once its libraries are loaded,
    // before its CPU and memory limits start ...
    virtual void librariesLoaded(const std::string& fault) const = 0;
    // ... and once confined and limited, before it decodes `file` (it may never return).
    virtual void beforeDecoding(const std::string& fault, const std::string& file, const DecoderLimits& limits) const = 0;
    // The decoder server's side: whether it refuses to start this child, as where it may not fork.
    virtual bool refusesToStart(const std::string& fault) const = 0;
};

// Registers `faults` for this process (null: none, as in the product). Set before the first
// decode; `faults` must live as long as the process decodes.
void useDecoderFaults(const DecoderFaults* faults);
const DecoderFaults* decoderFaults();

}  // namespace spheremap
