// The main of every test program. A test program is not spheremap: were a show it starts
// ever to re-execute it as its decoder (`decode-server`, `decode-child`) or a bench case, it
// would run the tests again, which start another show, without end (a packager's build
// once forked so). Such a call is refused, and counted in the file $SPHEREMAP_TEST_RE_EXECUTED
// names, so test_run_notify can say it happened.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string_view>

#include <gtest/gtest.h>

int main(int argc, char** argv)
{
    for (const char* hidden : {"decode-child", "decode-server", "bench-case"})
        if (argc >= 2 && std::string_view(argv[1]) == hidden) {
            if (const char* marker = std::getenv("SPHEREMAP_TEST_RE_EXECUTED")) std::ofstream(marker, std::ios::app) << hidden << "\n";
            std::fprintf(stderr, "%s: re-executed as '%s'; only the spheremap binary answers that\n", argv[0], hidden);
            return 3;
        }
    ::testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}
