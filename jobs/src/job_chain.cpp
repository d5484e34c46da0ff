#include "jobs/job_chain.h"

#include "common/check.h"
#include "jobs/spu_pool.h"

namespace cf::jobs {

JobChain::~JobChain() {
    // Counters are destroyed with the chain: the last run must be over.
    for (DependencyCounter& c : m_counters) (void)c.waitNoThrow();
}

JobChain::Segment& JobChain::open() {
    if (m_segments.empty()) m_segments.emplace_back();
    return m_segments.back();
}

JobChain& JobChain::add(JobDesc job) {
    CHECK_MSG(static_cast<bool>(job.entry), "job '" << job.name << "' has no entry point");
    open().jobs.push_back(std::move(job));
    return *this;
}

JobChain& JobChain::sync() {
    // An empty segment needs no sync point of its own: consecutive syncs collapse.
    if (!m_segments.empty() && (!m_segments.back().jobs.empty() || m_segments.back().guard != nullptr))
        m_segments.emplace_back();
    return *this;
}

JobChain& JobChain::guard(DependencyCounter& guard) {
    if (m_segments.empty() || !m_segments.back().jobs.empty() || m_segments.back().guard != nullptr)
        m_segments.emplace_back();
    m_segments.back().guard = &guard;
    return *this;
}

size_t JobChain::jobCount() const {
    size_t n = 0;
    for (const Segment& s : m_segments) n += s.jobs.size();
    return n;
}

void JobChain::run(SpuPool& pool) {
    CHECK_MSG(done(), "JobChain::run() while the previous run is in progress");
    // Every counter of the previous run has finished its release; clear their errors.
    for (DependencyCounter& c : m_counters) {
        (void)c.waitNoThrow();
        c.reset();
    }
    size_t used = 0;
    auto next = [&]() -> DependencyCounter& {
        if (used == m_counters.size()) m_counters.emplace_back();
        return m_counters[used++];
    };
    DependencyCounter* prev = nullptr;
    for (const Segment& s : m_segments) {
        if (s.guard != nullptr) {
            // The guard holds the previous segment's counter open until it reaches zero itself,
            // so the jobs after it wait for both (a job waits on one counter).
            if (prev == nullptr) prev = &next();
            pool.submit({.name = "chain guard", .entry = [] {}, .mode = ExecMode::kDirect},
                        {.signal = prev, .waitFor = s.guard});
        }
        if (s.jobs.empty()) continue;
        DependencyCounter& c = next();
        // A segment is one job list: one publication, and its jobs park on `prev` together.
        pool.submitList(s.jobs, {.signal = &c, .waitFor = prev});
        prev = &c;
    }
    m_last = prev;
}

std::exception_ptr JobChain::waitNoThrow() {
    if (m_last == nullptr) return nullptr;
    return m_last->waitNoThrow();
}

void JobChain::wait() {
    if (std::exception_ptr e = waitNoThrow()) std::rethrow_exception(e);
}

bool JobChain::done() const { return m_last == nullptr || m_last->done(); }

}  // namespace cf::jobs
