// Skipping a test that cannot run here. A skip must never turn CI green by accident: under
// CI=true (how .ci/run runs) SPHEREMAP_SKIP fails instead, since CI installs everything the
// suite needs. A test whose behaviour a VM test also checks on a real kernel names that VM
// test with SPHEREMAP_SKIP_COVERED, and may skip under CI too.
#pragma once

#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

namespace spheremap::testing {

inline bool underCi()
{
    const char* ci = std::getenv("CI");
    return ci && std::strcmp(ci, "true") == 0;
}

}  // namespace spheremap::testing

#define SPHEREMAP_SKIP(reason)                                                                              \
    do {                                                                                                    \
        if (::spheremap::testing::underCi())                                                                \
            FAIL() << "cannot run under CI=true, and no VM test covers it: " << reason;                     \
        GTEST_SKIP() << reason;                                                                             \
    } while (0)

#define SPHEREMAP_SKIP_COVERED(reason, vmTest) GTEST_SKIP() << reason << "; the VM test " vmTest " covers it"
