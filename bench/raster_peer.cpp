// The llvmpipe peer's process plumbing: the parent re-executes this binary (/proc/self/exe) as the
// hidden `bench raster-peer` with the driver's environment set, and reads its JSON lines from a
// pipe. The GL work itself is in raster_peer_gl.cpp; without EGL/GL at configure time the
// stand-ins below say so.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/raster_bench.h"

extern char** environ;

namespace cf::bench {

#ifndef CELLFRAME_HAVE_GL_PEER
bool rasterPeerBuilt() { return false; }

cf::Result<std::vector<RasterPeerResult>> runRasterPeerInProcess(uint32_t, const std::string&) {
    return cf::Error{"the llvmpipe peer is not built", "--peer llvmpipe",
                     "EGL or OpenGL was not found when cellframe was configured (install libegl-dev libopengl-dev libgl-dev "
                     "libgl1-mesa-dri libegl-mesa0 and configure again)",
                     cf::ExitCode::kUsage};
}
#endif

cf::Status runRasterPeerCommand(const RasterPeerCommand& command, std::ostream& out) {
    auto results = runRasterPeerInProcess(command.repetitions, command.only);
    if (!results) {
        out << nlohmann::json{{"error", results.error().message()}}.dump() << '\n';
        return results.error();
    }
    for (const RasterPeerResult& r : *results)
        out << nlohmann::json{{"name", r.name}, {"ms_median", r.msMedian}, {"ms_min", r.msMin}, {"triangles", r.triangles},
                              {"samples_passed", r.samplesPassed}}
                   .dump()
            << '\n';
    return {};
}

cf::Result<std::vector<RasterPeerResult>> runRasterPeerChild(uint32_t threads, uint32_t repetitions, const std::string& only) {
    if (!rasterPeerBuilt()) return runRasterPeerInProcess(repetitions, only).error();
    auto fail = [](const std::string& what, const std::string& why) { return cf::Error{what, "", why, cf::ExitCode::kBadInput}; };

    // The environment: ours, less the variables we set, plus the driver's.
    std::vector<std::string> env;
    for (char** e = environ; *e; ++e) {
        const std::string v = *e;
        if (v.rfind("LP_NUM_THREADS=", 0) == 0 || v.rfind("LIBGL_ALWAYS_SOFTWARE=", 0) == 0 || v.rfind("GALLIUM_DRIVER=", 0) == 0) continue;
        env.push_back(v);
    }
    env.push_back("LP_NUM_THREADS=" + std::to_string(threads));
    env.push_back("LIBGL_ALWAYS_SOFTWARE=1");
    env.push_back("GALLIUM_DRIVER=llvmpipe");
    std::vector<std::string> args = {"cellframe", "bench", "raster-peer", "--reps", std::to_string(repetitions)};
    if (!only.empty()) args.insert(args.end(), {"--case", only});
    std::vector<char*> argv, envp;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    for (std::string& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);

    int fds[2];
    if (pipe(fds) != 0) return fail("cannot create a pipe", std::strerror(errno));
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    posix_spawn_file_actions_addclose(&actions, fds[1]);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, "/proc/self/exe", &actions, nullptr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    if (rc != 0) {
        close(fds[0]);
        return fail("cannot start the peer process", std::strerror(rc));
    }
    std::string output;
    char buf[4096];
    for (;;) {
        const ssize_t n = read(fds[0], buf, sizeof buf);
        if (n > 0) output.append(buf, static_cast<size_t>(n));
        else if (n == 0 || errno != EINTR) break;
    }
    close(fds[0]);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {}

    std::vector<RasterPeerResult> results;
    std::string childError;
    std::istringstream lines(output);
    for (std::string line; std::getline(lines, line);) {
        if (line.empty() || line[0] != '{') continue;
        const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
        if (j.is_discarded()) continue;
        if (j.contains("error")) {
            childError = j["error"].get<std::string>();
            continue;
        }
        RasterPeerResult r;
        r.name = j.value("name", "");
        r.msMedian = j.value("ms_median", 0.0);
        r.msMin = j.value("ms_min", 0.0);
        r.triangles = j.value("triangles", uint64_t{0});
        r.samplesPassed = j.value("samples_passed", uint64_t{0});
        results.push_back(r);
    }
    if (!childError.empty()) return fail("llvmpipe at " + std::to_string(threads) + " threads failed", childError);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        const std::string why = WIFSIGNALED(status) ? std::string("killed by signal ") + strsignal(WTERMSIG(status))
                                                    : "exit code " + std::to_string(WEXITSTATUS(status));
        return fail("llvmpipe at " + std::to_string(threads) + " threads failed", why);
    }
    return results;
}

}  // namespace cf::bench
