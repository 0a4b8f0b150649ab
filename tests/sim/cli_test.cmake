# Runs ev4wd-sim as a user would: one good run, then bad input that must fail with a message naming the problem.
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${SIM} --scenario lanechange-80-high-mu --strategy even --out ${OUT} --mat
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "good run failed (${rc}): ${out} ${err}")
endif()
foreach(f summary.json trace.csv trace.mat)
  if(NOT EXISTS ${OUT}/${f})
    message(FATAL_ERROR "missing ${OUT}/${f}")
  endif()
endforeach()
file(READ ${OUT}/summary.json summary)
string(JSON scenario GET "${summary}" scenario)
if(NOT scenario STREQUAL "lanechange-80-high-mu")
  message(FATAL_ERROR "summary names scenario '${scenario}'")
endif()
set(bad_csv ${OUT}/bad.csv)
file(WRITE ${bad_csv} "time_s,speed_kmh\n0,0\n5,10\n3,20\n")
set(misspelt_csv ${OUT}/misspelt.csv)
file(WRITE ${misspelt_csv} "time_s,speed_kmh,steering_wheel_degs\n0,0,0\n5,10,90\n")
set(empty_csv ${OUT}/empty.csv)
file(WRITE ${empty_csv} "")
set(no_speed_yaml ${OUT}/no-speed.yaml)
file(WRITE ${no_speed_yaml} "name: x\nduration_s: 5\n")
foreach(case "--scenario;no-such-scenario;unknown scenario 'no-such-scenario'"
             "--strategy;no-such-strategy;unknown strategy 'no-such-strategy'"
             "--vehicle;${OUT}/missing.yaml;missing.yaml: cannot open"
             "--scenario;${bad_csv};bad.csv:4: time_s not strictly increasing"
             "--scenario;${misspelt_csv};misspelt.csv:1: unknown column 'steering_wheel_degs' (accepted: time_s,"
             "--scenario;${empty_csv};empty.csv: no header line"
             "--scenario;${no_speed_yaml};no-speed.yaml: speed: missing"
             "--option;foo=1;strategy 'even' does not know option 'foo' (known: none)"
             "--duration;-1;--duration: must be a finite number of seconds >= 0"
             "--duration;inf;--duration: must be a finite number of seconds >= 0"
             "--trace-every;0;--trace-every: must be an integer >= 1")
  list(GET case 0 flag)
  list(GET case 1 value)
  list(GET case 2 expect)
  execute_process(COMMAND ${SIM} ${flag} ${value} --out ${OUT}/bad RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(rc EQUAL 0)
    message(FATAL_ERROR "${flag} ${value}: accepted")
  endif()
  string(FIND "${out}${err}" "${expect}" pos)
  if(pos EQUAL -1)
    message(FATAL_ERROR "${flag} ${value}: message lacks '${expect}': ${out}${err}")
  endif()
endforeach()
