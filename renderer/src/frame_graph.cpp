#include "frame_graph.h"

#include <algorithm>
#include <cstdio>
#include <memory>

#include "common/check.h"
#include "passes/commands.h"

namespace cf::render {

SurfaceId PassBuilder::create(const SurfaceDesc& desc) {
    const SurfaceId id = m_graph.declare(desc);
    write(id);
    return id;
}

void PassBuilder::read(SurfaceId s) {
    CHECK_LT(s, m_graph.m_surfaces.size());
    m_graph.m_passes[m_pass].reads.push_back(s);
}

void PassBuilder::write(SurfaceId s) {
    CHECK_LT(s, m_graph.m_surfaces.size());
    m_graph.m_passes[m_pass].writes.push_back(s);
}

void PassBuilder::sideEffect() { m_graph.m_passes[m_pass].sideEffect = true; }

SurfaceId FrameGraph::declare(const SurfaceDesc& desc) {
    CHECK(!m_compiled);
    CHECK(desc.width > 0 && desc.height > 0 && desc.samples > 0);
    SurfaceNode n;
    n.desc = desc;
    m_surfaces.push_back(std::move(n));
    return static_cast<SurfaceId>(m_surfaces.size() - 1);
}

void FrameGraph::exportSurface(SurfaceId s) {
    CHECK(!m_compiled);
    CHECK_LT(s, m_surfaces.size());
    m_surfaces[s].exported = true;
}

uint32_t FrameGraph::addPass(std::string name, const Setup& setup, Record record) {
    CHECK(!m_compiled);
    const auto index = static_cast<uint32_t>(m_passes.size());
    m_passes.push_back({std::move(name), std::move(record), {}, {}, false, true});
    PassBuilder b(*this, index);
    if (setup) setup(b);
    return index;
}

Status FrameGraph::compile(uint32_t base, uint32_t alignment) {
    CHECK(!m_compiled);
    CHECK(alignment > 0);
    // Every read of a transient surface needs an earlier write (in pass order: the command order).
    std::vector<bool> written(m_surfaces.size(), false);
    for (const PassNode& p : m_passes) {
        for (SurfaceId s : p.reads)
            if (!written[s] && !m_surfaces[s].desc.persistent)
                return Error{"pass reads a surface nobody wrote", "frame graph",
                             "pass '" + p.name + "' reads '" + m_surfaces[s].desc.name + "', which no earlier pass writes"};
        for (SurfaceId s : p.writes) written[s] = true;
    }
    // Culling, last pass first: a pass lives if it has a side effect or writes a surface a later
    // live pass reads (or a persistent surface: the next frame reads it).
    std::vector<bool> needed(m_surfaces.size(), false);
    for (size_t s = 0; s < m_surfaces.size(); ++s) needed[s] = m_surfaces[s].exported;
    for (size_t i = m_passes.size(); i-- > 0;) {
        PassNode& p = m_passes[i];
        p.live = p.sideEffect || std::any_of(p.writes.begin(), p.writes.end(), [&](SurfaceId s) {
                     return needed[s] || m_surfaces[s].desc.persistent;
                 });
        if (p.live)
            for (SurfaceId s : p.reads) needed[s] = true;
    }
    // Lifetimes over the live passes.
    for (uint32_t i = 0; i < m_passes.size(); ++i) {
        if (!m_passes[i].live) continue;
        auto use = [&](SurfaceId s) {
            SurfaceNode& n = m_surfaces[s];
            if (!n.used) n.first = i;
            n.used = true;
            n.last = i;
        };
        for (SurfaceId s : m_passes[i].reads) use(s);
        for (SurfaceId s : m_passes[i].writes) use(s);
    }
    for (SurfaceNode& n : m_surfaces)
        if (n.exported && n.used) n.last = static_cast<uint32_t>(m_passes.size());
    auto alignUp = [&](uint64_t v) { return (v + alignment - 1) / alignment * alignment; };
    for (SurfaceNode& n : m_surfaces)
        n.bytes = static_cast<uint32_t>(uint64_t{n.desc.width} * n.desc.height * n.desc.samples * bytesPerSample(n.desc.format));
    // Persistent surfaces: in declaration order, never shared.
    uint64_t at = alignUp(base);
    for (SurfaceNode& n : m_surfaces)
        if (n.desc.persistent) {
            n.offset = static_cast<uint32_t>(at);
            at = alignUp(at + n.bytes);
        }
    const uint64_t transientBase = at;
    uint64_t end = at;
    // Transients, in order of first use: the lowest aligned offset that overlaps no placed
    // transient whose lifetime overlaps this one's (first fit).
    std::vector<SurfaceId> order;
    for (SurfaceId s = 0; s < m_surfaces.size(); ++s)
        if (!m_surfaces[s].desc.persistent && m_surfaces[s].used) order.push_back(s);
    std::stable_sort(order.begin(), order.end(), [&](SurfaceId x, SurfaceId y) { return m_surfaces[x].first < m_surfaces[y].first; });
    std::vector<SurfaceId> placed;
    for (SurfaceId s : order) {
        SurfaceNode& n = m_surfaces[s];
        std::vector<std::pair<uint64_t, uint64_t>> busy;  // [begin, end) of live-at-once surfaces
        for (SurfaceId o : placed) {
            const SurfaceNode& m = m_surfaces[o];
            if (m.first <= n.last && n.first <= m.last) busy.emplace_back(m.offset, uint64_t{m.offset} + m.bytes);
        }
        std::sort(busy.begin(), busy.end());
        uint64_t candidate = transientBase;
        for (const auto& [b, e] : busy) {
            if (candidate + n.bytes <= b) break;
            candidate = std::max(candidate, alignUp(e));
        }
        n.offset = static_cast<uint32_t>(candidate);
        end = std::max(end, candidate + n.bytes);
        placed.push_back(s);
    }
    m_end = static_cast<uint32_t>(alignUp(end));
    m_compiled = true;
    return {};
}

uint32_t FrameGraph::offset(SurfaceId s) const {
    CHECK(m_compiled && placed(s));
    return m_surfaces[s].offset;
}

uint32_t FrameGraph::bytes(SurfaceId s) const {
    CHECK(m_compiled);
    return m_surfaces[s].bytes;
}

std::vector<std::string> FrameGraph::passNames() const {
    std::vector<std::string> names;
    for (const PassNode& p : m_passes) names.push_back(p.name);
    return names;
}

namespace {

const char* formatName(SurfaceFormat f) {
    switch (f) {
        case SurfaceFormat::kD24S8: return "D24S8";
        case SurfaceFormat::kRGBA16F: return "RGBA16F";
        case SurfaceFormat::kA8R8G8B8: break;
    }
    return "A8R8G8B8";
}

std::string quoted(const std::string& s) {
    std::string q = "\"";
    for (char c : s) {
        if (c == '\n') {
            q += "\\n";  // dot's line break in a label
            continue;
        }
        if (c == '"' || c == '\\') q += '\\';
        q += c;
    }
    return q + '"';
}

std::string sizeText(uint64_t bytes) {
    char buf[32];
    if (bytes >= (uint64_t{1} << 20))
        std::snprintf(buf, sizeof buf, "%.2f MiB", static_cast<double>(bytes) / (1 << 20));
    else if (bytes >= 1024)
        std::snprintf(buf, sizeof buf, "%.1f KiB", static_cast<double>(bytes) / 1024);
    else
        std::snprintf(buf, sizeof buf, "%llu B", static_cast<unsigned long long>(bytes));
    return buf;
}

}  // namespace

std::string FrameGraph::dot() const {
    CHECK(m_compiled);
    std::string out = "digraph frame {\n  rankdir=LR;\n  node [fontname=\"Helvetica\", fontsize=10];\n";
    for (uint32_t i = 0; i < m_passes.size(); ++i) {
        const PassNode& p = m_passes[i];
        out += "  p" + std::to_string(i) + " [shape=box, label=" + quoted(std::to_string(i) + " " + p.name + (p.live ? "" : "\n(culled)")) +
               (p.live ? ", style=filled, fillcolor=\"#dde8f5\"" : ", style=dashed, color=grey50, fontcolor=grey50") + "];\n";
    }
    for (SurfaceId s = 0; s < m_surfaces.size(); ++s) {
        const SurfaceNode& n = m_surfaces[s];
        std::string label = n.desc.name + "\n" + std::to_string(n.desc.width) + "x" + std::to_string(n.desc.height);
        if (n.desc.samples > 1) label += " x" + std::to_string(n.desc.samples) + " samples";
        label += " " + std::string(formatName(n.desc.format)) + "\n" + sizeText(n.bytes);
        if (placed(s)) {
            char at[24];
            std::snprintf(at, sizeof at, " at 0x%08x", n.offset);
            label += at;
        } else {
            label += " (not placed)";
        }
        if (n.desc.persistent) label += "\npersistent";
        if (n.exported) label += "\nread back";
        out += "  s" + std::to_string(s) + " [shape=ellipse, label=" + quoted(label) +
               (n.desc.persistent ? ", peripheries=2" : "") + (n.exported ? ", style=bold" : "") + "];\n";
    }
    for (uint32_t i = 0; i < m_passes.size(); ++i) {
        const PassNode& p = m_passes[i];
        for (SurfaceId s : p.writes) out += "  p" + std::to_string(i) + " -> s" + std::to_string(s) + " [color=firebrick];\n";
        for (SurfaceId s : p.reads) out += "  s" + std::to_string(s) + " -> p" + std::to_string(i) + " [color=navy];\n";
    }
    return out + "}\n";
}

std::vector<display::ListJob> FrameGraph::jobs() const {
    CHECK(m_compiled);
    std::vector<display::ListJob> out;
    for (uint32_t i = 0; i < m_passes.size(); ++i) {
        const PassNode& p = m_passes[i];
        if (!p.live) continue;
        std::vector<display::ListJob> js = p.record ? p.record(*this) : std::vector<display::ListJob>{};
        if (js.empty()) {
            out.push_back({p.name, [i](alloc::SubListWriter& w, int) { return passEnd(w, i); }});
            continue;
        }
        auto write = std::make_shared<std::function<Status(alloc::SubListWriter&, int)>>(std::move(js.back().write));
        js.back().write = [write, i](alloc::SubListWriter& w, int spu) -> Status {
            Status s = (*write)(w, spu);
            return s ? passEnd(w, i) : s;
        };
        for (display::ListJob& j : js) out.push_back(std::move(j));
    }
    return out;
}

}  // namespace cf::render
