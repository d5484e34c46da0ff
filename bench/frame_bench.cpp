#include "bench/frame_bench.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "renderer/scene_spec.h"
#include "renderer/frame.h"

namespace cf::bench {

namespace {

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

double msSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

cf::Status runFrameBenchCommand(const FrameBenchCommand& c, std::ostream& out) {
    FrameBenchCommand cmd = c;
    if (cmd.quick) cmd.size = "320x180", cmd.detail = 0.25f, cmd.frames = 2;
    if (cmd.frames < 1) return Error{"bad frame count", "--frames", "at least 1", ExitCode::kUsage};
    auto size = render::parseSize(cmd.size);
    if (!size) return size.error();

    const auto t0 = std::chrono::steady_clock::now();
    auto scene = render::loadScene(cmd.scene, cmd.detail);
    if (!scene) return scene.error();
    auto camera = render::chooseCamera(*scene, "");
    if (!camera) return camera.error();
    render::RenderOptions ro;
    ro.width = size->first;
    ro.height = size->second;
    ro.msaa = cmd.msaa;
    ro.spus = cmd.spus;
    ro.rasterThreads = cmd.rasterThreads;
    auto renderer = render::FrameRenderer::create(*scene, ro);
    if (!renderer) return renderer.error();
    const double setupMs = msSince(t0);

    std::vector<double> total, rsx;
    std::map<std::string, std::vector<double>> passHost, passRsx;
    std::vector<std::string> order;
    render::FrameStats last;
    for (uint32_t f = 0; f <= cmd.frames; ++f) {
        auto r = (*renderer)->render(f, *camera, false);
        if (!r) return r.error();
        if (f == 0) continue;  // warm-up: first touch of the surfaces and the lists' blocks
        total.push_back(r->stats.hostMs);
        rsx.push_back(r->stats.estRsxMs);
        for (const render::PassStats& p : r->stats.passes) {
            if (passHost.find(p.name) == passHost.end()) order.push_back(p.name);
            passHost[p.name].push_back(p.hostMs);
            passRsx[p.name].push_back(p.estRsxMs);
        }
        last = r->stats;
    }

    nlohmann::json j = {{"scene", scene->source}, {"size", cmd.size}, {"msaa", cmd.msaa}, {"spus", cmd.spus},
                        {"frames", cmd.frames}, {"triangles", scene->triangleCount()}, {"setup_ms", setupMs},
                        {"host_ms", median(total)}, {"est_rsx_ms", median(rsx)}, {"image_hash", last.imageHash},
                        {"objects_visible", last.objectsVisible}, {"command_bytes", last.commandBytes}};
    nlohmann::json passes = nlohmann::json::array();
    for (const std::string& name : order) {
        const render::PassStats* p = nullptr;
        for (const auto& q : last.passes)
            if (q.name == name) p = &q;
        passes.push_back({{"name", name}, {"host_ms", median(passHost[name])}, {"est_rsx_ms", median(passRsx[name])},
                          {"fragments_shaded", p ? p->fragmentsShaded : 0}, {"samples_tested", p ? p->samplesTested : 0},
                          {"rejected_depth", p ? p->rejectedDepth : 0}, {"triangles_set_up", p ? p->trianglesSetUp : 0},
                          {"draws", p ? p->draws : 0}});
    }
    j["passes"] = passes;
    if (cmd.json) {
        out << j.dump() << "\n";
    } else {
        char line[200];
        std::snprintf(line, sizeof line, "%s %s %ux MSAA, %d SPUs, %zu triangles, median of %u frames (setup %.0f ms)\n",
                      scene->source.c_str(), cmd.size.c_str(), cmd.msaa, cmd.spus, scene->triangleCount(), cmd.frames, setupMs);
        out << line;
        std::snprintf(line, sizeof line, "%-10s %10s %10s %14s %12s\n", "pass", "host ms", "rsx ms", "fragments", "draws");
        out << line;
        for (const auto& p : passes) {
            std::snprintf(line, sizeof line, "%-10s %10.2f %10.2f %14llu %12llu\n", p["name"].get<std::string>().c_str(),
                          p["host_ms"].get<double>(), p["est_rsx_ms"].get<double>(),
                          static_cast<unsigned long long>(p["fragments_shaded"].get<uint64_t>()),
                          static_cast<unsigned long long>(p["draws"].get<uint64_t>()));
            out << line;
        }
        std::snprintf(line, sizeof line, "%-10s %10.2f %10.2f\n", "frame", median(total), median(rsx));
        out << line;
    }
    if (!cmd.csvPath.empty()) {
        std::ofstream csv(cmd.csvPath);
        if (!csv) return Error{"cannot write CSV", cmd.csvPath, "open failed"};
        csv << "pass,host_ms,est_rsx_ms,fragments_shaded,draws\n";
        for (const auto& p : passes)
            csv << p["name"].get<std::string>() << "," << p["host_ms"].get<double>() << "," << p["est_rsx_ms"].get<double>() << ","
                << p["fragments_shaded"].get<uint64_t>() << "," << p["draws"].get<uint64_t>() << "\n";
        csv << "frame," << median(total) << "," << median(rsx) << ",,\n";
    }
    return {};
}

}  // namespace cf::bench
