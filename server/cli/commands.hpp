// The subcommands of `vantage`, one file each: every add…Command registers its parser (options
// bound to state of its own) and returns what runs when the user chose it; main.cpp only
// dispatches and turns errors into the one-line form.
#pragma once

#include <functional>

namespace CLI {
class App;
}

namespace vantage::cli {

struct Command {
    CLI::App* parser = nullptr;
    std::function<int()> run;  // the exit status
};

Command addInspectCommand(CLI::App&);
Command addRoiCommand(CLI::App&);
Command addViewsCommand(CLI::App&);
Command addRenderCommand(CLI::App&);
Command addGalleryCommand(CLI::App&);
Command addConfigCommand(CLI::App&);
Command addServeCommand(CLI::App&);
Command addThumbnailCommand(CLI::App&);

}  // namespace vantage::cli
