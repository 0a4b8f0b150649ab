# The launch library: process supervision against real short processes (/bin/sh: spawn, exit codes, kill, stop
# with escalation to SIGKILL, process groups, no zombie left; no timing judged), and the launcher's --kill-wheel
# parsing. No DDS.
ev4wd_add_gtest(test_launch LABEL process test_process.cpp test_kill_option.cpp)
target_link_libraries(test_launch PRIVATE ev4wd_launch)
# The NUL-separated /proc lists (a process's command line and environment, what a restart reuses). No process started.
ev4wd_add_gtest(test_launch_proc test_proc_list.cpp)
target_link_libraries(test_launch_proc PRIVATE ev4wd_launch)
