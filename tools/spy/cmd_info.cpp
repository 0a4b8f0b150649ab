// ev4wd-spy info FILE.mcap: what a recording holds (channels, schemas, message counts, start, end, rates), as
// `mcap info`; a truncated or corrupted file is refused (exit 1) naming the byte offset and the record.
// docs/recording.md.
#include <iostream>

#include "cli.hpp"
#include "commands.hpp"
#include "mcap_info.hpp"

namespace ev4wd::spy {

int run_info(int argc, char** argv) {
  CLI::App app{"ev4wd-spy info FILE.mcap: channels, schemas, message counts, start, end, rates of a recording"};
  std::string path;
  bool json = false;
  bool verify = false;
  app.add_option("FILE", path, "an MCAP file")->required();
  app.add_flag("--json", json, "one JSON object instead of text");
  app.add_flag("--verify", verify, "also decompress every chunk and check its CRC (reads the whole file)");
  if (const auto rc = parse(app, argc, argv)) {
    return *rc;
  }
  try {
    const McapSummary s = read_mcap_summary(path, verify);
    std::cout << (json ? s.json().dump() + "\n" : s.text());
    return 0;
  } catch (const McapFileError& e) {
    std::cerr << "ev4wd-spy info: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace ev4wd::spy
