// `vantage config`: every configuration key with its default.
#include "commands.hpp"

#include "config.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>

namespace vantage::cli {

Command addConfigCommand(CLI::App& app) {
    auto* cmd = app.add_subcommand("config", "Print every configuration key with its default (the content of config/vantage.json)");
    return {cmd, [] {
                std::fputs(server::defaultConfigJson().c_str(), stdout);
                return 0;
            }};
}

}  // namespace vantage::cli
