// `vantage serve`: the HTTP service until SIGTERM or SIGINT, then a drain.
#include <spdlog/spdlog.h>

#include "commands.hpp"

#include "config.hpp"
#include "http_service.hpp"

#include <CLI/CLI.hpp>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <thread>

namespace vantage::cli {
namespace {

int runServe(const std::vector<std::string>& args) {
    server::Config config = server::loadConfig(args);
    spdlog::set_level(spdlog::level::from_str(config.logLevel));
    if (config.logJson) spdlog::set_pattern(R"({"time":"%Y-%m-%dT%H:%M:%S.%e","level":"%l","msg":%v})");
    else spdlog::set_pattern("%Y-%m-%d %H:%M:%S.%e %l %v");
    // SIGTERM and SIGINT are taken by sigwait below: blocked before any thread starts, so that
    // every thread inherits the mask and none of them is interrupted.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGTERM);
    sigaddset(&signals, SIGINT);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    auto say = [&](const std::string& text) { spdlog::info("{}", server::logText(config.logJson, text)); };
    say("effective config " + server::describeConfig(config));
    server::HttpService service(config);
    if (config.warmUp) {
        // Only an optimisation: a failure (a config whose limits refuse the warm-up model, say)
        // is logged, and the service starts anyway.
        try {
            say("warm-up: a built-in model through the pipeline in " + std::to_string(std::lround(service.warmUp())) + " ms");
        } catch (const std::exception& e) {
            spdlog::warn("{}", server::logText(config.logJson, std::string("warm-up skipped: ") + e.what()));
        }
    }
    int port = service.bind();
    say("listening on " + config.host + ":" + std::to_string(port));
    std::fflush(stdout);
    std::thread serving([&] { service.run(); });
    int signal = 0;
    sigwait(&signals, &signal);
    say("signal " + std::to_string(signal) + ": draining");
    service.shutdown();
    serving.join();
    say("stopped");
    return 0;
}

}  // namespace

Command addServeCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("serve", "The HTTP service (config/vantage.json, VANTAGE_* variables, --key value flags)");
    cmd->allow_extras();
    cmd->prefix_command();
    return {cmd, [cmd] { return runServe(cmd->remaining()); }};
}

}  // namespace vantage::cli
