// A linear pass graph for the frame (DESIGN.md "Modules and their dependencies"; Filament's and
// Frostbite's frame graphs, kept as simple as this renderer needs: slot order fixes command order,
// so the graph never reorders passes).
//
// Each pass declares, in `setup`, the surfaces it creates, reads and writes; `compile()` checks the
// declarations, drops the passes whose outputs nobody reads, and places the surfaces in local
// memory — persistent surfaces (history that survives frames) first, in declaration order, so the
// same graph places them at the same offsets every frame; transient surfaces after them, aliasing
// one another when their lifetimes (first to last live pass that uses them) do not overlap.
// A surface the host reads after the frame (the images, the G-buffer layers) is exported: it keeps
// the passes that write it alive and lives to the end of the frame, so nothing aliases it.
// `jobs()` then records the live passes' display-list jobs and appends the pass-end label
// (display::labels::kPassEnd, value = the pass's index) to each pass's last job, so the observer
// and the trace name every pass. `dot()` draws the compiled graph for Graphviz.
//
// Threads: build, compile and record from one thread (the PPU); the returned jobs run on SPUs.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/error.h"
#include "display/runner.h"

namespace cf::render {

// A8R8G8B8 and D24S8: 4 bytes per sample; RGBA16F (CELL_GCM_SURFACE_F_W16Z16Y16X16, the RSX's FP16
// target, blendable, never multisampled here): 8 bytes.
enum class SurfaceFormat : uint8_t { kA8R8G8B8, kD24S8, kRGBA16F };
constexpr uint32_t bytesPerSample(SurfaceFormat f) { return f == SurfaceFormat::kRGBA16F ? 8 : 4; }

struct SurfaceDesc {
    std::string name;
    uint32_t width = 0, height = 0;
    uint32_t samples = 1;
    SurfaceFormat format = SurfaceFormat::kA8R8G8B8;
    bool persistent = false;  // survives frames: never aliased, may be read before this frame writes it
};

using SurfaceId = uint32_t;

class FrameGraph;

// What a pass's setup declares. create() is FrameGraph::declare() and write().
class PassBuilder {
public:
    SurfaceId create(const SurfaceDesc& desc);
    void read(SurfaceId s);
    void write(SurfaceId s);
    void sideEffect();  // the pass is kept even when nobody reads what it writes (the frame's output)

private:
    friend class FrameGraph;
    PassBuilder(FrameGraph& graph, uint32_t pass) : m_graph(graph), m_pass(pass) {}
    FrameGraph& m_graph;
    uint32_t m_pass;
};

class FrameGraph {
public:
    using Setup = std::function<void(PassBuilder&)>;
    // Returns the pass's display-list jobs; surfaces' offsets are known (offset()).
    using Record = std::function<std::vector<display::ListJob>(const FrameGraph&)>;

    // A surface that exists before any pass (the passes write and read it); created by no pass.
    SurfaceId declare(const SurfaceDesc& desc);

    // The host reads `s` after the frame: it is needed, and lives to the end (never aliased).
    void exportSurface(SurfaceId s);

    // Adds a pass and runs its setup at once. Returns the pass's index (its pass-end label value).
    uint32_t addPass(std::string name, const Setup& setup, Record record);

    // Checks and places: a pass that reads a transient surface no earlier pass wrote is an error
    // (kBadInput, naming the pass and the surface). Surfaces are placed from `base`, each aligned
    // to `alignment` bytes.
    Status compile(uint32_t base = 0, uint32_t alignment = 4096);

    // After compile(). A surface only culled passes use is not placed (offset() CHECKs).
    bool placed(SurfaceId s) const { return m_surfaces[s].used || m_surfaces[s].desc.persistent; }
    uint32_t offset(SurfaceId s) const;
    uint32_t bytes(SurfaceId s) const;
    uint32_t end() const { return m_end; }          // the first byte after every placed surface
    bool culled(uint32_t pass) const { return !m_passes[pass].live; }
    // The live passes' jobs in pass order, each pass ending with its label (a pass that records no
    // job gets one that writes the label only). Culled passes are not recorded.
    std::vector<display::ListJob> jobs() const;

    size_t passCount() const { return m_passes.size(); }
    const std::string& passName(uint32_t pass) const { return m_passes[pass].name; }
    size_t surfaceCount() const { return m_surfaces.size(); }
    const SurfaceDesc& surface(SurfaceId s) const { return m_surfaces[s].desc; }
    // The live passes' range that uses surface `s` (first, last), after compile(); an exported
    // surface's last is passCount() (the host's read-back after the last pass).
    std::pair<uint32_t, uint32_t> lifetime(SurfaceId s) const { return {m_surfaces[s].first, m_surfaces[s].last}; }
    std::vector<std::string> passNames() const;

    // The compiled graph in Graphviz's dot language: passes (boxes; culled ones dashed) and
    // surfaces (size, samples, format, bytes and offset; persistent ones double, exported ones
    // bold), an edge per write (pass → surface) and per read (surface → pass).
    std::string dot() const;

private:
    friend class PassBuilder;
    struct PassNode {
        std::string name;
        Record record;
        std::vector<SurfaceId> reads, writes;
        bool sideEffect = false;
        bool live = true;
    };
    struct SurfaceNode {
        SurfaceDesc desc;
        uint32_t offset = 0, bytes = 0;
        uint32_t first = 0, last = 0;
        bool used = false;
        bool exported = false;
    };
    std::vector<PassNode> m_passes;
    std::vector<SurfaceNode> m_surfaces;
    uint32_t m_end = 0;
    bool m_compiled = false;
};

}  // namespace cf::render
