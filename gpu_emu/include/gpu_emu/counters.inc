// The RSX's counters, declared once.
//
//   CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc)
//
// Type      uint64_t, or PrimitiveCounts (one count per CELL_GCM_PRIMITIVE_* value).
// name      the field's name in every struct that has the counter.
// key       its JSON key (snake_case; two counters never share one: a build error in counters.h).
// Draw      1: a field of DrawStats, what the rasterizer counts for one draw or clear.
// Observed  1: a field of DrawCounters (RsxObserver::onDraw); copied from the draw's DrawStats
//           when Draw is 1 (gpuCycles, the one that is not, is the timing model's cost).
// Rsx       0: not in RsxCounters. Sum: in RsxCounters (and its atomic mirror), the sum of every
//           rasterized draw's DrawStats (zero in the modelled-GPU mode). Own: in RsxCounters,
//           counted by the RSX itself, in both modes.
// Pass      1: a field of PassStats and a key of the stats JSON's "passes" entries, summed from
//           DrawCounters over the pass's draws (draws, not Observed, is counted per onDraw).
// doc       what it counts.
//
// Each struct's fields come in this order; add/diff (operator+=, operator-=) cover the struct's
// counters and nothing else. A counter whose meaning differs between structs says so in doc.
//
// No include guard on purpose: each includer defines the macro and derives one view (the
// CF_COUNTER_IF_* helpers in counters.h select rows by a column).
#ifndef CF_COUNTER
#error "define CF_COUNTER(Type, name, key, Draw, Observed, Rsx, Pass, doc) before including gpu_emu/counters.inc"
#endif

// ---- the rasterizer's, per draw ---------------------------------------------------------------
//         Type      name                 key                     Draw Obs Rsx  Pass
CF_COUNTER(uint64_t, vertices,            "vertices",             1,   1,  Own, 1,
           "vertices the vertex program transformed; in RsxCounters the DRAW_* words' vertex counts")
CF_COUNTER(uint64_t, trianglesSetUp,      "triangles_set_up",     1,   1,  Sum, 1, "triangles that reached setup")
CF_COUNTER(uint64_t, trianglesCulled,     "triangles_culled",     1,   1,  Sum, 1, "triangles culled (facing, zero area, outside a frustum plane)")
CF_COUNTER(uint64_t, trianglesClipped,    "triangles_clipped",    1,   1,  Sum, 1, "triangles clipped (near plane, w > 0)")
CF_COUNTER(uint64_t, samplesTested,       "samples_tested",       1,   1,  Sum, 1, "samples that went to the per-sample tests")
CF_COUNTER(uint64_t, rejectedDepthBounds, "rejected_depth_bounds", 1,  1,  Sum, 1, "samples the depth bounds test rejected")
CF_COUNTER(uint64_t, rejectedStencil,     "rejected_stencil",     1,   1,  Sum, 1, "samples the stencil test rejected")
CF_COUNTER(uint64_t, rejectedDepth,       "rejected_depth",       1,   1,  Sum, 1, "samples the depth test rejected")
CF_COUNTER(uint64_t, rejectedKill,        "rejected_kill",        1,   1,  Sum, 1, "samples the fragment program killed")
CF_COUNTER(uint64_t, samplesPassed,       "samples_passed",       1,   1,  Own, 0,
           "samples that passed every test: what the zpass counter counts (RsxCounters: also the modelled GPU's)")
CF_COUNTER(uint64_t, fragmentsShaded,     "fragments_shaded",     1,   1,  Sum, 1, "pixels the fragment program ran for (helpers included)")
CF_COUNTER(uint64_t, textureTaps,         "texture_taps",         1,   1,  Sum, 1, "texel fetches of the fragment program's texture lookups")
CF_COUNTER(uint64_t, ropWrites,           "rop_writes",           1,   1,  Sum, 1, "sample writes to colour targets")
CF_COUNTER(uint64_t, depthWrites,         "depth_writes",         1,   0,  0,   0, "sample writes to the zeta buffer")
CF_COUNTER(uint64_t, clearedBytes,        "cleared_bytes",        1,   0,  0,   0, "bytes CLEAR_SURFACE wrote")
CF_COUNTER(uint64_t, zcullRejected,       "rejected_zcull",       1,   1,  Sum, 1,
           "samples ZCULL rejected per 8x8 block before per-sample work (not in samplesTested)")
CF_COUNTER(uint64_t, zcullPairsTested,    "zcull_pairs_tested",   1,   0,  Sum, 0, "(triangle, 8x8 block) pairs ZCULL tested")
CF_COUNTER(uint64_t, zcullPairsRejected,  "zcull_pairs_rejected", 1,   0,  Sum, 0, "(triangle, 8x8 block) pairs ZCULL rejected")
CF_COUNTER(uint64_t, gpuCycles,           "gpu_cycles",           0,   1,  Own, 0,
           "the timing model's cost of the draw; in RsxCounters its clock (500 MHz)")
CF_COUNTER(uint64_t, draws,               "draws",                0,   0,  Own, 1,
           "draws executed (not skipped); in PassStats the draws the pass rasterized")

// ---- the RSX's own: front end, back end, waits ----------------------------------------------
CF_COUNTER(uint64_t, wordsRead,           "words_read",           0,   0,  Own, 0, "words fetched from the FIFO and consumed")
CF_COUNTER(uint64_t, methodWords,         "method_words",         0,   0,  Own, 0, "data words delivered to registers")
CF_COUNTER(uint64_t, packets,             "packets",              0,   0,  Own, 0, "method packets")
CF_COUNTER(uint64_t, nops,                "nops",                 0,   0,  Own, 0, "NOP words")
CF_COUNTER(uint64_t, jumps,               "jumps",                0,   0,  Own, 0, "JUMP words")
CF_COUNTER(uint64_t, calls,               "calls",                0,   0,  Own, 0, "CALL words")
CF_COUNTER(uint64_t, returns,             "returns",              0,   0,  Own, 0, "RETURN words")
CF_COUNTER(uint64_t, drawsSkipped,        "draws_skipped",        0,   0,  Own, 0, "draws conditional rendering said no to")
CF_COUNTER(uint64_t, clears,              "clears",               0,   0,  Own, 0, "CLEAR_SURFACE executed")
CF_COUNTER(uint64_t, clearsSkipped,       "clears_skipped",       0,   0,  Own, 0, "clears conditional rendering said no to")
CF_COUNTER(PrimitiveCounts, drawsByPrimitive, "draws_by_primitive", 0, 0,  Own, 0, "executed draws by CELL_GCM_PRIMITIVE_*")
CF_COUNTER(uint64_t, commandLabelWrites,  "command_label_writes", 0,   0,  Own, 0, "labels the front end wrote")
CF_COUNTER(uint64_t, backEndLabelWrites,  "back_end_label_writes", 0,  0,  Own, 0, "labels the back end wrote")
CF_COUNTER(uint64_t, textureLabelWrites,  "texture_label_writes", 0,   0,  Own, 0, "labels written after texture reads")
CF_COUNTER(uint64_t, reportsWritten,      "reports_written",      0,   0,  Own, 0, "GET_REPORT writes")
CF_COUNTER(uint64_t, blits,               "blits",                0,   0,  Own, 0, "NV3089 scaled-image blits")
CF_COUNTER(uint64_t, acquireStallNs,      "acquire_stall_ns",     0,   0,  Own, 0, "front end waiting in SEMAPHORE_ACQUIRE")
CF_COUNTER(uint64_t, starvationNs,        "starvation_ns",        0,   0,  Own, 0,
           "front end spinning on a JUMP to itself (an unpatched slot)")
CF_COUNTER(uint64_t, backEndHandOvers,    "back_end_hand_overs",  0,   0,  Own, 0,
           "batches of ops the front end handed to the back-end thread")
CF_COUNTER(uint64_t, backEndWakeups,      "back_end_wakeups",     0,   0,  Own, 0,
           "hand-overs that woke the sleeping back-end thread")
CF_COUNTER(uint64_t, drainNs,             "drain_ns",             0,   0,  Own, 0,
           "front end waiting for the back end (SET_REFERENCE, WAIT_FOR_IDLE, full queue)")
