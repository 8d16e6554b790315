// The decoder child's side (decoder.hpp): limits, the seccomp filter, a test build's faults
// (decoder_faults.hpp), and the reply on stdout.

#include "decoder_child.hpp"

#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include <fcntl.h>
#include <seccomp.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <unistd.h>

#include "decoder_faults.hpp"
#include "decoder_protocol.hpp"
#include "fd_io.hpp"
#include "image.hpp"
#include "image_codec.hpp"
#include "mesh.hpp"

namespace spheremap {

using namespace decoder_protocol;

namespace {

void applyLimits([[maybe_unused]] const DecoderLimits& limits, bool deathSignal)
{
    auto limit = [](int resource, rlim_t soft, rlim_t hard) {
        const rlimit value{soft, hard};
        setrlimit(resource, &value);
    };
    limit(RLIMIT_FSIZE, 0, 0);  // no file may grow (pipes are not files)
    limit(RLIMIT_NOFILE, 64, 64);
    limit(RLIMIT_CORE, 0, 0);
    prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0);
    if (deathSignal) prctl(PR_SET_PDEATHSIG, SIGKILL, 0, 0, 0);  // never outlive the show
}

// The CPU limit: `seconds` more than this process has used so far, SIGXCPU then SIGKILL.
// Set once the libraries are in, since loading them is not the file's doing: the image
// module maps ~270 libraries, 0.5 s of CPU here but over 20 s in an emulated board on a
// loaded host, where it stopped good files. Until then the parent's patience bounds it.
void limitCpuFromNow(int seconds)
{
    rusage used{};
    getrusage(RUSAGE_SELF, &used);
    const rlim_t spent = rlim_t(used.ru_utime.tv_sec + used.ru_stime.tv_sec) + 1;  // rounded up
    const rlimit value{spent + rlim_t(seconds), spent + rlim_t(seconds) + 1};
    setrlimit(RLIMIT_CPU, &value);
}

// The address-space limit: `bytes` more than this process has mapped now, once its
// libraries are in (the image module's ~270 are ~0.4 GB of address space, none of it the
// file's doing). A decoder that asks for more gets std::bad_alloc, reported as such.
void limitAddressSpaceFromNow([[maybe_unused]] std::uint64_t bytes)
{
#ifndef SPHEREMAP_SANITIZE  // AddressSanitizer reserves terabytes of address space
    unsigned long long pages = 0;
    if (FILE* statm = std::fopen("/proc/self/statm", "r")) {
        if (std::fscanf(statm, "%llu", &pages) != 1) pages = 0;
        std::fclose(statm);
    }
    // In 64 bits: on 32-bit ARM rlim_t has 32, and the sum could wrap to a tiny limit.
    const std::uint64_t wanted = std::uint64_t(pages) * std::uint64_t(sysconf(_SC_PAGESIZE)) + bytes;
    const rlim_t limit = wanted >= std::uint64_t(RLIM_INFINITY) ? RLIM_INFINITY : rlim_t(wanted);
    const rlimit value{limit, limit};
    setrlimit(RLIMIT_AS, &value);
#endif
}

// Allows everything a decoder needs (reading files, mapping libraries, threads) and
// refuses writing files, changing the file system, the network, running programs and
// signalling other processes.
bool applySeccomp()
{
    scmp_filter_ctx filter = seccomp_init(SCMP_ACT_ALLOW);
    if (!filter) return false;
    const auto refuse = SCMP_ACT_ERRNO(EPERM);
    for (const int call : {SCMP_SYS(socket), SCMP_SYS(socketpair), SCMP_SYS(connect), SCMP_SYS(bind), SCMP_SYS(listen),
                           SCMP_SYS(accept), SCMP_SYS(accept4), SCMP_SYS(sendto), SCMP_SYS(sendmsg), SCMP_SYS(sendmmsg),
                           SCMP_SYS(execve), SCMP_SYS(execveat), SCMP_SYS(ptrace), SCMP_SYS(process_vm_writev),
                           SCMP_SYS(mkdir), SCMP_SYS(mkdirat), SCMP_SYS(unlink), SCMP_SYS(unlinkat), SCMP_SYS(rmdir),
                           SCMP_SYS(rename), SCMP_SYS(renameat), SCMP_SYS(renameat2), SCMP_SYS(link), SCMP_SYS(linkat),
                           SCMP_SYS(symlink), SCMP_SYS(symlinkat), SCMP_SYS(truncate), SCMP_SYS(ftruncate),
                           SCMP_SYS(chmod), SCMP_SYS(fchmod), SCMP_SYS(fchmodat), SCMP_SYS(chown), SCMP_SYS(fchown),
                           SCMP_SYS(lchown), SCMP_SYS(fchownat), SCMP_SYS(mknod), SCMP_SYS(mknodat), SCMP_SYS(creat),
                           SCMP_SYS(utimensat), SCMP_SYS(utimes), SCMP_SYS(setxattr), SCMP_SYS(fsetxattr),
                           SCMP_SYS(lsetxattr), SCMP_SYS(memfd_create), SCMP_SYS(tkill), SCMP_SYS(mount)})
        seccomp_rule_add(filter, refuse, call, 0);  // a call this architecture lacks is skipped
    // open(2) and openat(2) only for reading; openat2 hides its flags in a struct, so none.
    for (const unsigned flag : {unsigned(O_WRONLY), unsigned(O_RDWR)}) {
        seccomp_rule_add(filter, refuse, SCMP_SYS(open), 1, SCMP_A1(SCMP_CMP_MASKED_EQ, O_ACCMODE, flag));
        seccomp_rule_add(filter, refuse, SCMP_SYS(openat), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, O_ACCMODE, flag));
    }
    for (const unsigned flag : {unsigned(O_CREAT), unsigned(O_TRUNC)}) {
        seccomp_rule_add(filter, refuse, SCMP_SYS(open), 1, SCMP_A1(SCMP_CMP_MASKED_EQ, flag, flag));
        seccomp_rule_add(filter, refuse, SCMP_SYS(openat), 1, SCMP_A2(SCMP_CMP_MASKED_EQ, flag, flag));
    }
    seccomp_rule_add(filter, SCMP_ACT_ERRNO(ENOSYS), SCMP_SYS(openat2), 0);
    // Writes only to the reply pipe (1) and stderr (2, /dev/null). Not in sanitizer builds:
    // the sanitizers probe memory by writing it to a pipe of their own, and stop when that
    // fails with anything but EFAULT (no file can be opened for writing either way).
#ifndef SPHEREMAP_SANITIZE
    for (const int call : {SCMP_SYS(write), SCMP_SYS(writev), SCMP_SYS(pwrite64), SCMP_SYS(pwritev), SCMP_SYS(pwritev2)})
        seccomp_rule_add(filter, refuse, call, 1, SCMP_A0(SCMP_CMP_GT, 2));
#endif
    // Signals only to itself (abort and raise use tgkill/kill with its own pid).
    const auto self = scmp_datum_t(getpid());
    seccomp_rule_add(filter, refuse, SCMP_SYS(kill), 1, SCMP_A0(SCMP_CMP_NE, self));
    seccomp_rule_add(filter, refuse, SCMP_SYS(tgkill), 1, SCMP_A0(SCMP_CMP_NE, self));
    const bool loaded = seccomp_load(filter) == 0;
    seccomp_release(filter);
    return loaded;
}

int reply(Status status, std::uint64_t first, std::uint64_t second, std::uint64_t flags,
          std::initializer_list<std::pair<const void*, std::size_t>> parts)
{
    ReplyHeader header;
    header.status = status;
    header.first = first;
    header.second = second;
    header.flags = flags;
    for (const auto& part : parts) header.payloadBytes += part.second;
    bool ok = writeAll(1, &header, sizeof header);
    for (const auto& part : parts) ok = ok && writeAll(1, part.first, part.second);
    return ok ? 0 : 1;
}

int replyError(Status status, std::string message)
{
    if (message.size() > kMaxMessage) message.resize(kMaxMessage);
    return reply(status, 0, 0, 0, {{message.data(), message.size()}});
}

int decodeAsChild(int argc, char** argv, bool deathSignal)  // runDecoderChild without its ending
{
    if (argc != 8) return 2;
    const std::string kind = argv[2], file = argv[3], fault = argv[4];
    DecoderLimits limits;
    try {
        limits.addressSpaceBytes = std::stoull(argv[5]);
        limits.cpuSeconds = std::stoi(argv[6]);
        limits.maxOutputBytes = std::stoull(argv[7]);
    } catch (const std::exception&) {
        return 2;
    }
    close_range(3, ~0u, 0);  // whatever the show had open (DRM, input devices) is not the child's
#ifdef SPHEREMAP_SANITIZE
    // AddressSanitizer turns a fatal signal into exit status 1; the child dies of it as a
    // release build's does (memory errors are still reported, on the child's stderr).
    for (const int fatal : {SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(fatal, SIG_DFL);
#endif
    applyLimits(limits, deathSignal);
    if (!applySeccomp()) return replyError(Status::Refused, file + ": cannot confine the decoder (seccomp failed)");
    try {
        if (kind == "image" || kind == "float-image") {
            configureImageLibrary(1);
            loadImageModule();
        }
        const DecoderFaults* faults = decoderFaults();  // none in the product
        if (faults) faults->librariesLoaded(fault);
        limitCpuFromNow(limits.cpuSeconds);
        limitAddressSpaceFromNow(limits.addressSpaceBytes);
        if (faults) faults->beforeDecoding(fault, file, limits);
        if (kind == "image") {
            const Image image = decodeImageFile(file);
            return reply(Status::Ok, std::uint64_t(image.width), std::uint64_t(image.height), 0,
                         {{image.rgba.data(), image.rgba.size()}});
        }
        if (kind == "float-image") {
            const FloatImage image = loadFloatImage(file);
            return reply(Status::Ok, std::uint64_t(image.width), std::uint64_t(image.height), image.hdr ? 1 : 0,
                         {{image.rgb.data(), image.rgb.size() * sizeof(float)}});
        }
        if (kind == "mesh") {
            const Mesh mesh = makeNamedMesh(file);
            return reply(Status::Ok, mesh.vertices.size(), mesh.indices.size(), mesh.closed ? 1 : 0,
                         {{mesh.vertices.data(), mesh.vertices.size() * sizeof(Vertex)},
                          {mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t)}});
        }
        return replyError(Status::Refused, "unknown decoder kind " + kind);
    } catch (const ImageModuleMissing& e) {
        return replyError(Status::ModuleMissing, e.what());
    } catch (const InputError& e) {
        return replyError(Status::Refused, e.what());
    } catch (const std::bad_alloc&) {
        return replyError(Status::Refused, file + ": needs more memory than the decoder may use (" +
                                               std::to_string(limits.addressSpaceBytes >> 20) + " MB); make it smaller");
    } catch (const std::exception& e) {
        return replyError(Status::Refused, file + ": " + e.what());
    }
}

}  // namespace

int runDecoderChild(int argc, char** argv, bool deathSignal)
{
    const int status = decodeAsChild(argc, argv, deathSignal);
#ifdef SPHEREMAP_SANITIZE
    // LeakSanitizer's check at exit needs ptrace, which the seccomp filter refuses: the
    // child ends here without it (its leaks would be the libraries' anyway; the parent's
    // own code is checked in the parent).
    _exit(status);
#endif
    return status;
}
}  // namespace spheremap
