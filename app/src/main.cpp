// cellframe: the command line. Subcommands are registered only once they work.
#include <cstdio>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>

#include "app/disasm_command.h"
#include "app/replay_command.h"
#include "common/error.h"

namespace {

int fail(const cf::Error& e) {
    std::fprintf(stderr, "cellframe: error: %s\n", e.message().c_str());
    return static_cast<int>(e.code);
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App cli{"cellframe: a simulator of the PlayStation 3 rendering architecture of Killzone 2 "
                 "(SPU-written display lists, fence-guarded blocks, an emulated RSX)",
                 "cellframe"};
    cli.set_version_flag("--version", "cellframe " CELLFRAME_VERSION);
    cli.require_subcommand(1);

    cf::app::DisasmOptions disasm;
    CLI::App* disasmCmd = cli.add_subcommand("disasm", "List a command stream: one line per RSX command");
    disasmCmd->add_option("FILE", disasm.path, "The stream to list")->required();
    disasmCmd->add_flag("--raw", disasm.raw, "FILE holds raw little-endian 32-bit RSX words");

    cf::app::ReplayOptions replay;
    bool replayJson = false;
    CLI::App* replayCmd = cli.add_subcommand("replay", "Execute a command stream on a fresh emulated RSX and report the outcome");
    replayCmd->add_option("FILE", replay.path, "The stream to execute")->required();
    replayCmd->add_flag("--raw", replay.raw, "FILE holds raw little-endian 32-bit RSX words (placed at IO offset 0)");
    replayCmd->add_flag("--json", replayJson, "Print the outcome as JSON on stdout");
    replayCmd->add_option("--watchdog-ms", replay.watchdogMs, "A wait longer than this is a hang fault")
        ->check(CLI::PositiveNumber);

    // CLI11 reports an unknown subcommand only as "a subcommand is required"; name it instead.
    std::string known;
    bool isKnown = false;
    for (CLI::App* sub : cli.get_subcommands({})) {
        known += (known.empty() ? "" : ", ") + sub->get_name();
        if (argc > 1 && sub->check_name(argv[1])) isKnown = true;
    }
    if (argc > 1 && argv[1][0] != '-' && !isKnown) {
        std::fprintf(stderr, "cellframe: error: unknown subcommand '%s' (available: %s)\n", argv[1], known.c_str());
        return static_cast<int>(cf::ExitCode::kUsage);
    }
    try {
        cli.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = cli.exit(e);
        return code == 0 ? 0 : static_cast<int>(cf::ExitCode::kUsage);
    }

    if (disasmCmd->parsed()) {
        cf::Status s = cf::app::runDisasm(disasm, std::cout);
        std::cout.flush();
        return s.ok() ? 0 : fail(s.error());
    }
    if (replayCmd->parsed()) {
        auto r = cf::app::replayRaw(replay);
        if (!r) return fail(r.error());
        std::cout << (replayJson ? r->json.dump(2) + "\n" : cf::app::formatReplayTable(*r));
        std::cout.flush();
        if (r->fault) {
            std::fprintf(stderr, "cellframe: RSX fault (%s) at get=0x%x, word 0x%08x: %s\n",
                         cf::gpu::faultKindName(r->fault->kind), r->fault->get, r->fault->word, r->fault->message.c_str());
            return static_cast<int>(cf::ExitCode::kGpuFault);
        }
        return 0;
    }
    return static_cast<int>(cf::ExitCode::kUsage);
}
