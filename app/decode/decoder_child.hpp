// The decoder child: `spheremap decode-child`, the process that runs the third-party
// parsers under limits (decoder.hpp says why).
#pragma once

namespace spheremap {

// The child's side, `spheremap decode-child KIND FILE FAULT AS_BYTES CPU_SECONDS
// OUTPUT_BYTES` (KIND: image, float-image or mesh; FAULT: what a test build acts out,
// decoder_faults.hpp, and nothing else reads): applies the limits, decodes, writes the
// reply to stdout; returns the exit status.
// `deathSignal`: ask to be killed when the parent thread ends (PR_SET_PDEATHSIG); false
// where the caller has asked already (the decoder server's children, once adopted).
int runDecoderChild(int argc, char** argv, bool deathSignal = true);

}  // namespace spheremap
