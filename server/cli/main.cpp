// The `vantage` executable: one binary, subcommands (one file each, commands.hpp). Errors are
// one line on stderr, `vantage: error: <code>: <message>`, and exit status 1.
#include "commands.hpp"

#include "vantage/api/options.hpp"
#include "vantage/engine/core/error.hpp"

#include <CLI/CLI.hpp>

#include <iostream>
#include <vector>

int main(int argc, char** argv) {
    using namespace vantage;
    CLI::App app{"Vantage: thumbnails from the regions of interest of 3D models"};
    app.require_subcommand(1);
    // Bad options get the same one-line form as every other error.
    app.failure_message([](const CLI::App*, const CLI::Error& e) {
        return std::string("vantage: error: bad_option: ") + e.what() + "\n";
    });
    const std::vector<cli::Command> commands = {
        cli::addInspectCommand(app), cli::addRoiCommand(app),     cli::addViewsCommand(app),
        cli::addRenderCommand(app),  cli::addGalleryCommand(app), cli::addConfigCommand(app),
        cli::addServeCommand(app),   cli::addThumbnailCommand(app)};
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    }
    try {
        for (const auto& command : commands)
            if (command.parser->parsed()) return command.run();
    } catch (const api::BadOption& e) {
        std::cerr << "vantage: error: bad_option: " << e.what() << "\n";
        return 1;
    } catch (const engine::Error& e) {
        std::cerr << "vantage: error: " << engine::errorCodeName(e.code()) << ": " << e.what() << "\n";
        return 1;
    } catch (const std::exception& e) {
        std::cerr << "vantage: error: internal: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
