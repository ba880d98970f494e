// spraypath docs: the reference tables of docs/ printed from the tables they document (the options
// schema, the diagnostic codes), so that the pages are never written by hand (see docs/).
#include "cli.hpp"

#include <fmt/format.h>

#include "spraypath/diagnostic.hpp"
#include "spraypath/line_config.hpp"
#include "spraypath/options_schema.hpp"

namespace spraypath::cli {

Command addDocsCommand(CLI::App& app) {
  const auto topic = std::make_shared<std::string>();
  auto* c = app.add_subcommand("docs", "print a reference table of docs/ made from the tool's own tables (Markdown)");
  c->add_option("topic", *topic,
                "options (every plan option: key, flag, default, range), line (every line config key) or diagnostics "
                "(every code)")
      ->required()
      ->check(CLI::IsMember({"options", "line", "diagnostics"}));
  return {c, [topic](const Globals&) {
            fmt::print("{}", *topic == "options" ? sp::planOptionTableMarkdown()
                             : *topic == "line"  ? sp::lineConfigTableMarkdown()
                                                 : sp::diagnosticTableMarkdown());
          }};
}

}  // namespace spraypath::cli
