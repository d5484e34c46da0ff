// The allocator's injected bugs (alloc::Injection: early free, skipped fence, unfenced reuse) hand
// a block to an SPU while the RSX can still read it, so the SPU's writes and the RSX's reads of that
// block race — in the emulated machine, and so in this process. That race is the fault the tests
// linking this file plant for the reuse checker to catch (docs/ALLOCATOR.md "The checker"), and the
// read below is one the checker validates (RsxObserver::onRead). ThreadSanitizer is told to expect
// it there and nowhere else; the same reads in tests without an injection stay checked.
#if defined(__SANITIZE_THREAD__)
extern "C" const char* __tsan_default_suppressions() {
    // The RSX back end reading a draw's fragment program descriptor for the observer.
    return "race:reportProgramRead\n";
}
#endif
