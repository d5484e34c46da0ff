// A process-wide watchdog for the jobs tests: a lost wake-up shows as an abort with a message
// instead of a test that hangs until the CI gives up. Not synchronisation: no test waits for it.
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

namespace {

class WatchdogEnvironment : public ::testing::Environment {
public:
    static constexpr std::chrono::seconds kLimit{120};

    void SetUp() override {
        m_thread = std::thread([this] {
            std::unique_lock lock(m_mutex);
            if (!m_cv.wait_for(lock, kLimit, [this] { return m_done; })) {
                const ::testing::TestInfo* t = ::testing::UnitTest::GetInstance()->current_test_info();
                std::fprintf(stderr, "watchdog: %s.%s did not finish within %lld s (a lost wake-up or a deadlock)\n",
                             t != nullptr ? t->test_suite_name() : "?", t != nullptr ? t->name() : "?",
                             static_cast<long long>(kLimit.count()));
                std::abort();
            }
        });
    }
    void TearDown() override {
        {
            std::lock_guard lock(m_mutex);
            m_done = true;
        }
        m_cv.notify_all();
        m_thread.join();
    }

private:
    std::mutex m_mutex;
    std::condition_variable m_cv;
    bool m_done = false;
    std::thread m_thread;
};

[[maybe_unused]] ::testing::Environment* const kWatchdog = ::testing::AddGlobalTestEnvironment(new WatchdogEnvironment);

}  // namespace
