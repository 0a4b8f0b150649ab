// The subcommands of ev4wd-spy, one file each (cmd_<name>.cpp) over the shared core (cli, discovery, qos_view,
// any_reader, xtypes, rate, and top's observer in spy.hpp). Each takes the arguments after its name (argv[0] is
// the subcommand) and returns the exit code: 0 done, 1 DDS could not be set up, 2 a bad command line.
#pragma once

namespace ev4wd::spy {

int run_top(int argc, char** argv);
int run_ps(int argc, char** argv);
int run_ls(int argc, char** argv);
int run_events(int argc, char** argv);
int run_echo(int argc, char** argv);
int run_typeof(int argc, char** argv);
int run_hz(int argc, char** argv);
int run_bw(int argc, char** argv);
int run_record(int argc, char** argv);
int run_info(int argc, char** argv);
int run_replay(int argc, char** argv);

}  // namespace ev4wd::spy
