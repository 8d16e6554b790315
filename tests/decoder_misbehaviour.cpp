// Test-only: the decoder child's misbehaviours (decoder_misbehaviour.hpp).
#include "decoder_misbehaviour.hpp"

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include "decoder_faults.hpp"  // app/decode's seam
#include "decoder_protocol.hpp"
#include "fd_io.hpp"

namespace spheremap::testing {

namespace {

using namespace decoder_protocol;

constexpr const char* kFaultVariable = "SPHEREMAP_DECODER_TEST";
constexpr DecoderFault kEveryFault[] = {DecoderFault::Crash, DecoderFault::Spin,  DecoderFault::Sleep,
                                        DecoderFault::Flood, DecoderFault::Escape, DecoderFault::Busy,
                                        DecoderFault::SlowStart, DecoderFault::NoFork};

// Works until this process has used `duration` more CPU time (however long that takes).
void useCpu(std::chrono::nanoseconds duration)
{
    auto cpuNow = [] {
        timespec now{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
        return std::chrono::seconds(now.tv_sec) + std::chrono::nanoseconds(now.tv_nsec);
    };
    const auto until = cpuNow() + duration;
    volatile std::uint64_t counter = 0;
    while (cpuNow() < until) counter = counter + 1;
}

// Works for `duration` of wall-clock time (as much CPU as the machine gives it).
void workFor(std::chrono::milliseconds duration)
{
    const auto until = std::chrono::steady_clock::now() + duration;
    volatile std::uint64_t counter = 0;
    while (std::chrono::steady_clock::now() < until) counter = counter + 1;
}

// A refusal with `message`, as the child writes one (decoder_child.cpp).
void replyRefused(const std::string& message)
{
    ReplyHeader header;
    header.status = Status::Refused;
    header.payloadBytes = message.size();
    if (writeAll(1, &header, sizeof header)) writeAll(1, message.data(), message.size());
}

bool is(const std::string& fault, DecoderFault which) { return fault == decoderFaultWord(which); }

class TestDecoderFaults final : public DecoderFaults {
public:
    std::string requested() const override
    {
        const char* value = std::getenv(kFaultVariable);
        for (const DecoderFault fault : kEveryFault)
            if (value && std::strcmp(value, decoderFaultWord(fault)) == 0) return value;
        return kNoDecoderFault;
    }

    void librariesLoaded(const std::string& fault) const override
    {
        if (is(fault, DecoderFault::SlowStart)) useCpu(std::chrono::milliseconds(2500));
    }

    void beforeDecoding(const std::string& fault, const std::string& file, const DecoderLimits& limits) const override
    {
        if (is(fault, DecoderFault::SlowStart)) useCpu(std::chrono::milliseconds(500));  // within its limit of 2 s
        if (is(fault, DecoderFault::Crash)) std::raise(SIGSEGV);
        if (is(fault, DecoderFault::Spin)) {
            volatile std::uint64_t counter = 0;
            for (;;) counter = counter + 1;
        }
        if (is(fault, DecoderFault::Sleep)) std::this_thread::sleep_for(std::chrono::hours(1));
        if (is(fault, DecoderFault::Busy)) workFor(std::chrono::milliseconds(2500));  // then decodes as asked
        if (is(fault, DecoderFault::Escape)) {
            errno = 0;
            const int opened = open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            const std::string fileResult = opened >= 0 ? "created" : std::strerror(errno);
            const int socketFd = socket(AF_INET, SOCK_STREAM, 0);
            const std::string socketResult = socketFd >= 0 ? "opened" : std::strerror(errno);
            replyRefused("escape: file " + fileResult + ", socket " + socketResult);
            _exit(0);
        }
        if (is(fault, DecoderFault::Flood)) {
            ReplyHeader header;
            header.first = header.second = 1u << 20;
            header.payloadBytes = limits.maxOutputBytes * 4;
            writeAll(1, &header, sizeof header);
            std::vector<char> junk(1 << 16, 'x');
            while (writeAll(1, junk.data(), junk.size())) {
            }
            _exit(0);
        }
    }

    bool refusesToStart(const std::string& fault) const override { return is(fault, DecoderFault::NoFork); }
};

}  // namespace

const char* decoderFaultWord(DecoderFault fault)
{
    switch (fault) {
    case DecoderFault::None: return kNoDecoderFault;
    case DecoderFault::Crash: return "crash";
    case DecoderFault::Spin: return "spin";
    case DecoderFault::Sleep: return "sleep";
    case DecoderFault::Flood: return "flood";
    case DecoderFault::Escape: return "escape";
    case DecoderFault::Busy: return "busy";
    case DecoderFault::SlowStart: return "slow-start";
    case DecoderFault::NoFork: return "no-fork";
    }
    return kNoDecoderFault;
}

void useTestDecoderFaults()
{
    static const TestDecoderFaults faults;  // stateless; lives as long as the process, as the seam asks
    useDecoderFaults(&faults);
}

ScopedDecoderFault::ScopedDecoderFault(DecoderFault fault)
{
    if (const char* value = std::getenv(kFaultVariable)) before_ = value;
    setenv(kFaultVariable, decoderFaultWord(fault), 1);
}

ScopedDecoderFault::~ScopedDecoderFault()
{
    if (before_) setenv(kFaultVariable, before_->c_str(), 1);
    else unsetenv(kFaultVariable);
}

}  // namespace spheremap::testing
