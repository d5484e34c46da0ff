// Thousands of malformed streams: each ends idle or in a fault with a diagnostic; none crashes
// or hangs the process (this test also runs under AddressSanitizer + UBSan in CI).
#include <random>

#include "harness.h"

using namespace cf::gpu;
using namespace cf::gpu::test;

TEST(RandomStreams, FaultWithADiagnosticAndNeverHang) {
    std::mt19937 rng(2024);
    RsxConfig c = smallConfig();
    c.localMemoryBytes = 1 << 20;
    c.watchdog = std::chrono::milliseconds(5);
    int faulted = 0, idle = 0, stopped = 0;
    for (int stream = 0; stream < 2000; ++stream) {
        RsxConfig cc = c;
        cc.backEndThread = stream % 2 == 0;
        Fifo f(cc);
        const size_t n = 1 + rng() % 48;
        for (size_t i = 0; i < n; ++i) {
            uint32_t w;
            switch (rng() % 6) {
                case 0: w = static_cast<uint32_t>(rng()); break;                                     // garbage
                case 1: w = cmdbuf::methodHeader(rng() & 0x1FFC, 1 + rng() % 3); break;              // 3D methods
                case 2: w = cmdbuf::methodHeader(0x40 + (rng() % 12) * 4, 1); break;                 // channel methods
                case 3: w = (static_cast<uint32_t>(rng()) % 0x400 & ~3u) | (rng() % 3); break;       // flow, nearby
                case 4: w = cmdbuf::kReturnWord; break;
                default: w = rng() % 0x100; break;                                                   // small data
            }
            f.word(static_cast<uint32_t>(i * 4)) = w;
        }
        f.rsx.setPut(static_cast<uint32_t>(n * 4));
        WaitResult r = f.rsx.waitIdle(std::chrono::milliseconds(200));
        if (r == WaitResult::kTimeout) {  // e.g. a loop through JUMPs that executes commands
            f.rsx.raiseHang("host timeout");
            r = f.rsx.waitIdle(std::chrono::milliseconds(5000));
            ++stopped;
        }
        ASSERT_NE(r, WaitResult::kTimeout) << "stream " << stream << " did not stop";
        if (r == WaitResult::kFaulted) {
            ++faulted;
            const auto fault = f.rsx.fault();
            ASSERT_TRUE(fault.has_value());
            EXPECT_FALSE(fault->message.empty());
        } else {
            ++idle;
        }
    }
    EXPECT_GT(faulted, 1000);  // random words are mostly not a valid stream
    EXPECT_GT(idle, 0);
    RecordProperty("faulted", faulted);
    RecordProperty("idle", idle);
    RecordProperty("stopped_by_host", stopped);
}
